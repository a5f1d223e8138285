// `gapless model LABELED_RECORDING -o MODEL.toml`: learns a marker model (names, rigid clusters,
// distance constraints, chiralities, noise) from a labeled trial (docs/MODEL_FORMAT.md).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>
#include <string>

#include "host_sim/commands.hpp"
#include "host_sim/engine/model_io.hpp"
#include "host_sim/io/recording_io.hpp"

namespace host_sim {

void add_model_command(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("model", "Learn a marker model from a labeled recording");
  struct Args {
    std::string in;
    std::string out;
    engine::LearnOptions learn;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("input", a->in, "Labeled recording (c3d, trc, csv, tsv)")->required();
  cmd->add_option("-o,--output", a->out, "Model file to write (TOML)")->required();
  cmd->add_option("--first-frame", a->learn.first_frame, "First frame used (0-based)");
  cmd->add_option("--last-frame", a->learn.last_frame, "End frame (exclusive, 0 = all)");
  cmd->add_option("--cluster-std-mm", a->learn.cluster_std_mm,
                  "Pairs with a distance std below this are rigid (cluster)");
  cmd->add_option("--constraints-per-marker", a->learn.constraints_per_marker,
                  "Most stable pairs kept per marker");
  cmd->add_option("--cross-constraints-per-marker", a->learn.cross_constraints_per_marker,
                  "Further most stable pairs per marker to markers outside its rigid cluster");
  cmd->add_option("--range-quantile", a->learn.range_quantile,
                  "Share of each constraint's distances left out on each side of its range "
                  "(0 = no range)")
      ->check(CLI::Range(0.0, 0.5));
  cmd->add_option("--chiralities-per-pair", a->learn.chiralities_per_pair,
                  "Handedness entries kept per close marker pair (0 = none)");
  cmd->callback([a, &exit_code] {
    const Recording r = io::read_recording(a->in);
    const core::engine::MarkerModel m = engine::learn_model(r, a->learn);
    engine::write_model(m, a->out);
    std::size_t clustered = 0;
    for (const auto& c : m.clusters) {
      clustered += c.members.size();
    }
    std::printf(
        "model: %zu markers, %zu clusters (%zu markers), %zu constraints, %zu chiralities, noise "
        "%.3f mm -> %s\n",
        m.marker_count, m.clusters.size(), clustered, m.constraints.size(), m.chiralities.size(),
        static_cast<double>(m.noise_mm), a->out.c_str());
    exit_code = 0;
  });
}

}  // namespace host_sim
