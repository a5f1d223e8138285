// Marker models on the host: learning one from a labeled trial, and the TOML file format
// (docs/MODEL_FORMAT.md). Learning: pairwise distance statistics over the frames where both
// markers are measured; rigid clusters = greedy cliques of pairs whose distance std is below a
// threshold; constraints = each marker's most stable pairs; noise from second differences;
// cluster layouts = Procrustes mean over the frames where the whole cluster is visible;
// chiralities = quadruples around close constrained pairs whose signed volume kept its sign. The
// TOML functions wrap firmware/model_file.hpp (the one reader/writer gaplessd uses too) and throw.
// Callers: `gapless model`, `gapless sim`, `gapless clean`, `gapless demo`, tests.
// Cost: learning O(M^2 F); may allocate; throws host_sim::Error (file/field and reason).
// Units: mm.
#pragma once

#include <cstddef>
#include <string>

#include "core/engine/marker_model.hpp"
#include "host_sim/recording.hpp"

namespace host_sim::engine {

struct LearnOptions {
  /// Frames used: [first_frame, last_frame) as 0-based indices; last 0 = to the end.
  std::size_t first_frame = 0;
  std::size_t last_frame = 0;
  /// A pair belongs to a rigid cluster when its distance std is below
  /// max(cluster_std_mm, cluster_std_rel x mean).
  double cluster_std_mm = 2.0;
  double cluster_std_rel = 0.01;
  /// Constraints kept per marker (its most stable pairs) and the loosest std accepted.
  std::size_t constraints_per_marker = 6;
  /// Further constraints per marker to markers outside its rigid cluster (the most stable).
  std::size_t cross_constraints_per_marker = 4;
  double constraint_std_max_mm = 25.0;
  /// Each constraint's range (range_mm) leaves out this share of the trial's distances on
  /// each side (0.005: the 0.5th and 99.5th percentiles); 0 = no range (std only).
  double range_quantile = 0.005;
  /// Pairs seen together in fewer than this share of the frames are ignored.
  double min_covisible_share = 0.5;
  /// Chiralities: for each constrained pair closer than this (mean), the quadruples with two
  /// of the pair's constraint neighbours whose normalised signed volume kept its sign in at
  /// least `chirality_share` of the frames, the `chiralities_per_pair` with the largest 1st
  /// percentile of its magnitude (at least `chirality_min_abs`). `chiralities_per_pair` 0 = none.
  double chirality_max_pair_mm = 150.0;
  double chirality_share = 0.995;
  double chirality_min_abs = 0.02;
  std::size_t chiralities_per_pair = 4;
};

/// Learns a model from the labeled markers of `r` (unlabeled "*N" columns are skipped, at most
/// core::kMaxMarkers markers). Throws host_sim::Error when nothing usable is left.
[[nodiscard]] core::engine::MarkerModel learn_model(const Recording& r, const LearnOptions& o = {});

/// A model with names only (no structure): the engine then tracks without identification help.
[[nodiscard]] core::engine::MarkerModel names_only_model(const Recording& r, float noise_mm);

/// TOML text of a model (stable order, comments explaining every field).
[[nodiscard]] std::string model_to_toml(const core::engine::MarkerModel& m);
/// Parses TOML text; `name` is used in messages. Throws host_sim::Error on any problem.
[[nodiscard]] core::engine::MarkerModel model_from_toml(const std::string& text,
                                                        const std::string& name);
void write_model(const core::engine::MarkerModel& m, const std::string& path);
[[nodiscard]] core::engine::MarkerModel read_model(const std::string& path);

/// Marker names of a model as strings.
[[nodiscard]] std::string marker_name(const core::engine::MarkerModel& m, std::size_t i);

}  // namespace host_sim::engine
