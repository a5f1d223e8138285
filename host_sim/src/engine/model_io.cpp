#include "host_sim/engine/model_io.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

#include <Eigen/Geometry>

#include "core/dsp/distance_constraints.hpp"
#include "core/dsp/rigid_fit.hpp"
#include "firmware/model_file.hpp"
#include "host_sim/error.hpp"
#include "host_sim/io/recording_io.hpp"

namespace host_sim::engine {

using core::engine::MarkerIndex;
using core::engine::MarkerModel;

std::string marker_name(const MarkerModel& m, std::size_t i) {
  return firmware::model_marker_name(m, i);
}

namespace {

bool is_unlabeled(const std::string& name) {
  return name.empty() || name[0] == '*';
}

double estimate_noise_mm(const Recording& r, const std::vector<std::size_t>& cols, std::size_t f0,
                         std::size_t f1) {
  // e = x[t] - (x[t-1] + x[t+1]) / 2 has variance 1.5 sigma^2 for white noise; the median of
  // |e| is robust to the motion that leaks in at low rates.
  std::vector<float> e;
  for (std::size_t c : cols) {
    for (std::size_t f = f0 + 1; f + 1 < f1; f += 1) {
      if (!r.has(f - 1, c) || !r.has(f, c) || !r.has(f + 1, c)) {
        continue;
      }
      const Eigen::Vector3f d = r.pos(f, c) - 0.5F * (r.pos(f - 1, c) + r.pos(f + 1, c));
      for (int k = 0; k < 3; ++k) {
        e.push_back(std::fabs(d[k]));
      }
    }
  }
  if (e.empty()) {
    return 1.0;
  }
  std::nth_element(e.begin(), e.begin() + static_cast<std::ptrdiff_t>(e.size() / 2), e.end());
  const double med = static_cast<double>(e[e.size() / 2]);
  return std::clamp(med / 0.6745 / std::sqrt(1.5), 0.1, 5.0);
}

// The distance between columns a and b in every frame of [f0, f1) where both are present.
std::vector<double> pair_distances(const Recording& r, std::size_t a, std::size_t b, std::size_t f0,
                                   std::size_t f1) {
  std::vector<double> d;
  for (std::size_t f = f0; f < f1; ++f) {
    if (r.has(f, a) && r.has(f, b)) {
      d.push_back(static_cast<double>((r.pos(f, b) - r.pos(f, a)).norm()));
    }
  }
  return d;
}

// The q-quantile of the sorted values v (0 <= q <= 1), linear between order statistics.
double quantile_of_sorted(const std::vector<double>& v, double q) {
  if (v.empty()) {
    return 0.0;
  }
  const double pos = std::clamp(q, 0.0, 1.0) * static_cast<double>(v.size() - 1);
  const auto k = static_cast<std::size_t>(pos);
  const double frac = pos - static_cast<double>(k);
  return k + 1 < v.size() ? v[k] + frac * (v[k + 1] - v[k]) : v[k];
}

}  // namespace

MarkerModel names_only_model(const Recording& r, float noise_mm) {
  MarkerModel m;
  for (std::size_t i = 0; i < r.marker_count() && i < core::kMaxMarkers; ++i) {
    if (m.add_marker(r.names[i].c_str()) != core::Status::kOk) {
      throw Error("model: cannot add marker '" + r.names[i] + "'");
    }
  }
  m.noise_mm = noise_mm;
  m.rate_hz = static_cast<float>(r.rate_hz);
  return m;
}

namespace {

// Normalised signed volume of four points (see core::engine::Chirality); NaN when degenerate.
double signed_volume(const core::Vec3f& a, const core::Vec3f& b, const core::Vec3f& c,
                     const core::Vec3f& d) {
  const Eigen::Vector3d u = (b - a).cast<double>();
  const Eigen::Vector3d v = (c - a).cast<double>();
  const Eigen::Vector3d w = (d - a).cast<double>();
  const double len = u.norm() * v.norm() * w.norm();
  return len > 0.0 ? u.cross(v).dot(w) / len : std::nan("");
}

void learn_chiralities(const Recording& r, const std::vector<std::size_t>& cols, std::size_t f0,
                       std::size_t f1, const LearnOptions& o, MarkerModel& m) {
  const std::size_t n = cols.size();
  std::vector<std::vector<std::size_t>> nb(n);
  for (const core::engine::DistanceConstraint& c : m.constraints) {
    nb[c.a].push_back(c.b);
    nb[c.b].push_back(c.a);
  }
  const std::size_t step = std::max<std::size_t>(1, (f1 - f0) / 2000);
  std::vector<double> xs;
  for (const core::engine::DistanceConstraint& pc : m.constraints) {
    if (static_cast<double>(pc.mean_mm) > o.chirality_max_pair_mm) {
      continue;
    }
    const int ca = m.cluster_of(pc.a);
    if (ca >= 0 && ca == m.cluster_of(pc.b)) {
      continue;  // a rigid cluster's fit already rejects its mirror image
    }
    std::vector<std::size_t> cand;
    for (std::size_t k : nb[pc.a]) {
      cand.push_back(k);
    }
    for (std::size_t k : nb[pc.b]) {
      cand.push_back(k);
    }
    std::sort(cand.begin(), cand.end());
    cand.erase(std::unique(cand.begin(), cand.end()), cand.end());
    cand.erase(std::remove_if(cand.begin(), cand.end(),
                              [&](std::size_t k) { return k == pc.a || k == pc.b; }),
               cand.end());
    struct Found {
      double q1;
      core::engine::Chirality c;
    };
    std::vector<Found> found;
    for (std::size_t i = 0; i < cand.size(); ++i) {
      for (std::size_t j = i + 1; j < cand.size(); ++j) {
        const std::array<std::size_t, 4> q{pc.a, pc.b, cand[i], cand[j]};
        xs.clear();
        for (std::size_t f = f0; f < f1; f += step) {
          bool all = true;
          for (std::size_t k : q) {
            all = all && r.has(f, cols[k]);
          }
          if (!all) {
            continue;
          }
          const double x = signed_volume(r.pos(f, cols[q[0]]), r.pos(f, cols[q[1]]),
                                         r.pos(f, cols[q[2]]), r.pos(f, cols[q[3]]));
          if (std::isfinite(x)) {
            xs.push_back(x);
          }
        }
        if (xs.size() < 20 || static_cast<double>(xs.size()) <
                                  o.min_covisible_share * static_cast<double>((f1 - f0) / step)) {
          continue;
        }
        const auto pos = static_cast<double>(
            std::count_if(xs.begin(), xs.end(), [](double x) { return x > 0.0; }));
        const double share_pos = pos / static_cast<double>(xs.size());
        const int sign = share_pos >= 0.5 ? 1 : -1;
        if (std::max(share_pos, 1.0 - share_pos) < o.chirality_share) {
          continue;
        }
        for (double& x : xs) {
          x *= sign;
        }
        const std::size_t k1 = xs.size() / 100;
        std::nth_element(xs.begin(), xs.begin() + static_cast<std::ptrdiff_t>(k1), xs.end());
        const double q1 = xs[k1];
        if (q1 < o.chirality_min_abs) {
          continue;
        }
        core::engine::Chirality c;
        c.a = pc.a;
        c.b = pc.b;
        c.c = static_cast<MarkerIndex>(cand[i]);
        c.d = static_cast<MarkerIndex>(cand[j]);
        c.min_abs = static_cast<float>(std::min(q1, 1.0));
        c.sign = static_cast<std::int8_t>(sign);
        found.push_back({q1, c});
      }
    }
    std::stable_sort(found.begin(), found.end(),
                     [](const Found& x, const Found& y) { return x.q1 > y.q1; });
    for (std::size_t k = 0; k < found.size() && k < o.chiralities_per_pair; ++k) {
      if (m.add_chirality(found[k].c) != core::Status::kOk) {
        return;  // capacity
      }
    }
  }
}

}  // namespace

MarkerModel learn_model(const Recording& r, const LearnOptions& o) {
  std::vector<std::size_t> cols;
  for (std::size_t i = 0; i < r.marker_count(); ++i) {
    if (!is_unlabeled(r.names[i])) {
      cols.push_back(i);
    }
  }
  if (cols.empty()) {
    throw Error("model: the recording has no labeled markers (all columns are unlabeled '*N')");
  }
  if (cols.size() > core::kMaxMarkers) {
    throw Error("model: " + std::to_string(cols.size()) + " labeled markers, at most " +
                std::to_string(core::kMaxMarkers) + " supported");
  }
  const std::size_t f0 = std::min(o.first_frame, r.frame_count());
  const std::size_t f1 =
      o.last_frame == 0 ? r.frame_count() : std::min(o.last_frame, r.frame_count());
  if (f1 <= f0 + 2) {
    throw Error("model: fewer than 3 frames to learn from");
  }
  const std::size_t n = cols.size();
  MarkerModel m;
  for (std::size_t c : cols) {
    if (m.add_marker(r.names[c].c_str()) != core::Status::kOk) {
      throw Error("model: cannot add marker '" + r.names[c] + "'");
    }
  }
  m.rate_hz = static_cast<float>(r.rate_hz);
  m.noise_mm = static_cast<float>(estimate_noise_mm(r, cols, f0, f1));

  // Pair statistics.
  std::vector<core::dsp::DistanceStats> stats(n * n);
  std::vector<std::size_t> seen(n, 0);
  double extent = 0.0;
  for (std::size_t f = f0; f < f1; ++f) {
    for (std::size_t i = 0; i < n; ++i) {
      if (!r.has(f, cols[i])) {
        continue;
      }
      ++seen[i];
      const Eigen::Vector3f pi = r.pos(f, cols[i]);
      for (std::size_t j = i + 1; j < n; ++j) {
        if (!r.has(f, cols[j])) {
          continue;
        }
        const double d = static_cast<double>((r.pos(f, cols[j]) - pi).norm());
        stats[i * n + j].add(d);
        extent = std::max(extent, d);
      }
    }
  }
  m.extent_mm = static_cast<float>(extent);
  auto usable = [&](std::size_t i, std::size_t j) {
    const std::size_t a = std::min(i, j);
    const std::size_t b = std::max(i, j);
    const auto& s = stats[a * n + b];
    const std::size_t both = std::min(seen[a], seen[b]);
    return both > 2 && s.count() >= 3 &&
           static_cast<double>(s.count()) >= o.min_covisible_share * static_cast<double>(both) &&
           s.mean_mm() > 1.0F;
  };
  auto pair_std = [&](std::size_t i, std::size_t j) {
    return static_cast<double>(stats[std::min(i, j) * n + std::max(i, j)].std_mm());
  };
  auto pair_mean = [&](std::size_t i, std::size_t j) {
    return static_cast<double>(stats[std::min(i, j) * n + std::max(i, j)].mean_mm());
  };
  auto rigid = [&](std::size_t i, std::size_t j) {
    return usable(i, j) &&
           pair_std(i, j) < std::max(o.cluster_std_mm, o.cluster_std_rel * pair_mean(i, j));
  };

  // Clusters: greedy cliques of rigid pairs, most connected marker first.
  std::vector<int> cluster_of(n, -1);
  for (;;) {
    std::size_t seed = n;
    std::size_t best_deg = 1;
    for (std::size_t i = 0; i < n; ++i) {
      if (cluster_of[i] != -1) {
        continue;  // clustered, or tried as a seed already
      }
      std::size_t deg = 0;
      for (std::size_t j = 0; j < n; ++j) {
        deg += (j != i && cluster_of[j] < 0 && rigid(i, j)) ? 1 : 0;
      }
      if (deg > best_deg) {
        best_deg = deg;
        seed = i;
      }
    }
    if (seed == n || m.clusters.full()) {
      break;
    }
    std::vector<std::size_t> members{seed};
    for (;;) {
      std::size_t add = n;
      double add_score = 1e30;
      for (std::size_t j = 0; j < n; ++j) {
        if (cluster_of[j] >= 0 || std::find(members.begin(), members.end(), j) != members.end()) {
          continue;
        }
        bool all = true;
        double score = 0.0;
        for (std::size_t k : members) {
          all = all && rigid(j, k);
          score += pair_std(j, k);
        }
        if (all && score < add_score) {
          add_score = score;
          add = j;
        }
      }
      if (add == n || members.size() >= core::engine::kMaxClusterMembers) {
        break;
      }
      members.push_back(add);
    }
    if (members.size() < 3) {
      cluster_of[seed] = -2;  // no cluster around it; do not seed from it again
      continue;
    }
    cluster_of[seed] = -2;  // whatever happens below, never seed from it again
    // Layout: Procrustes mean over frames where the whole cluster is visible.
    std::vector<std::size_t> frames;
    for (std::size_t f = f0; f < f1; ++f) {
      bool all = true;
      for (std::size_t k : members) {
        all = all && r.has(f, cols[k]);
      }
      if (all) {
        frames.push_back(f);
      }
    }
    if (frames.empty()) {
      cluster_of[seed] = -2;
      continue;
    }
    const std::size_t step = std::max<std::size_t>(1, frames.size() / 400);
    std::vector<core::Vec3f> ref(members.size());
    for (std::size_t k = 0; k < members.size(); ++k) {
      ref[k] = r.pos(frames[frames.size() / 2], cols[members[k]]);
    }
    for (int iter = 0; iter < 2; ++iter) {
      std::vector<core::Vec3f> acc(members.size(), core::Vec3f::Zero());
      std::size_t used = 0;
      for (std::size_t fi = 0; fi < frames.size(); fi += step) {
        std::vector<core::Vec3f> obs(members.size());
        for (std::size_t k = 0; k < members.size(); ++k) {
          obs[k] = r.pos(frames[fi], cols[members[k]]);
        }
        const auto mask = static_cast<std::uint32_t>((1U << members.size()) - 1U);
        const core::dsp::RigidFitResult fit =
            core::dsp::fit_rigid(ref.data(), obs.data(), members.size(), mask);
        if (fit.status != core::dsp::RigidFitStatus::kOk) {
          continue;
        }
        for (std::size_t k = 0; k < members.size(); ++k) {
          acc[k] += fit.transform.rotation.transpose() * (obs[k] - fit.transform.translation_mm);
        }
        ++used;
      }
      if (used == 0) {
        break;
      }
      for (std::size_t k = 0; k < members.size(); ++k) {
        ref[k] = acc[k] / static_cast<float>(used);
      }
    }
    std::vector<MarkerIndex> idx;
    for (std::size_t k : members) {
      idx.push_back(static_cast<MarkerIndex>(k));
    }
    if (m.add_cluster(idx.data(), ref.data(), idx.size()) != core::Status::kOk) {
      cluster_of[seed] = -2;
      continue;
    }
    for (std::size_t k : members) {
      cluster_of[k] = static_cast<int>(m.clusters.size() - 1);
    }
  }

  // Constraints: each marker's most stable pairs.
  std::vector<std::uint8_t> chosen(n * n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<std::pair<double, std::size_t>> c;
    for (std::size_t j = 0; j < n; ++j) {
      if (j != i && usable(i, j) && pair_std(i, j) <= o.constraint_std_max_mm) {
        c.emplace_back(pair_std(i, j) / std::sqrt(pair_mean(i, j)), j);
      }
    }
    std::sort(c.begin(), c.end());
    for (std::size_t k = 0; k < c.size() && k < o.constraints_per_marker; ++k) {
      const std::size_t j = c[k].second;
      chosen[std::min(i, j) * n + std::max(i, j)] = 1;
    }
    // The most stable pairs of a marker usually lie on its own segment; a few to other segments
    // connect the constraint graph, so that identification can tell one segment from its
    // mirror image on the other side of the body.
    std::size_t cross = 0;
    for (std::size_t k = 0; k < c.size() && cross < o.cross_constraints_per_marker; ++k) {
      const std::size_t j = c[k].second;
      if (cluster_of[i] >= 0 && cluster_of[i] == cluster_of[j]) {
        continue;
      }
      ++cross;
      chosen[std::min(i, j) * n + std::max(i, j)] = 1;
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      if (chosen[i * n + j] == 0) {
        continue;
      }
      const float mean = stats[i * n + j].mean_mm();
      const float sd = std::max(stats[i * n + j].std_mm(), 0.05F);
      float lo = 0.0F;
      float hi = 0.0F;
      if (o.range_quantile > 0.0) {
        std::vector<double> d = pair_distances(r, cols[i], cols[j], f0, f1);
        std::sort(d.begin(), d.end());
        if (!d.empty()) {  // a usable pair was seen together in >= 3 frames
          lo = std::min(static_cast<float>(quantile_of_sorted(d, o.range_quantile)), mean);
          hi = std::max(static_cast<float>(quantile_of_sorted(d, 1.0 - o.range_quantile)), mean);
        }
      }
      if (m.add_constraint(static_cast<MarkerIndex>(i), static_cast<MarkerIndex>(j), mean, sd, lo,
                           hi) != core::Status::kOk) {
        break;  // capacity: the most stable pairs of the first markers are kept
      }
    }
  }
  learn_chiralities(r, cols, f0, f1, o, m);
  if (m.validate() != core::Status::kOk) {
    throw Error("model: learned model is inconsistent (internal error)");
  }
  return m;
}

// The TOML format itself lives in firmware/model_file.cpp (one implementation for the box and
// the desktop); these wrappers keep the host tool's throwing interface.
std::string model_to_toml(const MarkerModel& m) {
  return firmware::model_to_toml(m);
}

MarkerModel model_from_toml(const std::string& text, const std::string& name) {
  MarkerModel m;
  std::string error;
  if (!firmware::model_from_toml(text, name, m, error)) {
    throw Error(error);
  }
  return m;
}

void write_model(const MarkerModel& m, const std::string& path) {
  io::write_file_bytes(path, model_to_toml(m));
}

MarkerModel read_model(const std::string& path) {
  return model_from_toml(io::read_file_bytes(path), path);
}

}  // namespace host_sim::engine
