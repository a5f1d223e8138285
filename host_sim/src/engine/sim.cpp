// Running and scoring the engine against ground truth (docs/SIM.md).
#include "host_sim/engine/sim.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <memory>
#include <sstream>

#include "core/dsp/predict.hpp"
#include "core/engine/lagged_engine.hpp"
#include "host_sim/engine/loop_run.hpp"
#include "host_sim/engine/model_io.hpp"
#include "host_sim/error.hpp"
#include "host_sim/io/recording_io.hpp"

namespace host_sim::engine {

namespace {

struct BucketDef {
  const char* label;
  double lo;
  double hi;
};
constexpr BucketDef kBuckets[] = {
    {"<=25 ms", 0.0, 25.0},       {"25-50 ms", 25.0, 50.0},     {"50-100 ms", 50.0, 100.0},
    {"100-200 ms", 100.0, 200.0}, {"200-500 ms", 200.0, 500.0}, {"0.5-1 s", 500.0, 1000.0},
    {">1 s", 1000.0, 1e12},
};
constexpr std::size_t kNumBuckets = sizeof(kBuckets) / sizeof(kBuckets[0]);

std::size_t bucket_of(double ms) {
  for (std::size_t b = 0; b < kNumBuckets; ++b) {
    if (ms <= kBuckets[b].hi) {
      return b;
    }
  }
  return kNumBuckets - 1;
}

struct ErrAcc {
  std::vector<double> e;
  void add(double v) { e.push_back(v); }
  [[nodiscard]] double rmse() const {
    double s = 0.0;
    for (double v : e) {
      s += v * v;
    }
    return e.empty() ? 0.0 : std::sqrt(s / static_cast<double>(e.size()));
  }
  [[nodiscard]] double p95() {
    if (e.empty()) {
      return 0.0;
    }
    std::vector<double> c = e;
    const auto k = static_cast<std::size_t>(0.95 * static_cast<double>(c.size() - 1));
    std::nth_element(c.begin(), c.begin() + static_cast<std::ptrdiff_t>(k), c.end());
    return c[k];
  }
};

// Per (frame, model marker): where the marker's point is in the input frame (-1 hidden).
std::vector<int> truth_points(const SimInput& in, std::size_t markers) {
  std::vector<int> tp(in.frames.size() * markers, -1);
  for (std::size_t f = 0; f < in.frames.size(); ++f) {
    const SimFrame& sf = in.frames[f];
    for (std::size_t j = 0; j < sf.truth.size(); ++j) {
      if (sf.truth[j] >= 0 && !sf.dropped) {
        tp[f * markers + static_cast<std::size_t>(sf.truth[j])] = static_cast<int>(j);
      }
    }
  }
  return tp;
}

struct GapInfo {
  std::vector<double> len_ms;   // per (frame, marker): length of the gap it is in (ms); <0 = not
  std::vector<float> base_xyz;  // baseline prediction per (frame, marker)
  std::vector<std::uint8_t> has_base;
  // per (frame, marker) in a gap: the marker is measured again after it (the gap does not run
  // into the end of the recording or into missing truth): a lag can reach its far end.
  std::vector<std::uint8_t> closed;
  std::vector<std::size_t> gaps_per_bucket = std::vector<std::size_t>(kNumBuckets, 0);
};

GapInfo gap_info(const Recording& truth, const std::vector<int>& col_of, const SimInput& in,
                 const std::vector<int>& tp, std::size_t markers) {
  const std::size_t frames = in.frames.size();
  const double rate = truth.rate_hz > 0.0 ? truth.rate_hz : 100.0;
  GapInfo g;
  g.len_ms.assign(frames * markers, -1.0);
  g.base_xyz.assign(frames * markers * 3, 0.0F);
  g.has_base.assign(frames * markers, 0);
  g.closed.assign(frames * markers, 0);
  core::dsp::AverageVelocityPredictor avp;
  core::dsp::AverageVelocityParams ap;
  ap.n_diffs = 12;
  (void)avp.configure(ap);
  for (std::size_t m = 0; m < markers; ++m) {
    if (col_of[m] < 0) {
      continue;
    }
    const auto c = static_cast<std::size_t>(col_of[m]);
    std::size_t f = 0;
    while (f < frames) {
      const bool gap = tp[f * markers + m] < 0 && truth.has(f, c);
      if (!gap) {
        ++f;
        continue;
      }
      std::size_t e = f;
      while (e < frames && tp[e * markers + m] < 0 && truth.has(e, c)) {
        ++e;
      }
      const double ms = static_cast<double>(e - f) * 1000.0 / rate;
      const bool closed = e < frames && tp[e * markers + m] >= 0;
      ++g.gaps_per_bucket[bucket_of(ms)];
      // Baseline: the study's average velocity over the last 12 differences of the input.
      std::size_t h = f;
      while (h > 0 && f - h < 13 && tp[(h - 1) * markers + m] >= 0) {
        --h;
      }
      avp.reset();
      for (std::size_t k = h; k < f; ++k) {
        const SimFrame& sf = in.frames[k];
        avp.push(sf.points[static_cast<std::size_t>(tp[k * markers + m])].pos_mm);
      }
      const bool base = f > h && avp.freeze() == core::Status::kOk;
      for (std::size_t k = f; k < e; ++k) {
        g.len_ms[k * markers + m] = ms;
        g.closed[k * markers + m] = closed ? 1 : 0;
        if (base) {
          const core::Vec3f p = avp.predict(static_cast<int>(k - f + 1));
          for (int d = 0; d < 3; ++d) {
            g.base_xyz[(k * markers + m) * 3 + static_cast<std::size_t>(d)] = p[d];
          }
          g.has_base[k * markers + m] = 1;
        }
      }
      f = e;
    }
  }
  return g;
}

// GAPLESS_SIM_TRACE: why a visible marker is not labeled with its point (the wanted point's
// fate and distance to the engine's prediction against the gate).
void trace_misses(const Recording& truth, const std::vector<int>& model_index,
                  const SimInput& input, const OutputLog& log, std::size_t markers,
                  const core::engine::MarkerModel& model) {
  std::vector<int> col_of(markers, -1);
  for (std::size_t c = 0; c < model_index.size(); ++c) {
    if (model_index[c] >= 0) {
      col_of[static_cast<std::size_t>(model_index[c])] = static_cast<int>(c);
    }
  }
  const std::vector<int> tp = truth_points(input, markers);
  for (std::size_t k = 0; k < log.outputs.size() && k < log.pred.size(); ++k) {
    const std::size_t f = log.frame_index[k];
    const SimFrame& sf = input.frames[f];
    for (std::size_t m = 0; m < markers && m < log.pred[k].size(); ++m) {
      const int want = tp[f * markers + m];
      const int got = log.points[k][m];
      if (want == got) {
        continue;
      }
      double d = -1.0;
      int fate = -1;
      if (want >= 0) {
        d = static_cast<double>(
            (sf.points[static_cast<std::size_t>(want)].pos_mm - log.pred[k][m]).norm());
        fate = log.fate[k][static_cast<std::size_t>(want)];
      }
      double dg = -1.0;
      double dt = -1.0;  // taken point to the marker's true position
      if (got >= 0) {
        const core::Vec3f& gp = sf.points[static_cast<std::size_t>(got)].pos_mm;
        dg = static_cast<double>((gp - log.pred[k][m]).norm());
        const int c = col_of[m];
        if (c >= 0 && truth.has(f, static_cast<std::size_t>(c))) {
          dt = static_cast<double>((gp - truth.pos(f, static_cast<std::size_t>(c))).norm());
        }
      }
      std::fprintf(stderr,
                   "diag frame %zu %s: want %d (fate %d, %.1f mm from pred) got %d (%.1f mm, "
                   "truth %d, %.1f mm from the marker) gate %.1f src %d\n",
                   f, marker_name(model, m).c_str(), want, fate, d, got, dg,
                   got >= 0 ? sf.truth[static_cast<std::size_t>(got)] : -9, dt,
                   static_cast<double>(log.gate[k][m]), static_cast<int>(log.pred_src[k][m]));
    }
  }
}

}  // namespace

SimResult score_outputs(const Recording& truth, const std::vector<int>& model_index,
                        const core::engine::MarkerModel& model, const SimInput& input,
                        const std::vector<core::MarkerFrame>& outputs,
                        const std::vector<std::vector<int>>& points,
                        const std::vector<std::size_t>& frame_index, std::size_t short_gap_frames) {
  double short_se = 0.0;
  const std::size_t markers = model.marker_count;
  const std::size_t frames = input.frames.size();
  const double rate = truth.rate_hz > 0.0 ? truth.rate_hz : 100.0;
  std::vector<int> col_of(markers, -1);
  for (std::size_t c = 0; c < model_index.size(); ++c) {
    if (model_index[c] >= 0) {
      col_of[static_cast<std::size_t>(model_index[c])] = static_cast<int>(c);
    }
  }
  const std::vector<int> tp = truth_points(input, markers);
  GapInfo gi = gap_info(truth, col_of, input, tp, markers);
  std::vector<int> cluster_of(markers, -1);
  for (std::size_t m = 0; m < markers; ++m) {
    cluster_of[m] = model.cluster_of(m);
  }

  SimResult r;
  r.frames = frames;
  r.markers = markers;
  r.rate_hz = rate;
  r.ghost_points = input.ghost_points;
  r.swaps_injected = input.swaps_injected;
  r.occlusions = input.occlusions;
  r.dropped_frames = input.dropped_frames;
  std::vector<ErrAcc> eng(kNumBuckets), base(kNumBuckets), clus(kNumBuckets);
  std::vector<std::size_t> unfilled(kNumBuckets, 0);
  std::vector<std::size_t> swap_run(markers, 0);
  std::vector<int> assigned_by;
  bool started = false;
  std::size_t vis_after = 0;
  std::size_t ok_after = 0;
  // Plot: the marker with the most gap samples.
  std::size_t plot = 0;
  {
    std::size_t most = 0;
    for (std::size_t m = 0; m < markers; ++m) {
      std::size_t n = 0;
      for (std::size_t f = 0; f < frames; ++f) {
        n += gi.len_ms[f * markers + m] >= 0.0 ? 1 : 0;
      }
      if (n > most) {
        most = n;
        plot = m;
      }
    }
  }
  r.plot_marker = plot;
  r.plot_name = marker_name(model, plot);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  r.plot_truth.assign(frames * 3, nan);
  r.plot_out.assign(frames * 3, nan);
  r.plot_state.assign(frames, 0);
  r.plot_visible.assign(frames, 0);

  const bool trace = std::getenv("GAPLESS_SIM_TRACE") != nullptr;  // developer aid
  // Every filled sample's error (lag 0, then the lagged output when a lag is set).
  const bool trace_fill = std::getenv("GAPLESS_SIM_TRACE_FILL") != nullptr;
  for (std::size_t k = 0; k < outputs.size(); ++k) {
    const std::size_t f = frame_index[k];
    const SimFrame& sf = input.frames[f];
    const core::MarkerFrame& out = outputs[k];
    r.swaps_repaired += out.counters.swaps_repaired;
    r.relabels += out.counters.relabels;
    r.new_tracks += out.counters.new_tracks;
    r.ghosts_rejected += out.counters.ghosts_rejected;
    assigned_by.assign(sf.points.size(), -1);
    std::size_t vis = 0;
    std::size_t ok = 0;
    for (std::size_t m = 0; m < markers && m < out.markers.size(); ++m) {
      const int ep = points[k][m];
      if (ep >= 0 && static_cast<std::size_t>(ep) < assigned_by.size()) {
        assigned_by[static_cast<std::size_t>(ep)] = static_cast<int>(m);
      }
      const int want = tp[f * markers + m];
      if (want >= 0) {
        ++vis;
        if (ep == want) {
          ++ok;
        } else if (ep >= 0) {
          ++r.wrong;
        } else {
          ++r.unlabeled;
        }
      }
      const bool on_other = ep >= 0 && static_cast<std::size_t>(ep) < sf.truth.size() &&
                            sf.truth[static_cast<std::size_t>(ep)] >= 0 &&
                            static_cast<std::size_t>(sf.truth[static_cast<std::size_t>(ep)]) != m;
      if (on_other) {
        ++swap_run[m];
      } else {
        if (swap_run[m] > 10) {
          ++r.long_swaps;
        }
        r.longest_swap_frames = std::max(r.longest_swap_frames, swap_run[m]);
        swap_run[m] = 0;
      }
      const double gl = gi.len_ms[f * markers + m];
      if (gl >= 0.0 && col_of[m] >= 0) {
        const std::size_t b = bucket_of(gl);
        const core::MarkerSample& s = out.markers[m];
        const core::Vec3f t = truth.pos(f, static_cast<std::size_t>(col_of[m]));
        if (!core::has_position(s.state) || ep >= 0) {
          ++unfilled[b];
        } else {
          const double e = static_cast<double>((s.pos_mm - t).norm());
          if (trace_fill) {
            std::fprintf(stderr,
                         "fill frame %zu %s: gap %.0f ms, error %.2f mm, state %d, out (%.1f %.1f "
                         "%.1f) truth (%.1f %.1f %.1f) closed %d\n",
                         f, marker_name(model, m).c_str(), gl, e, static_cast<int>(s.state),
                         static_cast<double>(s.pos_mm.x()), static_cast<double>(s.pos_mm.y()),
                         static_cast<double>(s.pos_mm.z()), static_cast<double>(t.x()),
                         static_cast<double>(t.y()), static_cast<double>(t.z()),
                         static_cast<int>(gi.closed[f * markers + m]));
          }
          if (short_gap_frames > 0 && gi.closed[f * markers + m] != 0 &&
              gl * rate / 1000.0 < static_cast<double>(short_gap_frames) - 0.5) {
            short_se += e * e;
            ++r.short_gap_n;
          }
          if (gi.has_base[f * markers + m] != 0) {
            const core::Vec3f bp(gi.base_xyz[(f * markers + m) * 3],
                                 gi.base_xyz[(f * markers + m) * 3 + 1],
                                 gi.base_xyz[(f * markers + m) * 3 + 2]);
            eng[b].add(e);
            base[b].add(static_cast<double>((bp - t).norm()));
          } else {
            eng[b].add(e);
          }
          if (cluster_of[m] >= 0) {
            int mates = 0;
            for (const auto mm : model.clusters[static_cast<std::size_t>(cluster_of[m])].members) {
              mates += (mm != m && tp[f * markers + mm] >= 0) ? 1 : 0;
            }
            if (mates >= 3) {
              clus[b].add(e);
            }
          }
        }
      }
      if (m == plot && col_of[m] >= 0) {
        const std::size_t c = static_cast<std::size_t>(col_of[m]);
        if (truth.has(f, c)) {
          for (int d = 0; d < 3; ++d) {
            r.plot_truth[f * 3 + static_cast<std::size_t>(d)] = truth.pos(f, c)[d];
          }
        }
        const core::MarkerSample& s = out.markers[m];
        if (core::has_position(s.state)) {
          for (int d = 0; d < 3; ++d) {
            r.plot_out[f * 3 + static_cast<std::size_t>(d)] = s.pos_mm[d];
          }
        }
        r.plot_state[f] = static_cast<std::uint8_t>(s.state);
        r.plot_visible[f] = want >= 0 ? 1 : 0;
      }
    }
    if (trace) {
      std::fprintf(stderr, "trace frame %zu: visible %zu correct %zu points %zu new %u ghosts %u\n",
                   f, vis, ok, sf.points.size(), out.counters.new_tracks,
                   out.counters.ghosts_rejected);
      for (std::size_t m = 0; m < markers && m < out.markers.size(); ++m) {
        const int ep = points[k][m];
        const int want = tp[f * markers + m];
        if (ep != want) {
          const int on = ep >= 0 && static_cast<std::size_t>(ep) < sf.truth.size()
                             ? sf.truth[static_cast<std::size_t>(ep)]
                             : -9;
          std::fprintf(stderr, "  %s: want %d got %d (truth of got: %d) state %d\n",
                       marker_name(model, m).c_str(), want, ep, on,
                       static_cast<int>(out.markers[m].state));
        }
      }
    }
    r.visible += vis;
    r.correct += ok;
    if (!started && vis > 0 && ok == vis) {
      started = true;
      r.first_correct_ms = static_cast<double>(f) * 1000.0 / rate;
    }
    if (started) {
      vis_after += vis;
      ok_after += ok;
    }
    for (std::size_t j = 0; j < sf.truth.size(); ++j) {
      if (sf.truth[j] == -1 && assigned_by[j] >= 0) {
        ++r.ghosts_leaked;
      }
    }
  }
  for (std::size_t m = 0; m < markers; ++m) {
    if (swap_run[m] > 10) {
      ++r.long_swaps;
    }
    r.longest_swap_frames = std::max(r.longest_swap_frames, swap_run[m]);
  }
  r.accuracy =
      r.visible > 0 ? static_cast<double>(r.correct) / static_cast<double>(r.visible) : 0.0;
  r.accuracy_after_start =
      vis_after > 0 ? static_cast<double>(ok_after) / static_cast<double>(vis_after) : 0.0;
  r.ghost_leakage = r.ghost_points > 0
                        ? static_cast<double>(r.ghosts_leaked) / static_cast<double>(r.ghost_points)
                        : 0.0;
  r.ghost_leakage_output = r.frames * r.markers > 0 ? static_cast<double>(r.ghosts_leaked) /
                                                          static_cast<double>(r.frames * r.markers)
                                                    : 0.0;
  for (std::size_t b = 0; b < kNumBuckets; ++b) {
    Bucket bk;
    bk.label = kBuckets[b].label;
    bk.lo_ms = kBuckets[b].lo;
    bk.hi_ms = kBuckets[b].hi;
    bk.gaps = gi.gaps_per_bucket[b];
    bk.n = eng[b].e.size();
    bk.rmse_mm = eng[b].rmse();
    bk.p95_mm = eng[b].p95();
    bk.base_rmse_mm = base[b].rmse();
    bk.base_p95_mm = base[b].p95();
    bk.n_cluster = clus[b].e.size();
    bk.cluster_rmse_mm = clus[b].rmse();
    bk.unfilled = unfilled[b];
    r.buckets.push_back(bk);
  }
  r.short_gap_rmse_mm =
      r.short_gap_n > 0 ? std::sqrt(short_se / static_cast<double>(r.short_gap_n)) : 0.0;
  return r;
}

SimResult run_sim(const Recording& truth, const std::vector<int>& model_index,
                  const core::engine::MarkerModel& model, const SimInput& input,
                  const SimOptions& options) {
  // The engine runs inside the firmware loop over the simulated HAL, as on the box
  // (loop_run.hpp); each output arrives in the log while its introspection is valid.
  OutputLog log;
  log.trace = std::getenv("GAPLESS_SIM_TRACE") != nullptr;
  log.outputs.reserve(input.frames.size());
  (void)run_in_loop(
      model, options.engine, 0, input,
      [&log](const core::MarkerFrame& out, std::size_t f, const firmware::EngineProcessor& proc,
             double us) { log.add(out, f, proc, us); });
  SimResult r =
      score_outputs(truth, model_index, model, input, log.outputs, log.points, log.frame_index,
                    static_cast<std::size_t>(std::max(options.lag_frames, 0)));
  log.fill(r);
  if (log.trace) {
    trace_misses(truth, model_index, input, log, model.marker_count, model);
  }
  if (options.lag_frames > 0) {
    OutputLog lag_log;
    (void)run_in_loop(model, options.engine, options.lag_frames, input,
                      [&lag_log](const core::MarkerFrame& out, std::size_t f,
                                 const firmware::EngineProcessor& proc,
                                 double us) { lag_log.add(out, f, proc, us); });
    const SimResult lr =
        score_outputs(truth, model_index, model, input, lag_log.outputs, lag_log.points,
                      lag_log.frame_index, static_cast<std::size_t>(options.lag_frames));
    r.lag_short_gap_n = lr.short_gap_n;
    r.lag_short_gap_rmse_mm = lr.short_gap_rmse_mm;
    r.lag_accuracy = lr.accuracy;
    r.lag_wrong = lr.wrong;
    r.lag_unlabeled = lr.unlabeled;
    r.lag_ghost_leakage = lr.ghost_leakage;
    r.lag_long_swaps = lr.long_swaps;
    for (std::size_t b = 0; b < r.buckets.size(); ++b) {
      r.buckets[b].n_lag = lr.buckets[b].n;
      r.buckets[b].lag_rmse_mm = lr.buckets[b].rmse_mm;
      r.buckets[b].lag_p95_mm = lr.buckets[b].p95_mm;
    }
    r.lag_frames = options.lag_frames;
  }
  return r;
}

std::string summary_table(const SimResult& r) {
  std::ostringstream o;
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "frames %zu, markers %zu, %.1f Hz; faults: %zu occlusions, %zu ghost points, "
                "%zu swaps injected, %zu dropped frames\n\n",
                r.frames, r.markers, r.rate_hz, r.occlusions, r.ghost_points, r.swaps_injected,
                r.dropped_frames);
  o << buf;
  o << "| metric | value |\n|---|---|\n";
  std::snprintf(buf, sizeof buf,
                "| identification accuracy (measured samples) | %.4f %% (%zu / %zu; wrong %zu, "
                "unlabeled %zu) |\n",
                100.0 * r.accuracy, r.correct, r.visible, r.wrong, r.unlabeled);
  o << buf;
  std::snprintf(buf, sizeof buf,
                "| accuracy after first fully correct frame | %.4f %% (first at %.0f ms) |\n",
                100.0 * r.accuracy_after_start, r.first_correct_ms);
  o << buf;
  std::snprintf(buf, sizeof buf,
                "| ghost leakage | %.4f %% of the ghost points (%zu / %zu); %.4f %% of the output "
                "samples (%zu / %zu) |\n",
                100.0 * r.ghost_leakage, r.ghosts_leaked, r.ghost_points,
                100.0 * r.ghost_leakage_output, r.ghosts_leaked, r.frames * r.markers);
  o << buf;
  std::snprintf(buf, sizeof buf, "| swaps > 10 frames | %zu (longest %zu frames) |\n", r.long_swaps,
                r.longest_swap_frames);
  o << buf;
  std::snprintf(buf, sizeof buf,
                "| engine counters | swaps repaired %llu, relabels %llu, new tracks %llu, ghosts "
                "rejected %llu |\n",
                static_cast<unsigned long long>(r.swaps_repaired),
                static_cast<unsigned long long>(r.relabels),
                static_cast<unsigned long long>(r.new_tracks),
                static_cast<unsigned long long>(r.ghosts_rejected));
  o << buf;
  std::snprintf(buf, sizeof buf,
                "| predicted samples by source | rigid %zu, neighbours %zu, constraints %zu, own "
                "history %zu |\n",
                r.pred_rigid, r.pred_neighbours, r.pred_constraints, r.pred_own);
  o << buf;
  std::snprintf(buf, sizeof buf,
                "| step time (host) | mean %.1f us, p99 %.1f us, max %.1f us |\n\n", r.step_mean_us,
                r.step_p99_us, r.step_max_us);
  o << buf;
  if (r.lag_frames > 0) {
    std::snprintf(buf, sizeof buf,
                  "Lag %d output (look-back corrections applied): identification accuracy %.4f %% "
                  "(wrong %zu, unlabeled %zu), ghost leakage %.4f %%, swaps > 10 frames %zu\n\n",
                  r.lag_frames, 100.0 * r.lag_accuracy, r.lag_wrong, r.lag_unlabeled,
                  100.0 * r.lag_ghost_leakage, r.lag_long_swaps);
    o << buf;
    std::snprintf(
        buf, sizeof buf,
        "Gaps shorter than the lag (%d frames): RMSE lag 0 %.2f mm (%zu samples), lag %d "
        "%.2f mm (%zu samples): %.1fx\n\n",
        r.lag_frames, r.short_gap_rmse_mm, r.short_gap_n, r.lag_frames, r.lag_short_gap_rmse_mm,
        r.lag_short_gap_n,
        r.lag_short_gap_rmse_mm > 0.0 ? r.short_gap_rmse_mm / r.lag_short_gap_rmse_mm : 0.0);
    o << buf;
  }
  o << "Fill error of hidden samples (mm), lag 0 vs the study's baseline (average velocity n=12, "
       "true labels)";
  if (r.lag_frames > 0) {
    o << " and lag " << r.lag_frames;
  }
  o << ":\n\n| gap | gaps | samples | RMSE | p95 | baseline RMSE | baseline p95 | ratio | "
       "cluster>=3 RMSE (n) |";
  if (r.lag_frames > 0) {
    o << " lag RMSE | lag p95 |";
  }
  o << " unfilled |\n|---|---|---|---|---|---|---|---|---|";
  if (r.lag_frames > 0) {
    o << "---|---|";
  }
  o << "---|\n";
  for (const Bucket& b : r.buckets) {
    if (b.gaps == 0) {
      continue;
    }
    const double ratio = b.rmse_mm > 0.0 ? b.base_rmse_mm / b.rmse_mm : 0.0;
    std::snprintf(buf, sizeof buf,
                  "| %s | %zu | %zu | %.2f | %.2f | %.2f | %.2f | %.1fx | %.2f (%zu) |",
                  b.label.c_str(), b.gaps, b.n, b.rmse_mm, b.p95_mm, b.base_rmse_mm, b.base_p95_mm,
                  ratio, b.cluster_rmse_mm, b.n_cluster);
    o << buf;
    if (r.lag_frames > 0) {
      std::snprintf(buf, sizeof buf, " %.2f | %.2f |", b.lag_rmse_mm, b.lag_p95_mm);
      o << buf;
    }
    o << " " << b.unfilled << " |\n";
  }
  return o.str();
}

std::string result_json(const SimResult& r) {
  std::ostringstream o;
  o.precision(8);
  o << "{\n  \"frames\": " << r.frames << ",\n  \"markers\": " << r.markers
    << ",\n  \"rate_hz\": " << r.rate_hz << ",\n  \"accuracy\": " << r.accuracy
    << ",\n  \"accuracy_after_start\": " << r.accuracy_after_start
    << ",\n  \"first_correct_ms\": " << r.first_correct_ms << ",\n  \"visible\": " << r.visible
    << ",\n  \"correct\": " << r.correct << ",\n  \"wrong\": " << r.wrong
    << ",\n  \"unlabeled\": " << r.unlabeled << ",\n  \"ghost_points\": " << r.ghost_points
    << ",\n  \"ghosts_leaked\": " << r.ghosts_leaked
    << ",\n  \"ghost_leakage\": " << r.ghost_leakage
    << ",\n  \"ghost_leakage_output\": " << r.ghost_leakage_output
    << ",\n  \"long_swaps\": " << r.long_swaps
    << ",\n  \"longest_swap_frames\": " << r.longest_swap_frames
    << ",\n  \"swaps_injected\": " << r.swaps_injected
    << ",\n  \"swaps_repaired\": " << r.swaps_repaired << ",\n  \"relabels\": " << r.relabels
    << ",\n  \"step_mean_us\": " << r.step_mean_us << ",\n  \"step_p99_us\": " << r.step_p99_us
    << ",\n  \"step_max_us\": " << r.step_max_us << ",\n  \"lag_frames\": " << r.lag_frames
    << ",\n  \"short_gap_rmse_mm\": " << r.short_gap_rmse_mm
    << ",\n  \"lag_short_gap_rmse_mm\": " << r.lag_short_gap_rmse_mm
    << ",\n  \"lag_accuracy\": " << r.lag_accuracy << ",\n  \"lag_wrong\": " << r.lag_wrong
    << ",\n  \"lag_unlabeled\": " << r.lag_unlabeled
    << ",\n  \"lag_ghost_leakage\": " << r.lag_ghost_leakage
    << ",\n  \"lag_long_swaps\": " << r.lag_long_swaps << ",\n  \"buckets\": [";
  for (std::size_t b = 0; b < r.buckets.size(); ++b) {
    const Bucket& k = r.buckets[b];
    o << (b == 0 ? "\n" : ",\n") << "    {\"label\": \"" << k.label << "\", \"gaps\": " << k.gaps
      << ", \"n\": " << k.n << ", \"rmse_mm\": " << k.rmse_mm << ", \"p95_mm\": " << k.p95_mm
      << ", \"baseline_rmse_mm\": " << k.base_rmse_mm << ", \"baseline_p95_mm\": " << k.base_p95_mm
      << ", \"cluster_n\": " << k.n_cluster << ", \"cluster_rmse_mm\": " << k.cluster_rmse_mm
      << ", \"lag_n\": " << k.n_lag << ", \"lag_rmse_mm\": " << k.lag_rmse_mm
      << ", \"lag_p95_mm\": " << k.lag_p95_mm << ", \"unfilled\": " << k.unfilled << "}";
  }
  o << "\n  ]\n}\n";
  return o.str();
}

namespace {

std::string svg_fill_error(const SimResult& r) {
  // Grouped bars per gap bucket, log10 y axis from 0.1 to 1000 mm.
  const double w = 760.0;
  const double h = 360.0;
  const double left = 60.0;
  const double bottom = 300.0;
  const double top = 30.0;
  auto y_of = [&](double v) {
    const double lv = std::log10(std::clamp(v, 0.1, 1000.0));
    return bottom - (lv + 1.0) / 4.0 * (bottom - top);
  };
  std::ostringstream o;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w << "\" height=\"" << h
    << "\" font-family=\"sans-serif\" font-size=\"11\">\n";
  o << "<text x=\"" << left
    << "\" y=\"18\" font-size=\"13\">Fill RMSE (mm, log scale) per gap length: "
       "engine lag 0 (blue), baseline avg velocity n=12 (grey)"
    << (r.lag_frames > 0 ? ", lag " + std::to_string(r.lag_frames) + " (green)" : "")
    << "</text>\n";
  for (int e = -1; e <= 3; ++e) {
    const double y = y_of(std::pow(10.0, e));
    o << "<line x1=\"" << left << "\" x2=\"" << w - 10 << "\" y1=\"" << y << "\" y2=\"" << y
      << "\" stroke=\"#ddd\"/><text x=\"" << left - 8 << "\" y=\"" << y + 4
      << "\" text-anchor=\"end\">" << std::pow(10.0, e) << "</text>\n";
  }
  std::vector<const Bucket*> bs;
  for (const Bucket& b : r.buckets) {
    if (b.gaps > 0) {
      bs.push_back(&b);
    }
  }
  const double gw = bs.empty() ? 0.0 : (w - left - 20.0) / static_cast<double>(bs.size());
  for (std::size_t i = 0; i < bs.size(); ++i) {
    const double x0 = left + static_cast<double>(i) * gw + 8.0;
    const double bw = (gw - 16.0) / 3.0;
    const double vals[3] = {bs[i]->rmse_mm, bs[i]->base_rmse_mm, bs[i]->lag_rmse_mm};
    const char* colors[3] = {"#3366cc", "#999999", "#33aa55"};
    for (int k = 0; k < 3; ++k) {
      if (vals[k] <= 0.0 || (k == 2 && r.lag_frames == 0)) {
        continue;
      }
      const double y = y_of(vals[k]);
      o << "<rect x=\"" << x0 + k * bw << "\" y=\"" << y << "\" width=\"" << bw - 2
        << "\" height=\"" << bottom - y << "\" fill=\"" << colors[k] << "\"><title>" << vals[k]
        << " mm</title></rect>\n";
    }
    o << "<text x=\"" << x0 + 1.5 * bw << "\" y=\"" << bottom + 16 << "\" text-anchor=\"middle\">"
      << bs[i]->label << "</text>\n";
  }
  o << "<line x1=\"" << left << "\" x2=\"" << w - 10 << "\" y1=\"" << bottom << "\" y2=\"" << bottom
    << "\" stroke=\"black\"/>\n</svg>\n";
  return o.str();
}

std::string svg_trajectory(const SimResult& r) {
  const std::size_t frames = r.plot_state.size();
  // The coordinate with the largest range.
  int axis = 0;
  double best = -1.0;
  double lo = 0.0;
  double hi = 1.0;
  for (int d = 0; d < 3; ++d) {
    double a = 1e30;
    double b = -1e30;
    for (std::size_t f = 0; f < frames; ++f) {
      const float v = r.plot_truth[f * 3 + static_cast<std::size_t>(d)];
      if (std::isfinite(v)) {
        a = std::min(a, static_cast<double>(v));
        b = std::max(b, static_cast<double>(v));
      }
    }
    if (b - a > best) {
      best = b - a;
      axis = d;
      lo = a;
      hi = b;
    }
  }
  if (!(hi > lo)) {
    hi = lo + 1.0;
  }
  const double pad = 0.1 * (hi - lo);
  lo -= pad;
  hi += pad;
  const double w = 900.0;
  const double h = 320.0;
  const double left = 60.0;
  const double right = 10.0;
  const double top = 30.0;
  const double bottom = 290.0;
  auto x_of = [&](std::size_t f) {
    return left + (w - left - right) * static_cast<double>(f) /
                      static_cast<double>(std::max<std::size_t>(frames - 1, 1));
  };
  auto y_of = [&](double v) { return bottom - (v - lo) / (hi - lo) * (bottom - top); };
  std::ostringstream o;
  o.precision(6);
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w << "\" height=\"" << h
    << "\" font-family=\"sans-serif\" font-size=\"11\">\n";
  o << "<text x=\"" << left << "\" y=\"18\" font-size=\"13\">Marker " << r.plot_name << ", "
    << "xyz"[axis]
    << " (mm) vs frame: truth (grey), engine output lag 0 (blue); shaded = hidden in the input, "
       "orange dots = filled</text>\n";
  // Shaded hidden regions.
  std::size_t f = 0;
  while (f < frames) {
    if (r.plot_visible[f] != 0) {
      ++f;
      continue;
    }
    std::size_t e = f;
    while (e < frames && r.plot_visible[e] == 0) {
      ++e;
    }
    o << "<rect x=\"" << x_of(f) << "\" y=\"" << top << "\" width=\""
      << std::max(1.0, x_of(e) - x_of(f)) << "\" height=\"" << bottom - top
      << "\" fill=\"#f3e3c3\"/>\n";
    f = e;
  }
  auto polyline = [&](const std::vector<float>& xyz, const char* color, double width) {
    std::size_t k = 0;
    while (k < frames) {
      while (k < frames && !std::isfinite(xyz[k * 3 + static_cast<std::size_t>(axis)])) {
        ++k;
      }
      if (k >= frames) {
        break;
      }
      o << "<polyline fill=\"none\" stroke=\"" << color << "\" stroke-width=\"" << width
        << "\" points=\"";
      while (k < frames && std::isfinite(xyz[k * 3 + static_cast<std::size_t>(axis)])) {
        o << x_of(k) << ","
          << y_of(static_cast<double>(xyz[k * 3 + static_cast<std::size_t>(axis)])) << " ";
        ++k;
      }
      o << "\"/>\n";
    }
  };
  polyline(r.plot_truth, "#aaaaaa", 3.0);
  polyline(r.plot_out, "#3366cc", 1.0);
  for (std::size_t k = 0; k < frames; ++k) {
    const auto s = static_cast<core::MarkerState>(r.plot_state[k]);
    if ((s == core::MarkerState::kPredicted || s == core::MarkerState::kInterpolated) &&
        std::isfinite(r.plot_out[k * 3 + static_cast<std::size_t>(axis)])) {
      o << "<circle cx=\"" << x_of(k) << "\" cy=\""
        << y_of(static_cast<double>(r.plot_out[k * 3 + static_cast<std::size_t>(axis)]))
        << "\" r=\"1.2\" fill=\"#ee7700\"/>\n";
    }
  }
  o << "<text x=\"" << left - 6 << "\" y=\"" << top + 4 << "\" text-anchor=\"end\">"
    << static_cast<int>(hi) << "</text><text x=\"" << left - 6 << "\" y=\"" << bottom
    << "\" text-anchor=\"end\">" << static_cast<int>(lo) << "</text>\n</svg>\n";
  return o.str();
}

}  // namespace

void write_report(const std::string& dir, const SimResult& r) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    throw Error(dir + ": cannot create the report folder: " + ec.message());
  }
  io::write_file_bytes(dir + "/summary.md", "# gapless sim\n\n" + summary_table(r) +
                                                "\n![fill error](fill_error.svg)\n\n"
                                                "![trajectory](trajectory.svg)\n");
  io::write_file_bytes(dir + "/fill_error.svg", svg_fill_error(r));
  io::write_file_bytes(dir + "/trajectory.svg", svg_trajectory(r));
}

}  // namespace host_sim::engine
