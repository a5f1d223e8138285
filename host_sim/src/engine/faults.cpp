// Fault injection for the simulator (docs/SIM.md).
#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include "firmware/toml.hpp"

#include "host_sim/engine/model_io.hpp"
#include "host_sim/engine/sim.hpp"
#include "host_sim/error.hpp"
#include "host_sim/io/recording_io.hpp"

namespace host_sim::engine {

std::vector<int> match_columns(const Recording& r, const core::engine::MarkerModel& model) {
  std::vector<int> idx(r.marker_count(), -1);
  std::size_t found = 0;
  for (std::size_t c = 0; c < r.marker_count(); ++c) {
    idx[c] = model.find(r.names[c].c_str());
    found += idx[c] >= 0 ? 1 : 0;
  }
  if (found == 0) {
    throw Error("sim: no marker of the model is in the recording (names differ)");
  }
  return idx;
}

namespace {

template <typename T>
void read_key(const toml::table& t, const std::string& name, const char* key, T& out,
              std::set<std::string>& known) {
  known.insert(key);
  const toml::node* n = t.get(key);
  if (n == nullptr) {
    return;
  }
  if constexpr (std::is_same_v<T, bool>) {
    if (auto v = n->value<bool>()) {
      out = *v;
      return;
    }
  } else if constexpr (std::is_integral_v<T>) {
    if (auto v = n->value<std::int64_t>()) {
      out = static_cast<T>(*v);
      return;
    }
  } else {
    if (auto v = n->value<double>()) {
      out = *v;
      return;
    }
  }
  throw Error(name + ":" + std::to_string(n->source().begin.line) + ": field '" + key +
              "' has the wrong type");
}

}  // namespace

FaultProfile fault_profile_from_toml(const std::string& text, const std::string& name) {
  toml::table t;
  try {
    t = toml::parse(text, name);
  } catch (const toml::parse_error& e) {
    throw Error(name + ":" + std::to_string(e.source().begin.line) + ": " +
                std::string(e.description()));
  }
  FaultProfile p;
  std::set<std::string> known;
  read_key(t, name, "occlusion_rate_per_s", p.occlusion_rate_per_s, known);
  read_key(t, name, "gap_min_frames", p.gap_min_frames, known);
  read_key(t, name, "gap_max_frames", p.gap_max_frames, known);
  read_key(t, name, "new_id_on_reappearance", p.new_id_on_reappearance, known);
  read_key(t, name, "anonymous_share", p.anonymous_share, known);
  read_key(t, name, "ghost_rate_per_s", p.ghost_rate_per_s, known);
  read_key(t, name, "ghost_min_frames", p.ghost_min_frames, known);
  read_key(t, name, "ghost_max_frames", p.ghost_max_frames, known);
  read_key(t, name, "ghost_near_share", p.ghost_near_share, known);
  read_key(t, name, "ghost_near_min_mm", p.ghost_near_min_mm, known);
  read_key(t, name, "ghost_near_max_mm", p.ghost_near_max_mm, known);
  read_key(t, name, "swap_distance_mm", p.swap_distance_mm, known);
  read_key(t, name, "swap_probability", p.swap_probability, known);
  read_key(t, name, "extra_noise_mm", p.extra_noise_mm, known);
  read_key(t, name, "drop_frame_probability", p.drop_frame_probability, known);
  read_key(t, name, "source_ids", p.source_ids, known);
  for (const auto& [k, v] : t) {
    if (known.count(std::string(k.str())) == 0) {
      throw Error(name + ":" + std::to_string(v.source().begin.line) + ": unknown key '" +
                  std::string(k.str()) + "'");
    }
  }
  if (p.gap_min_frames < 1 || p.gap_max_frames < p.gap_min_frames || p.ghost_min_frames < 1 ||
      p.ghost_max_frames < p.ghost_min_frames || p.occlusion_rate_per_s < 0.0 ||
      p.ghost_rate_per_s < 0.0 || p.anonymous_share < 0.0 || p.anonymous_share > 1.0 ||
      p.swap_probability < 0.0 || p.swap_probability > 1.0 || p.drop_frame_probability < 0.0 ||
      p.drop_frame_probability >= 1.0 || p.extra_noise_mm < 0.0) {
    throw Error(name +
                ": fault profile values out of range (lengths >= 1, max >= min, "
                "probabilities in [0, 1], rates >= 0)");
  }
  return p;
}

FaultProfile read_fault_profile(const std::string& path) {
  return fault_profile_from_toml(io::read_file_bytes(path), path);
}

std::string fault_profile_to_toml(const FaultProfile& p) {
  std::ostringstream o;
  o << "# gapless sim fault profile (docs/SIM.md)\n"
    << "occlusion_rate_per_s = " << p.occlusion_rate_per_s << "\n"
    << "gap_min_frames = " << p.gap_min_frames << "\n"
    << "gap_max_frames = " << p.gap_max_frames << "\n"
    << "new_id_on_reappearance = " << (p.new_id_on_reappearance ? "true" : "false") << "\n"
    << "anonymous_share = " << p.anonymous_share << "\n"
    << "ghost_rate_per_s = " << p.ghost_rate_per_s << "\n"
    << "ghost_min_frames = " << p.ghost_min_frames << "\n"
    << "ghost_max_frames = " << p.ghost_max_frames << "\n"
    << "ghost_near_share = " << p.ghost_near_share << "\n"
    << "ghost_near_min_mm = " << p.ghost_near_min_mm << "\n"
    << "ghost_near_max_mm = " << p.ghost_near_max_mm << "\n"
    << "swap_distance_mm = " << p.swap_distance_mm << "\n"
    << "swap_probability = " << p.swap_probability << "\n"
    << "extra_noise_mm = " << p.extra_noise_mm << "\n"
    << "drop_frame_probability = " << p.drop_frame_probability << "\n"
    << "source_ids = " << (p.source_ids ? "true" : "false") << "\n";
  return o.str();
}

SimInput inject_faults(const Recording& truth, const std::vector<int>& model_index,
                       const FaultProfile& p, std::uint64_t seed) {
  const std::size_t frames = truth.frame_count();
  const std::size_t cols = truth.marker_count();
  const double rate = truth.rate_hz > 0.0 ? truth.rate_hz : 100.0;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  SimInput in;
  in.frames.resize(frames);

  // Occlusions (never in the first 10 frames, so a run starts with something to identify).
  std::vector<std::uint8_t> hidden(frames * cols, 0);
  const double p_start = p.occlusion_rate_per_s / rate;
  const double lmin = std::log(static_cast<double>(p.gap_min_frames));
  const double lmax = std::log(static_cast<double>(p.gap_max_frames) + 0.999);
  for (std::size_t c = 0; c < cols; ++c) {
    for (std::size_t f = 10; f < frames; ++f) {
      if (u01(rng) >= p_start) {
        continue;
      }
      const auto len = static_cast<std::size_t>(std::exp(lmin + (lmax - lmin) * u01(rng)));
      for (std::size_t k = f; k < f + len && k < frames; ++k) {
        hidden[k * cols + c] = 1;
      }
      ++in.occlusions;
      f += len;  // at least one visible frame between gaps
    }
  }
  std::vector<std::uint8_t> dropped(frames, 0);
  for (std::size_t f = 10; f < frames; ++f) {
    if (u01(rng) < p.drop_frame_probability) {
      dropped[f] = 1;
      ++in.dropped_frames;
    }
  }

  // Source ids per column, new segment at each reappearance, exchanged on close approaches.
  std::uint32_t next_id = static_cast<std::uint32_t>(cols) + 1;
  std::vector<std::uint32_t> cur_id(cols);
  auto segment_id = [&](std::uint32_t id) -> std::uint32_t {
    if (u01(rng) < p.anonymous_share) {
      ++in.anonymous_segments;
      return 0;
    }
    return id;
  };
  for (std::size_t c = 0; c < cols; ++c) {
    cur_id[c] = segment_id(static_cast<std::uint32_t>(c + 1));
  }
  std::vector<std::uint8_t> was_visible(cols, 0);
  std::set<std::pair<std::size_t, std::size_t>> close;

  struct Ghost {
    std::size_t end = 0;
    int anchor = -1;  // column it follows (near ghost) or -1 (far, static)
    core::Vec3f offset = core::Vec3f::Zero();
    std::uint32_t id = 0;
  };
  std::vector<Ghost> ghosts;
  const double p_ghost = p.ghost_rate_per_s / rate;

  for (std::size_t f = 0; f < frames; ++f) {
    SimFrame& sf = in.frames[f];
    sf.frame_number = static_cast<std::uint64_t>(f + 1);
    sf.stamp_us = static_cast<std::uint64_t>(std::llround(static_cast<double>(f) * 1e6 / rate));
    sf.dropped = dropped[f] != 0;
    std::vector<std::size_t> vis;
    for (std::size_t c = 0; c < cols; ++c) {
      const bool v = truth.has(f, c) && hidden[f * cols + c] == 0;
      if (v && was_visible[c] == 0 && f > 0 && p.new_id_on_reappearance) {
        cur_id[c] = segment_id(next_id++);
      }
      was_visible[c] = v ? 1 : 0;
      if (v) {
        vis.push_back(c);
      }
    }
    // Swaps on close approaches.
    if (p.swap_probability > 0.0) {
      for (std::size_t i = 0; i < vis.size(); ++i) {
        for (std::size_t j = i + 1; j < vis.size(); ++j) {
          const std::size_t a = vis[i];
          const std::size_t b = vis[j];
          const bool near =
              (truth.pos(f, a) - truth.pos(f, b)).norm() < static_cast<float>(p.swap_distance_mm);
          const auto key = std::make_pair(a, b);
          if (near && close.count(key) == 0) {
            close.insert(key);
            if (u01(rng) < p.swap_probability) {
              std::swap(cur_id[a], cur_id[b]);
              ++in.swaps_injected;
            }
          } else if (!near) {
            close.erase(key);
          }
        }
      }
    }
    for (std::size_t c : vis) {
      core::Point pt;
      pt.pos_mm = truth.pos(f, c);
      if (p.extra_noise_mm > 0.0) {
        for (int k = 0; k < 3; ++k) {
          pt.pos_mm[k] += static_cast<float>(p.extra_noise_mm * gauss(rng));
        }
      }
      pt.source_id = p.source_ids ? cur_id[c] : 0;
      sf.points.push_back(pt);
      sf.truth.push_back(model_index[c] >= 0 ? model_index[c] : -2);
    }
    // Ghosts.
    if (u01(rng) < p_ghost && !vis.empty()) {
      Ghost g;
      g.end = f + static_cast<std::size_t>(p.ghost_min_frames) +
              static_cast<std::size_t>(u01(rng) * (p.ghost_max_frames - p.ghost_min_frames + 1));
      // One draw per statement: argument evaluation order is unspecified (GCC: right to left
      // on x86-64, left to right on aarch64), and the box must see the host's faults. z, y, x is
      // the order the host always used.
      const auto dz = static_cast<float>(gauss(rng));
      const auto dy = static_cast<float>(gauss(rng));
      const auto dx = static_cast<float>(gauss(rng));
      core::Vec3f dir(dx, dy, dz);
      dir.normalize();
      if (u01(rng) < p.ghost_near_share) {
        g.anchor = static_cast<int>(
            vis[static_cast<std::size_t>(u01(rng) * static_cast<double>(vis.size())) % vis.size()]);
        g.offset = dir * static_cast<float>(p.ghost_near_min_mm +
                                            (p.ghost_near_max_mm - p.ghost_near_min_mm) * u01(rng));
      } else {
        core::Vec3f lo = truth.pos(f, vis[0]);
        core::Vec3f hi = lo;
        for (std::size_t c : vis) {
          lo = lo.cwiseMin(truth.pos(f, c));
          hi = hi.cwiseMax(truth.pos(f, c));
        }
        lo.array() -= 1000.0F;
        hi.array() += 1000.0F;
        for (int k = 0; k < 3; ++k) {
          g.offset[k] = lo[k] + static_cast<float>(u01(rng)) * (hi[k] - lo[k]);
        }
      }
      g.id = segment_id(next_id++);
      ghosts.push_back(g);
    }
    for (const Ghost& g : ghosts) {
      if (f >= g.end) {
        continue;
      }
      core::Point pt;
      if (g.anchor >= 0) {
        if (!truth.has(f, static_cast<std::size_t>(g.anchor))) {
          continue;
        }
        pt.pos_mm = truth.pos(f, static_cast<std::size_t>(g.anchor)) + g.offset;
      } else {
        pt.pos_mm = g.offset;
      }
      for (int k = 0; k < 3; ++k) {
        pt.pos_mm[k] += static_cast<float>(0.3 * gauss(rng));
      }
      pt.source_id = p.source_ids ? g.id : 0;
      sf.points.push_back(pt);
      sf.truth.push_back(-1);
      if (!sf.dropped) {
        ++in.ghost_points;
      }
    }
    ghosts.erase(std::remove_if(ghosts.begin(), ghosts.end(),
                                [f](const Ghost& g) { return f + 1 >= g.end; }),
                 ghosts.end());
    // Capture systems deliver points in no meaningful order.
    std::vector<std::size_t> order(sf.points.size());
    for (std::size_t k = 0; k < order.size(); ++k) {
      order[k] = k;
    }
    std::shuffle(order.begin(), order.end(), rng);
    std::vector<core::Point> pts(order.size());
    std::vector<int> tr(order.size());
    for (std::size_t k = 0; k < order.size(); ++k) {
      pts[k] = sf.points[order[k]];
      tr[k] = sf.truth[order[k]];
    }
    sf.points = std::move(pts);
    sf.truth = std::move(tr);
    if (sf.points.size() > core::kMaxPoints) {
      sf.points.resize(core::kMaxPoints);
      sf.truth.resize(core::kMaxPoints);
    }
  }
  return in;
}

}  // namespace host_sim::engine
