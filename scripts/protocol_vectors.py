#!/usr/bin/python3
"""Generates the wire-protocol test vectors of docs/protocol.md independently of the C++ code
(Python's struct and zlib.crc32). Output: tests/core/protocol/vectors.txt, one `name hex` per line.
Usage: scripts/protocol_vectors.py > tests/core/protocol/vectors.txt"""
import struct
import zlib

MAGIC = b"GPLS"
VERSION = 1


def header(mtype, frame, stamp, count, flags=0):
    return MAGIC + struct.pack("<BBHQQHH", VERSION, mtype, flags, frame, stamp, count, 0)


def seal(body):
    return body + struct.pack("<I", zlib.crc32(body) & 0xFFFFFFFF)


def points(frame, stamp, pts):
    b = header(1, frame, stamp, len(pts))
    for x, y, z, sid, res in pts:
        b += struct.pack("<fffIf", x, y, z, sid, res)
    return seal(b)


def markers(frame, stamp, counters, health, ms):
    b = header(2, frame, stamp, len(ms))
    b += struct.pack("<6HB3x", *counters, health)
    for i, (state, x, y, z, err) in enumerate(ms):
        b += struct.pack("<HBxffff", i, state, x, y, z, err)
    return seal(b)


def stats(frame, stamp, fields):
    b = header(3, frame, stamp, len(fields))
    b += struct.pack("<%dQ" % len(fields), *fields)
    return seal(b)


def names(ns):
    b = header(4, 0, 0, len(ns))
    for n in ns:
        b += n.encode().ljust(32, b"\0")
    return seal(b)


def cobs(data):
    out = bytearray()
    block = bytearray()
    for byte in data:
        if byte == 0:
            out.append(len(block) + 1)
            out += block
            block = bytearray()
        else:
            block.append(byte)
            if len(block) == 254:
                out.append(255)
                out += block
                block = bytearray()
    out.append(len(block) + 1)
    out += block
    # A trailing full block leaves a final 0x01 code that canonical COBS omits.
    if len(data) > 0 and data[-1] != 0 and len(block) == 0 and out[-1] == 1:
        out = out[:-1]
    return bytes(out)


vectors = [
    ("points_empty", points(1, 0, [])),
    ("points_two", points(42, 1234567, [(1.5, -2.25, 1000.0, 7, 0.5), (0.0, 0.0, 0.0, 0, -1.0)])),
    ("markers_two", markers(43, 1239567, (1, 2, 3, 4, 5, 6), 1,
                            [(1, 10.0, 20.0, 30.0, 0.25), (2, -1.0, -2.0, -3.0, 2.0)])),
    ("stats", stats(99, 5000000, list(range(1, 23)))),
    ("names_two", names(["LASI", "RASI"])),
]
for name, v in vectors:
    print(name, v.hex())
# The serial form of points_two: COBS, then the 0x00 delimiter.
print("serial_points_two", (cobs(dict(vectors)["points_two"]) + b"\0").hex())
