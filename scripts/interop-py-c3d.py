#!/usr/bin/env python3
"""Reads a C3D file written by gapless with an independent reader (py-c3d, a peer kept in the
git-ignored peers/ folder, never committed) and compares it with gapless's own wide-CSV export of
the same file: labels, missing mask (residual -1), filled (residual 0) and coordinates.
  /usr/bin/python3 scripts/interop-py-c3d.py OURS.c3d OURS.csv
(make OURS.csv with `gapless convert OURS.c3d OURS.csv`). Needs python3-numpy."""
import os, sys, numpy as np
sys.path.insert(0, os.path.join(os.path.dirname(__file__), '..', 'peers', 'py-c3d'))
import c3d
def load(path):
    with open(path,'rb') as f:
        r = c3d.Reader(f)
        labels = [l.strip() for l in r.point_labels]
        frames = [pts.copy() for _, pts, _ in r.read_frames()]
        return r, labels, np.array(frames)
r, labels, pts = load(sys.argv[1])
print("peer read:", len(labels), "labels,", pts.shape[0], "frames, rate", r.point_rate, "scale", r.point_scale, "first", r.first_frame)
res = pts[:,:,3]
print("missing (residual -1):", int((res < 0).sum()), " filled (residual 0):", int((res == 0).sum()), " measured:", int((res > 0).sum()))
# compare with our wide CSV of the same file
import csv
rows = list(csv.reader(open(sys.argv[2])))
hdr = rows[0]; data = rows[1:]
print("csv header head:", hdr[:5])
maxdiff = 0.0; mism = 0
for fi, row in enumerate(data):
    for m in range(len(labels)):
        cells = row[2+3*m:5+3*m]
        peer_missing = res[fi, m] < 0
        ours_missing = all(c == '' for c in cells)
        if peer_missing != ours_missing: mism += 1; continue
        if not ours_missing:
            d = np.abs(np.array([float(c) for c in cells]) - pts[fi, m, :3]).max()
            maxdiff = max(maxdiff, d)
print("missing-mask mismatches:", mism, " max |coordinate difference| mm:", maxdiff)
print("labels equal:", labels == [h[:-2] for h in hdr[2::3]])
