// The simulator behind `gapless sim` and `gapless demo`: a complete labeled recording is the
// ground truth; faults are injected (occlusion gaps, anonymised reappearances, ghosts near and
// far, capture-system swaps when two markers pass close, extra noise, dropped frames; profile in
// TOML, docs/SIM.md); the engine runs causally frame by frame (lag 0, and optionally lag N);
// the output is scored against the truth: identification accuracy, ghost leakage, long swaps,
// fill error per gap-length bucket next to the study's baseline (average velocity n = 12 with
// the true labels), per-frame step time. Report: markdown summary + hand-written SVG plots.
// Callers: cmd_sim.cpp, cmd_demo.cpp, tests. May allocate; throws host_sim::Error.
// Units: mm, ms, µs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/engine/engine.hpp"
#include "core/engine/marker_model.hpp"
#include "core/types.hpp"
#include "host_sim/recording.hpp"

namespace host_sim::engine {

struct FaultProfile {
  // Occlusions: per marker, gaps start at this rate; lengths log-uniform in [min, max] frames.
  double occlusion_rate_per_s = 0.3;
  int gap_min_frames = 1;
  int gap_max_frames = 200;
  // Each reappearance gets a new source id (the capture system starts a new trajectory).
  bool new_id_on_reappearance = true;
  // Share of trajectory segments delivered without any source id (0 = all have one).
  double anonymous_share = 0.2;
  // Ghosts: starts per second; lengths uniform [min, max] frames; a share appears near a marker.
  double ghost_rate_per_s = 4.0;
  int ghost_min_frames = 1;
  int ghost_max_frames = 40;
  double ghost_near_share = 0.5;
  double ghost_near_min_mm = 10.0;
  double ghost_near_max_mm = 60.0;
  // Capture-system swaps: when two markers come closer than this, their source ids are
  // exchanged with this probability (once per approach).
  double swap_distance_mm = 40.0;
  double swap_probability = 0.5;
  // Extra Gaussian noise per coordinate (mm, sigma) added to every measured point.
  double extra_noise_mm = 0.0;
  // Probability that a whole frame is dropped (never delivered).
  double drop_frame_probability = 0.002;
  // false: every point is anonymous (source id 0), as from a system without trajectory ids.
  bool source_ids = true;
};

/// Reads a profile (TOML, every key optional; unknown keys are errors). Throws host_sim::Error.
[[nodiscard]] FaultProfile read_fault_profile(const std::string& path);
[[nodiscard]] FaultProfile fault_profile_from_toml(const std::string& text,
                                                   const std::string& name);
/// The profile as TOML (the documented defaults when given FaultProfile{}).
[[nodiscard]] std::string fault_profile_to_toml(const FaultProfile& p);

struct SimFrame {
  std::uint64_t frame_number = 0;
  std::uint64_t stamp_us = 0;
  bool dropped = false;
  std::vector<core::Point> points;
  std::vector<int> truth;  // model marker index of each point; -1 ghost; -2 marker not in model
};

struct SimInput {
  std::vector<SimFrame> frames;
  std::size_t ghost_points = 0;
  std::size_t occlusions = 0;
  std::size_t swaps_injected = 0;
  std::size_t dropped_frames = 0;
  std::size_t anonymous_segments = 0;
};

/// model_index[c] = model marker of recording column c, or -1 (column not in the model).
[[nodiscard]] SimInput inject_faults(const Recording& truth, const std::vector<int>& model_index,
                                     const FaultProfile& profile, std::uint64_t seed);

/// Columns of `r` matched to model markers by name; throws when no model marker is found.
[[nodiscard]] std::vector<int> match_columns(const Recording& r,
                                             const core::engine::MarkerModel& model);

struct SimOptions {
  core::engine::EngineConfig engine{};
  int lag_frames = 0;  // > 0: also run with this output lag and score it
  std::size_t plot_marker = 0;
};

struct Bucket {
  std::string label;
  double lo_ms = 0.0;
  double hi_ms = 0.0;
  std::size_t gaps = 0;
  std::size_t n = 0;  // scored samples (engine has a position, baseline too)
  double rmse_mm = 0.0;
  double p95_mm = 0.0;
  double base_rmse_mm = 0.0;
  double base_p95_mm = 0.0;
  std::size_t n_lag = 0;
  double lag_rmse_mm = 0.0;
  double lag_p95_mm = 0.0;
  std::size_t n_cluster = 0;  // samples with >= 3 cluster mates visible
  double cluster_rmse_mm = 0.0;
  std::size_t unfilled = 0;  // samples the engine left missing
};

struct SimResult {
  std::size_t frames = 0;
  std::size_t markers = 0;
  double rate_hz = 0.0;
  std::size_t visible = 0;
  std::size_t correct = 0;
  std::size_t wrong = 0;
  std::size_t unlabeled = 0;
  double accuracy = 0.0;
  double accuracy_after_start = 0.0;  // from the first fully correct frame on
  double first_correct_ms = -1.0;     // time until all visible markers are correct
  std::size_t ghost_points = 0;
  std::size_t ghosts_leaked = 0;      // ghost points the output labeled as a marker
  double ghost_leakage = 0.0;         // ghosts_leaked / ghost_points (share of the ghosts injected)
  double ghost_leakage_output = 0.0;  // ghosts_leaked / (frames x markers): share of the output
  std::size_t long_swaps = 0;         // runs > 10 frames of a marker on another marker's point
  std::size_t longest_swap_frames = 0;
  std::size_t swaps_injected = 0;
  std::size_t occlusions = 0;
  std::size_t dropped_frames = 0;
  std::uint64_t swaps_repaired = 0;
  std::uint64_t relabels = 0;
  std::uint64_t new_tracks = 0;
  std::uint64_t ghosts_rejected = 0;
  std::vector<Bucket> buckets;
  // Hidden samples in gaps shorter than the lag (frames), lag 0 and lag N (when a lag is set).
  std::size_t short_gap_n = 0;
  double short_gap_rmse_mm = 0.0;
  std::size_t lag_short_gap_n = 0;
  double lag_short_gap_rmse_mm = 0.0;
  // Identification of the lag-N output (look-back corrections applied), when a lag is set.
  double lag_accuracy = 0.0;
  std::size_t lag_wrong = 0;
  std::size_t lag_unlabeled = 0;
  double lag_ghost_leakage = 0.0;
  std::size_t lag_long_swaps = 0;
  std::size_t pred_rigid = 0;
  std::size_t pred_neighbours = 0;
  std::size_t pred_constraints = 0;
  std::size_t pred_own = 0;
  double step_mean_us = 0.0;
  double step_p99_us = 0.0;
  double step_max_us = 0.0;
  int lag_frames = 0;
  // For the plots: lag-0 output and truth of the plotted marker, per frame (NaN = none).
  std::size_t plot_marker = 0;
  std::string plot_name;
  std::vector<float> plot_truth;  // frames x 3
  std::vector<float> plot_out;    // frames x 3
  std::vector<std::uint8_t> plot_state;
  std::vector<std::uint8_t> plot_visible;
};

/// Runs the engine over an injected input and scores it. `truth` holds the model's markers in
/// the columns given by `model_index` (see match_columns).
[[nodiscard]] SimResult run_sim(const Recording& truth, const std::vector<int>& model_index,
                                const core::engine::MarkerModel& model, const SimInput& input,
                                const SimOptions& options);

/// Scores already-computed lag-0 outputs (used by the demo, which runs through the loop).
/// outputs[k] and points[k] belong to input frame index frame_index[k]; points[k][m] = input
/// point index marker m was measured from (-1 none).
[[nodiscard]] SimResult score_outputs(const Recording& truth, const std::vector<int>& model_index,
                                      const core::engine::MarkerModel& model, const SimInput& input,
                                      const std::vector<core::MarkerFrame>& outputs,
                                      const std::vector<std::vector<int>>& points,
                                      const std::vector<std::size_t>& frame_index,
                                      std::size_t short_gap_frames = 0);

[[nodiscard]] std::string summary_table(const SimResult& r);
[[nodiscard]] std::string result_json(const SimResult& r);
/// summary.md, fill_error.svg, trajectory.svg in `dir` (created).
void write_report(const std::string& dir, const SimResult& r);

}  // namespace host_sim::engine
