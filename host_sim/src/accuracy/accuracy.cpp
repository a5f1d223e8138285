// Gap study and Kalman noise measurement on real recordings (see accuracy.hpp).
#include "accuracy.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <limits>
#include <map>
#include <numeric>
#include <random>
#include <sstream>

#include "core/dsp/distance_constraints.hpp"
#include "core/dsp/interpolate.hpp"
#include "core/dsp/kalman.hpp"
#include "core/dsp/predict.hpp"
#include "core/dsp/rigid_fit.hpp"
#include "core/dsp/rts.hpp"
#include "host_sim/error.hpp"
#include "host_sim/io/recording_io.hpp"

namespace host_sim::accuracy {
namespace {

using core::Vec3f;
namespace dsp = core::dsp;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = 3.14159265358979323846;
constexpr int kMinN = 2;
constexpr int kMaxN = 22;
constexpr int kSmoothFrames = 50;

struct Track {
  std::string name;
  std::vector<Vec3f> p;  // complete, one per frame
  double rms_speed = 0.0;
};

struct Loaded {
  std::string path;
  std::string label;
  double rate_hz = 0.0;
  std::vector<Track> tracks;  // complete markers only
  std::size_t frames = 0;
  std::size_t markers_total = 0;
  // Pair distance statistics over the recording: mean, std.
  std::vector<float> dist_mean;
  std::vector<float> dist_std;
  [[nodiscard]] std::size_t pair(std::size_t a, std::size_t b) const {
    return a * tracks.size() + b;
  }
};

std::string short_label(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

Loaded load(const std::string& path) {
  const Recording r = io::read_recording(path);
  Loaded l;
  l.path = path;
  l.label = short_label(path);
  l.rate_hz = r.rate_hz;
  l.frames = r.frame_count();
  l.markers_total = r.marker_count();
  for (std::size_t m = 0; m < r.marker_count(); ++m) {
    bool complete = true;
    for (std::size_t f = 0; f < r.frame_count() && complete; ++f) {
      complete = r.has(f, m) && std::isfinite(r.pos(f, m).norm());
    }
    if (!complete || r.frame_count() < 2) {
      continue;
    }
    Track t;
    t.name = m < r.names.size() ? r.names[m] : ("#" + std::to_string(m));
    t.p.resize(r.frame_count());
    double s2 = 0.0;
    for (std::size_t f = 0; f < r.frame_count(); ++f) {
      t.p[f] = r.pos(f, m);
      if (f > 0) {
        s2 += static_cast<double>((t.p[f] - t.p[f - 1]).squaredNorm());
      }
    }
    t.rms_speed = std::sqrt(s2 / static_cast<double>(r.frame_count() - 1)) * r.rate_hz;
    // A marker that never moves (all-zero columns read as data, fixed references) says nothing.
    if (t.rms_speed < 1e-3) {
      continue;
    }
    l.tracks.push_back(std::move(t));
  }
  const std::size_t n = l.tracks.size();
  l.dist_mean.assign(n * n, 0.0F);
  l.dist_std.assign(n * n, 0.0F);
  for (std::size_t a = 0; a < n; ++a) {
    for (std::size_t b = a + 1; b < n; ++b) {
      dsp::DistanceStats st;
      for (std::size_t f = 0; f < l.frames; ++f) {
        st.add(static_cast<double>((l.tracks[a].p[f] - l.tracks[b].p[f]).norm()));
      }
      l.dist_mean[l.pair(a, b)] = l.dist_mean[l.pair(b, a)] = st.mean_mm();
      l.dist_std[l.pair(a, b)] = l.dist_std[l.pair(b, a)] = st.std_mm();
    }
  }
  return l;
}

// Neighbours of marker m ordered by the stability of their distance to m (std ascending).
std::vector<std::size_t> stable_neighbours(const Loaded& l, std::size_t m) {
  std::vector<std::size_t> idx;
  for (std::size_t j = 0; j < l.tracks.size(); ++j) {
    if (j != m && l.dist_mean[l.pair(m, j)] > 5.0F) {
      idx.push_back(j);
    }
  }
  std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) {
    return l.dist_std[l.pair(m, a)] < l.dist_std[l.pair(m, b)];
  });
  return idx;
}

// Error accumulator per method and gap length.
struct Acc {
  double sum2 = 0.0;
  double sum = 0.0;
  double n = 0.0;
  void add(double e) {
    sum2 += e * e;
    sum += e;
    n += 1.0;
  }
  [[nodiscard]] double rmse() const { return n > 0 ? std::sqrt(sum2 / n) : kNaN; }
  [[nodiscard]] double mean() const { return n > 0 ? sum / n : kNaN; }
  void merge(const Acc& o) {
    sum2 += o.sum2;
    sum += o.sum;
    n += o.n;
  }
};

// methods x gaps
using Table = std::map<std::string, std::map<int, Acc>>;

std::vector<std::string> method_order() {
  std::vector<std::string> m;
  for (int n = kMinN; n <= kMaxN; ++n) {
    m.push_back("avgvel n=" + std::to_string(n));
  }
  for (int n = kMinN; n <= kMaxN; ++n) {
    m.push_back("avgvel smoothed n=" + std::to_string(n));
  }
  for (const char* s :
       {"kalman order 2", "kalman order 3", "kalman order 4", "polynomial deg 2 (20 fr)",
        "rigid cluster (4 most stable)", "avgvel n=12 + distance constraints", "linear", "pchip",
        "spline (not-a-knot)", "hermite (ls slopes)"}) {
    m.emplace_back(s);
  }
  return m;
}

bool is_realtime(const std::string& m) {
  return m.rfind("linear", 0) != 0 && m.rfind("pchip", 0) != 0 && m.rfind("spline", 0) != 0 &&
         m.rfind("hermite", 0) != 0;
}

struct Classes {
  bool cluster = false;
  int speed_tercile = 1;  // 0 slow, 1 middle, 2 fast
};

// One gap trial for marker m of recording l: gap frames [s, s+g).
void run_trial(const Loaded& l, std::size_t m, int s, int g, const Options& opt,
               const std::vector<std::size_t>& nbrs, Table& table) {
  const Track& tr = l.tracks[m];
  const auto frame = [&](int f) -> const Vec3f& { return tr.p[static_cast<std::size_t>(f)]; };
  auto score = [&](const std::string& name, const std::vector<Vec3f>& pred) {
    Acc& a = table[name][g];
    for (int k = 0; k < g; ++k) {
      a.add(static_cast<double>((pred[static_cast<std::size_t>(k)] - frame(s + k)).norm()));
    }
  };
  std::vector<Vec3f> pred(static_cast<std::size_t>(g));
  const std::size_t ug = static_cast<std::size_t>(g);

  // History (oldest first) of the last opt.history frames before the gap.
  const int h = opt.history;
  std::vector<Vec3f> hist(tr.p.begin() + (s - h), tr.p.begin() + s);

  // Average velocity, unsmoothed and smoothed (RTS order 3 over the last 50 frames).
  std::vector<Vec3f> smoothed(hist.end() - kSmoothFrames, hist.end());
  {
    const dsp::KalmanParams kp =
        dsp::default_kalman_params(dsp::KalmanOrder::kAcceleration, static_cast<float>(l.rate_hz));
    std::vector<double> scratch(dsp::rts_scratch_doubles(smoothed.size()));
    if (dsp::rts_smooth_segment(
            kp, smoothed[0].data(), nullptr, smoothed.size(), smoothed[0].data(), nullptr, nullptr,
            dsp::RtsScratch{scratch.data(), scratch.size()}) != core::Status::kOk) {
      throw Error("accuracy: RTS smoothing failed on " + l.label);
    }
  }
  for (int n = kMinN; n <= kMaxN; ++n) {
    const Vec3f v = dsp::average_velocity_mm_per_frame(hist.data(), h, n);
    for (std::size_t k = 0; k < ug; ++k) {
      pred[k] = hist.back() + v * static_cast<float>(k + 1);
    }
    score("avgvel n=" + std::to_string(n), pred);
    const Vec3f vs = dsp::average_velocity_mm_per_frame(smoothed.data(), kSmoothFrames, n);
    for (std::size_t k = 0; k < ug; ++k) {
      pred[k] = smoothed.back() + vs * static_cast<float>(k + 1);
    }
    score("avgvel smoothed n=" + std::to_string(n), pred);
  }

  // Kalman: filter over up to 200 frames before the gap, then predict ahead.
  for (int order = 2; order <= 4; ++order) {
    dsp::Kalman3 k;
    if (k.configure(dsp::default_kalman_params(static_cast<dsp::KalmanOrder>(order),
                                               static_cast<float>(l.rate_hz))) !=
        core::Status::kOk) {
      throw Error("accuracy: Kalman configure failed");
    }
    const int start = std::max(0, s - 200);
    k.reset(frame(start));
    for (int f = start + 1; f < s; ++f) {
      k.step(frame(f));
    }
    for (std::size_t a = 0; a < ug; ++a) {
      pred[a] = k.predict_ahead(static_cast<int>(a + 1));
    }
    score("kalman order " + std::to_string(order), pred);
  }

  // Polynomial reference.
  for (std::size_t a = 0; a < ug; ++a) {
    if (dsp::polynomial_extrapolate(hist.data(), h, 20, 2, static_cast<int>(a + 1), &pred[a]) !=
        core::Status::kOk) {
      pred[a] = hist.back();
    }
  }
  score("polynomial deg 2 (20 fr)", pred);

  // Rigid cluster: the 4 neighbours with the most stable distances; reference layout = the last
  // frame before the gap; every gap frame fits the neighbours and maps the target.
  {
    dsp::ClusterPoints ref;
    const std::size_t members = std::min<std::size_t>(4, nbrs.size());
    for (std::size_t j = 0; j < members; ++j) {
      (void)ref.push_back(l.tracks[nbrs[j]].p[static_cast<std::size_t>(s - 1)]);
    }
    (void)ref.push_back(frame(s - 1));
    const std::uint32_t mask = (1U << members) - 1U;
    const Vec3f v = dsp::average_velocity_mm_per_frame(hist.data(), h, 12);
    for (std::size_t a = 0; a < ug; ++a) {
      dsp::ClusterPoints obs;
      for (std::size_t j = 0; j < members; ++j) {
        (void)obs.push_back(l.tracks[nbrs[j]].p[static_cast<std::size_t>(s) + a]);
      }
      (void)obs.push_back(Vec3f::Zero());
      const dsp::RigidFitResult fit = dsp::fit_rigid(ref, obs, mask);
      pred[a] = fit.status == dsp::RigidFitStatus::kOk
                    ? fit.transform.apply(ref[members])
                    : Vec3f(hist.back() + v * static_cast<float>(a + 1));
    }
    score("rigid cluster (4 most stable)", pred);
  }

  // Distance constraints: average velocity n=12 from the last frame, each frame corrected against
  // the 3 most stable neighbours (their real positions, expected distance = trial mean/std).
  {
    const Vec3f v = dsp::average_velocity_mm_per_frame(hist.data(), h, 12);
    Vec3f pos = hist.back();
    const std::size_t members = std::min<std::size_t>(3, nbrs.size());
    for (std::size_t a = 0; a < ug; ++a) {
      dsp::NeighbourList nl;
      for (std::size_t j = 0; j < members; ++j) {
        dsp::DistanceConstraint c;
        c.neighbour_mm = l.tracks[nbrs[j]].p[static_cast<std::size_t>(s) + a];
        c.mean_mm = l.dist_mean[l.pair(m, nbrs[j])];
        c.std_mm = l.dist_std[l.pair(m, nbrs[j])];
        (void)nl.push_back(c);
      }
      pos = dsp::correct_distances(Vec3f(pos + v), nl).pos_mm;
      pred[a] = pos;
    }
    score("avgvel n=12 + distance constraints", pred);
  }

  // Interpolators: knots_each_side samples on each side of the gap.
  {
    const int ke = opt.knots_each_side;
    std::vector<double> t;
    std::vector<int> fr;
    for (int f = s - ke; f < s; ++f) {
      fr.push_back(f);
    }
    for (int f = s + g; f < s + g + ke; ++f) {
      fr.push_back(f);
    }
    for (int f : fr) {
      t.push_back(static_cast<double>(f));
    }
    std::vector<double> tq(ug);
    for (std::size_t a = 0; a < ug; ++a) {
      tq[a] = static_cast<double>(s) + static_cast<double>(a);
    }
    std::vector<double> y(fr.size());
    std::vector<double> yq(ug);
    std::vector<double> scratch(dsp::interpolate_scratch_size(fr.size()));
    const std::pair<dsp::InterpMethod, const char*> methods[] = {
        {dsp::InterpMethod::kLinear, "linear"},
        {dsp::InterpMethod::kPchip, "pchip"},
        {dsp::InterpMethod::kSplineNotAKnot, "spline (not-a-knot)"},
        {dsp::InterpMethod::kHermite, "hermite (ls slopes)"}};
    for (const auto& [method, name] : methods) {
      for (int c = 0; c < 3; ++c) {
        for (std::size_t i = 0; i < fr.size(); ++i) {
          y[i] = static_cast<double>(tr.p[static_cast<std::size_t>(fr[i])](c));
        }
        if (dsp::interpolate(method, t.data(), y.data(), fr.size(), static_cast<std::size_t>(ke),
                             tq.data(), yq.data(), ug, scratch.data(),
                             scratch.size()) != core::Status::kOk) {
          throw Error(std::string("accuracy: interpolation failed: ") + name);
        }
        for (std::size_t a = 0; a < ug; ++a) {
          pred[a](c) = static_cast<float>(yq[a]);
        }
      }
      score(name, pred);
    }
  }
}

std::string fmt(double v, int prec = 2) {
  if (!std::isfinite(v)) {
    return "-";
  }
  std::ostringstream s;
  s << std::fixed << std::setprecision(prec) << v;
  return s.str();
}

void write_table(std::ostream& out, const std::string& title, const Table& t,
                 const std::vector<std::string>& rows, const std::vector<int>& gaps) {
  out << "\n#### " << title << "\n\n";
  if (t.empty()) {
    out << "(no trials)\n";
    return;
  }
  std::map<int, double> best;
  std::map<int, double> trials;
  for (int g : gaps) {
    best[g] = kInf;
    for (const auto& [name, per] : t) {
      auto it = per.find(g);
      if (it != per.end() && it->second.n > 0) {
        best[g] = std::min(best[g], it->second.rmse());
        trials[g] = it->second.n / static_cast<double>(g);
      }
    }
  }
  out << "| method |";
  for (int g : gaps) {
    out << " " << g << " fr |";
  }
  out << "\n|---|";
  for (std::size_t i = 0; i < gaps.size(); ++i) {
    out << "---|";
  }
  out << "\n";
  for (const std::string& r : rows) {
    auto it = t.find(r);
    if (it == t.end()) {
      continue;
    }
    out << "| " << r << " |";
    for (int g : gaps) {
      auto jt = it->second.find(g);
      if (jt == it->second.end() || jt->second.n == 0) {
        out << " - |";
        continue;
      }
      const double rm = jt->second.rmse();
      out << " " << fmt(rm / best[g]) << " (" << fmt(rm, 1) << " / " << fmt(jt->second.mean(), 1)
          << ") |";
    }
    out << "\n";
  }
  out << "\nCells: RMSE normalised to the best method of this table for that gap length "
         "(1.00 = best), then (RMSE / mean error) in mm over all gap frames. Trials per gap "
         "length: ";
  for (int g : gaps) {
    out << g << " fr: " << static_cast<long>(trials[g]) << (g == gaps.back() ? "" : ", ");
  }
  out << ".\n";
}

std::vector<std::string> headline_rows(const Table& t, const std::vector<int>& gaps) {
  // Best unsmoothed and smoothed n by mean normalised RMSE over the gap lengths.
  auto best_n = [&](const std::string& prefix) {
    double best = kInf;
    int bn = 12;
    for (int n = kMinN; n <= kMaxN; ++n) {
      auto it = t.find(prefix + std::to_string(n));
      if (it == t.end()) {
        continue;
      }
      double s = 0.0;
      for (int g : gaps) {
        auto jt = it->second.find(g);
        s += jt == it->second.end() ? 0.0 : std::log(jt->second.rmse());
      }
      if (s < best) {
        best = s;
        bn = n;
      }
    }
    return bn;
  };
  const int bu = best_n("avgvel n=");
  const int bs = best_n("avgvel smoothed n=");
  std::vector<std::string> rows;
  for (int n : {2, 3, 12, 22}) {
    rows.push_back("avgvel n=" + std::to_string(n));
  }
  if (bu != 2 && bu != 3 && bu != 12 && bu != 22) {
    rows.push_back("avgvel n=" + std::to_string(bu));
  }
  for (int n : {2, 13}) {
    rows.push_back("avgvel smoothed n=" + std::to_string(n));
  }
  if (bs != 2 && bs != 13) {
    rows.push_back("avgvel smoothed n=" + std::to_string(bs));
  }
  for (const std::string& m : method_order()) {
    if (m.rfind("avgvel n=", 0) != 0 && m.rfind("avgvel smoothed", 0) != 0) {
      rows.push_back(m);
    }
  }
  rows.push_back("avgvel n=12 + distance constraints");
  std::sort(rows.begin(), rows.end());
  rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
  std::vector<std::string> ordered;
  for (const std::string& m : method_order()) {
    if (std::find(rows.begin(), rows.end(), m) != rows.end()) {
      ordered.push_back(m);
    }
  }
  return ordered;
}

}  // namespace

void run_gap_study(const std::vector<std::string>& paths, const Options& opt, std::ostream& out) {
  std::mt19937 rng(opt.seed);
  Table all;
  Table cluster;
  Table no_cluster;
  Table fast;
  Table slow;
  Table realtime_only;
  std::vector<std::pair<std::string, Table>> per_rec;
  out << "### Recordings\n\n| recording | rate (Hz) | frames | markers complete / total | "
         "with rigid cluster |\n|---|---|---|---|---|\n";
  std::ostringstream body;
  for (const std::string& path : paths) {
    const Loaded l = load(path);
    const int need = opt.history + opt.context_after;
    Table rec;
    int with_cluster = 0;
    // Speed terciles within the recording.
    std::vector<double> speeds;
    for (const Track& t : l.tracks) {
      speeds.push_back(t.rms_speed);
    }
    std::vector<double> sorted = speeds;
    std::sort(sorted.begin(), sorted.end());
    const double lo = sorted.empty() ? 0.0 : sorted[sorted.size() / 3];
    const double hi = sorted.empty() ? 0.0 : sorted[(2 * sorted.size()) / 3];
    for (std::size_t m = 0; m < l.tracks.size(); ++m) {
      const std::vector<std::size_t> nbrs = stable_neighbours(l, m);
      if (nbrs.size() < 3) {
        continue;
      }
      const float mean_std = (l.dist_std[l.pair(m, nbrs[0])] + l.dist_std[l.pair(m, nbrs[1])] +
                              l.dist_std[l.pair(m, nbrs[2])]) /
                             3.0F;
      Classes cls;
      cls.cluster = mean_std < opt.rigid_std_mm;
      cls.speed_tercile = l.tracks[m].rms_speed < lo ? 0 : (l.tracks[m].rms_speed >= hi ? 2 : 1);
      with_cluster += cls.cluster ? 1 : 0;
      for (int g : opt.gaps) {
        const int span = static_cast<int>(l.frames) - need - g;
        if (span <= 0) {
          continue;
        }
        std::uniform_int_distribution<int> pick(opt.history, opt.history + span);
        Table one;
        for (int k = 0; k < opt.trials_per_marker; ++k) {
          run_trial(l, m, pick(rng), g, opt, nbrs, one);
        }
        for (const auto& [name, per] : one) {
          for (const auto& [gg, acc] : per) {
            rec[name][gg].merge(acc);
            all[name][gg].merge(acc);
            (cls.cluster ? cluster : no_cluster)[name][gg].merge(acc);
            if (cls.speed_tercile == 2) {
              fast[name][gg].merge(acc);
            } else if (cls.speed_tercile == 0) {
              slow[name][gg].merge(acc);
            }
          }
        }
      }
    }
    out << "| " << l.label << " | " << fmt(l.rate_hz, 1) << " | " << l.frames << " | "
        << l.tracks.size() << " / " << l.markers_total << " | " << with_cluster << " |\n";
    per_rec.emplace_back(l.label + " (" + fmt(l.rate_hz, 0) + " Hz)", std::move(rec));
  }
  const std::vector<std::string> rows = headline_rows(all, opt.gaps);
  write_table(out, "All markers, all recordings", all, rows, opt.gaps);
  write_table(out,
              "Markers with a rigid cluster (3 most stable neighbours: distance std < " +
                  fmt(static_cast<double>(opt.rigid_std_mm), 1) + " mm)",
              cluster, rows, opt.gaps);
  write_table(out, "Markers without a rigid cluster", no_cluster, rows, opt.gaps);
  write_table(out, "Fast markers (top third by RMS speed in their recording; mostly distal)", fast,
              rows, opt.gaps);
  write_table(out, "Slow markers (bottom third by RMS speed; mostly proximal/trunk)", slow, rows,
              opt.gaps);
  // Average velocity: the n sweep.
  out << "\n#### Average velocity: RMSE (mm) by n, all markers\n\n| n |";
  for (int g : opt.gaps) {
    out << " " << g << " fr |";
  }
  out << "\n|---|";
  for (std::size_t i = 0; i < opt.gaps.size(); ++i) {
    out << "---|";
  }
  out << "\n";
  for (int n = kMinN; n <= kMaxN; ++n) {
    out << "| " << n << " |";
    for (int g : opt.gaps) {
      out << " " << fmt(all["avgvel n=" + std::to_string(n)][g].rmse(), 1) << " / "
          << fmt(all["avgvel smoothed n=" + std::to_string(n)][g].rmse(), 1) << " |";
    }
    out << "\n";
  }
  out << "\nCells: unsmoothed / smoothed (RTS order 3 over the last 50 frames) RMSE in mm.\n";
  for (auto& [label, t] : per_rec) {
    write_table(out, "Per recording: " + label, t, rows, opt.gaps);
  }
  // Winners.
  out << "\n#### Best method per gap length (lowest RMSE)\n\n| class | ";
  for (int g : opt.gaps) {
    out << g << " fr | ";
  }
  out << "\n|---|";
  for (std::size_t i = 0; i < opt.gaps.size(); ++i) {
    out << "---|";
  }
  out << "\n";
  const std::pair<const char*, const Table*> classes[] = {{"all", &all},
                                                          {"rigid cluster", &cluster},
                                                          {"no cluster", &no_cluster},
                                                          {"fast", &fast},
                                                          {"slow", &slow}};
  for (bool rt : {false, true}) {
    for (const auto& [cname, tab] : classes) {
      out << "| " << cname << (rt ? " (real-time only)" : " (any)") << " |";
      for (int g : opt.gaps) {
        std::string best = "-";
        double bv = kInf;
        for (const auto& [name, per] : *tab) {
          if (rt && !is_realtime(name)) {
            continue;
          }
          auto it = per.find(g);
          if (it != per.end() && it->second.n > 0 && it->second.rmse() < bv) {
            bv = it->second.rmse();
            best = name;
          }
        }
        out << " " << best << " (" << fmt(bv, 1) << ") |";
      }
      out << "\n";
    }
  }
  (void)realtime_only;
  (void)body;
}

void run_kalman_tuning(const std::vector<std::string>& paths, const Options& opt,
                       std::ostream& out) {
  // Grid of q (decades in quarter steps) x r; for each order, the negative log-likelihood of the
  // innovations (per sample), the one-step-ahead RMSE and the RMSE of 10- and 30-frame
  // predictions from gap starts every 17 frames.
  const std::array<double, 7> rs = {0.03, 0.1, 0.25, 0.5, 1.0, 2.0, 4.0};
  out << "| recording | order | ML q | ML r (mm) | 1-step RMSE at ML (mm) | ML q at r = 1 mm | q "
         "best 1-step | q best 10-fr pred (RMSE mm) | q best 30-fr pred (RMSE mm) |\n"
         "|---|---|---|---|---|---|---|---|---|\n";
  for (const std::string& path : paths) {
    const Loaded l = load(path);
    for (int order = 2; order <= 4; ++order) {
      const double qlo = order == 2 ? 1e3 : (order == 3 ? 1e5 : 1e7);
      std::vector<double> qs;
      for (int i = 0; i <= 40; ++i) {
        qs.push_back(qlo * std::pow(10.0, 0.25 * i));
      }
      double best_nll = kInf;
      double best_nll_r1 = kInf;
      double q_r1 = 0.0;
      double best_q = 0.0;
      double best_r = 0.0;
      double best_1s_at_ml = 0.0;
      double best_1s = kInf;
      double q_1s = 0.0;
      double best10 = kInf;
      double q10 = 0.0;
      double best30 = kInf;
      double q30 = 0.0;
      for (double q : qs) {
        for (double r : rs) {
          dsp::KalmanParams p = dsp::default_kalman_params(static_cast<dsp::KalmanOrder>(order),
                                                           static_cast<float>(l.rate_hz));
          p.process_noise = static_cast<float>(q);
          p.measurement_noise_mm = static_cast<float>(r);
          double nll = 0.0;
          double e2 = 0.0;
          double cnt = 0.0;
          Acc a10;
          Acc a30;
          const bool predict = r == 1.0;  // prediction depends on q/r^2 only: one r suffices
          for (const Track& t : l.tracks) {
            dsp::Kalman3 k;
            if (k.configure(p) != core::Status::kOk) {
              throw Error("tuning: bad parameters");
            }
            k.reset(t.p[0]);
            for (std::size_t f = 1; f < t.p.size(); ++f) {
              if (predict && f >= static_cast<std::size_t>(opt.history) && f % 17 == 0) {
                for (int g : {10, 30}) {
                  if (f + static_cast<std::size_t>(g) < t.p.size()) {
                    const Vec3f pr = k.predict_ahead(g);
                    (g == 10 ? a10 : a30)
                        .add(static_cast<double>(
                            (pr - t.p[f - 1 + static_cast<std::size_t>(g)]).norm()));
                  }
                }
              }
              k.step(t.p[f]);
              if (f >= 20) {  // skip the start-up transient
                const double s = k.last_innovation_variance_mm2();
                const double d2 = static_cast<double>(k.last_innovation_mm().squaredNorm());
                nll += 0.5 * (3.0 * std::log(2.0 * kPi * s) + d2 / s);
                e2 += d2;
                cnt += 1.0;
              }
            }
          }
          if (cnt == 0.0) {
            continue;
          }
          nll /= cnt;
          if (nll < best_nll) {
            best_nll = nll;
            best_q = q;
            best_r = r;
            best_1s_at_ml = std::sqrt(e2 / cnt);
          }
          if (predict && nll < best_nll_r1) {
            best_nll_r1 = nll;
            q_r1 = q;
          }
          if (predict) {
            if (std::sqrt(e2 / cnt) < best_1s) {
              best_1s = std::sqrt(e2 / cnt);
              q_1s = q;
            }
            if (a10.rmse() < best10) {
              best10 = a10.rmse();
              q10 = q;
            }
            if (a30.rmse() < best30) {
              best30 = a30.rmse();
              q30 = q;
            }
          }
        }
      }
      char buf[512];
      std::snprintf(
          buf, sizeof buf,
          "| %s (%.0f Hz) | %d | %.3g | %.2f | %.3f | %.3g | %.3g | %.3g (%.2f) | %.3g (%.2f) |\n",
          l.label.c_str(), l.rate_hz, order, best_q, best_r, best_1s_at_ml, q_r1, q_1s, q10, best10,
          q30, best30);
      out << buf;
    }
  }
}

}  // namespace host_sim::accuracy
