// `gapless clean IN -o OUT --model MODEL --mode realtime [--lag N]`: feeds IN frame by frame to
// the engine (each output frame uses input up to t+N only) and writes one column per model
// marker. Labels in IN are only source ids (column index + 1), never the truth.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>
#include <string>

#include "core/engine/lagged_engine.hpp"
#include "host_sim/commands.hpp"
#include "host_sim/engine/model_io.hpp"
#include "host_sim/error.hpp"
#include "host_sim/io/recording_io.hpp"

namespace host_sim {

void add_clean_command(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("clean", "Label and fill a recording with the real-time engine");
  struct Args {
    std::string in;
    std::string out;
    std::string model;
    std::string mode = "realtime";
    int lag = 0;
    bool smooth = false;
    std::uint32_t scratch_step_work = 0;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("input", a->in, "Recording (labeled, partly labeled or anonymous '*N')")
      ->required();
  cmd->add_option("-o,--output", a->out, "Output recording (.c3d, .trc, .csv)")->required();
  cmd->add_option("--model", a->model, "Marker model (TOML, `gapless model`)")->required();
  cmd->add_option("--mode", a->mode, "Processing mode")->check(CLI::IsMember({"realtime"}));
  cmd->add_option("--lag", a->lag, "Output lag in frames (0 = pure real time, <= 50)")
      ->check(CLI::Range(0, 50));
  cmd->add_flag("--smooth", a->smooth, "Kalman-smooth measured samples (no lag)");
  cmd->add_option("--scratch-step-work", a->scratch_step_work,
                  "Work per frame of the identification from scratch, as gaplessd's "
                  "scratch_step_work (0 = all in one frame)");
  cmd->callback([a, &exit_code] {
    const Recording in = io::read_recording(a->in);
    const core::engine::MarkerModel model = engine::read_model(a->model);
    core::engine::EngineConfig cfg;
    cfg.rate_hz = static_cast<float>(in.rate_hz > 0.0 ? in.rate_hz : 100.0);
    cfg.smooth_output = a->smooth;
    cfg.scratch_step_work = a->scratch_step_work;
    auto eng = std::make_unique<core::engine::LaggedEngine>();
    if (eng->configure(model, cfg, a->lag) != core::Status::kOk) {
      throw Error(a->model + ": the engine rejected the model");
    }
    Recording out;
    out.rate_hz = in.rate_hz;
    out.first_frame = in.first_frame;
    out.units_original = "mm";
    for (std::size_t m = 0; m < model.marker_count; ++m) {
      out.names.push_back(engine::marker_name(model, m));
    }
    out.resize(in.frame_count(), model.marker_count);
    auto pf = std::make_unique<core::PointFrame>();
    std::size_t dropped = 0;
    std::size_t next_out = 0;
    std::size_t counts[5] = {0, 0, 0, 0, 0};
    auto store = [&](const core::MarkerFrame& mf) {
      const std::size_t f = next_out++;
      for (std::size_t m = 0; m < model.marker_count && m < mf.markers.size(); ++m) {
        const core::MarkerSample& s = mf.markers[m];
        ++counts[static_cast<std::size_t>(s.state)];
        if (s.state == core::MarkerState::kMeasured) {
          out.set(f, m, s.pos_mm, SampleState::kMeasured);
        } else if (core::has_position(s.state)) {
          out.set(f, m, s.pos_mm, SampleState::kFilled, 0.0F);
        }
      }
    };
    for (std::size_t f = 0; f < in.frame_count(); ++f) {
      pf->frame_number = static_cast<std::uint64_t>(f + 1);
      pf->stamp_us = static_cast<std::uint64_t>(in.time_s(f) * 1e6);
      pf->points.clear();
      for (std::size_t c = 0; c < in.marker_count(); ++c) {
        if (!in.has(f, c)) {
          continue;
        }
        core::Point p;
        p.pos_mm = in.pos(f, c);
        p.source_id = static_cast<std::uint32_t>(c + 1);
        if (pf->points.push_back(p) != core::Status::kOk) {
          ++dropped;
        }
      }
      core::MarkerFrame mf;
      if (eng->step(*pf, mf)) {
        store(mf);
      }
    }
    core::MarkerFrame mf;
    while (eng->flush(mf)) {
      store(mf);
    }
    io::write_recording(out, a->out);
    std::printf(
        "clean: %zu frames, %zu markers, lag %d: measured %zu, predicted %zu, blended %zu, "
        "interpolated %zu, missing %zu samples%s -> %s\n",
        in.frame_count(), model.marker_count, a->lag, counts[1], counts[2], counts[3], counts[4],
        counts[0], dropped > 0 ? " (points beyond 256 per frame dropped)" : "", a->out.c_str());
    exit_code = 0;
  });
}

}  // namespace host_sim
