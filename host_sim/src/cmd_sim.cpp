// `gapless sim IN --model MODEL [--faults PROFILE] [--seed S] [--report DIR] [--json FILE]`:
// the complete labeled recording IN is the ground truth; faults are injected, the engine runs
// causally, the result is scored (docs/SIM.md).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>
#include <string>

#include "host_sim/commands.hpp"
#include "host_sim/engine/model_io.hpp"
#include "host_sim/engine/sim.hpp"
#include "host_sim/error.hpp"
#include "host_sim/io/recording_io.hpp"
#include "host_sim/synthetic_arm.hpp"

namespace host_sim {
void add_sim_command(CLI::App& app, int& exit_code) {
  auto* cmd =
      app.add_subcommand("sim", "Inject faults into a labeled recording, run the engine, score it");
  struct Args {
    std::string in;
    std::string model;
    std::string faults;
    std::string report;
    std::string json;
    std::uint64_t seed = 1;
    int lag = 0;
    std::string predictor = "avg";
    bool no_rigid = false;
    bool no_constraints = false;
    bool no_region_relabel = false;
    bool print_profile = false;
    std::size_t learn_first = 0;
    std::size_t learn_last = 0;
    std::size_t first = 0;
    std::size_t last = 0;
    int confirm_frames = core::engine::EngineConfig{}.confirm_frames;
    std::uint32_t scratch_step_work = 0;
    std::string model_out;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("input", a->in, "Complete labeled recording (the ground truth)")->required();
  cmd->add_option("--model", a->model,
                  "Model file (TOML), or 'auto' to learn it from --learn-first/--learn-last")
      ->required();
  cmd->add_option("--faults", a->faults,
                  "Fault profile (TOML, docs/SIM.md); default profile if absent");
  cmd->add_option("--seed", a->seed, "Random seed of the fault injection");
  cmd->add_option("--report", a->report, "Folder for summary.md and SVG plots");
  cmd->add_option("--json", a->json, "Write the scores as JSON");
  cmd->add_option("--scratch-step-work", a->scratch_step_work,
                  "Work per frame of the identification from scratch, as gaplessd's "
                  "scratch_step_work (0 = all in one frame)");
  cmd->add_option("--lag", a->lag, "Also run with this output lag (frames, 1..50) and score it")
      ->check(CLI::Range(0, 50));
  cmd->add_option("--predictor", a->predictor, "Own-history predictor: avg (n=12) or kalman")
      ->check(CLI::IsMember({"avg", "kalman"}));
  cmd->add_flag("--no-rigid", a->no_rigid, "Do not use rigid cluster fits");
  cmd->add_flag("--no-constraints", a->no_constraints, "Do not use distance-constraint correction");
  cmd->add_flag("--no-region-relabel", a->no_region_relabel,
                "Do not label groups of markers again (docs/ENGINE.md, step 7f)");
  cmd->add_option("--confirm-frames", a->confirm_frames,
                  "Frames a new track is held as a candidate before it may be identified "
                  "(with --lag, its earlier frames are labeled back)")
      ->check(CLI::Range(1, 40));
  cmd->add_flag("--print-profile", a->print_profile,
                "Print the fault profile used (TOML) and exit");
  cmd->add_option("--learn-first", a->learn_first, "With --model auto: first frame learned from");
  cmd->add_option("--learn-last", a->learn_last,
                  "With --model auto: end frame (exclusive, 0 = all)");
  cmd->add_option("--save-model", a->model_out, "With --model auto: write the learned model here");
  cmd->add_option("--first", a->first, "First frame of the recording simulated");
  cmd->add_option("--last", a->last, "End frame simulated (exclusive, 0 = all)");
  cmd->callback([a, &exit_code] {
    const engine::FaultProfile profile =
        a->faults.empty() ? engine::FaultProfile{} : engine::read_fault_profile(a->faults);
    if (a->print_profile) {
      std::fputs(engine::fault_profile_to_toml(profile).c_str(), stdout);
      exit_code = 0;
      return;
    }
    // "synthetic-arm": the demo's built-in capture (13 s at 200 Hz) instead of a file.
    Recording full;
    if (a->in == "synthetic-arm") {
      SyntheticArmOptions so;
      so.seconds = 13.0;
      so.seed = 1;  // the capture is fixed; --seed varies the faults
      full = make_synthetic_arm(so);
    } else {
      full = io::read_recording(a->in);
    }
    core::engine::MarkerModel model;
    if (a->model == "auto") {
      engine::LearnOptions lo;
      lo.first_frame = a->learn_first;
      lo.last_frame = a->learn_last;
      model = engine::learn_model(full, lo);
      if (!a->model_out.empty()) {
        engine::write_model(model, a->model_out);
      }
    } else {
      model = engine::read_model(a->model);
    }
    const Recording truth =
        (a->first > 0 || a->last > 0) ? slice_frames(full, a->first, a->last) : full;
    const std::vector<int> idx = engine::match_columns(truth, model);
    const engine::SimInput input = engine::inject_faults(truth, idx, profile, a->seed);
    engine::SimOptions opt;
    opt.engine.rate_hz = static_cast<float>(truth.rate_hz > 0.0 ? truth.rate_hz : 100.0);
    opt.engine.own_predictor = a->predictor == "kalman"
                                   ? core::engine::OwnPredictor::kKalman
                                   : core::engine::OwnPredictor::kAverageVelocity;
    opt.engine.use_rigid = !a->no_rigid;
    opt.engine.use_constraints = !a->no_constraints;
    opt.engine.region_relabel = !a->no_region_relabel;
    opt.engine.confirm_frames = a->confirm_frames;
    opt.engine.scratch_step_work = a->scratch_step_work;
    opt.lag_frames = a->lag;
    const engine::SimResult r = engine::run_sim(truth, idx, model, input, opt);
    std::printf("gapless sim: %s, seed %llu\n", a->in.c_str(),
                static_cast<unsigned long long>(a->seed));
    std::fputs(engine::summary_table(r).c_str(), stdout);
    if (!a->report.empty()) {
      engine::write_report(a->report, r);
    }
    if (!a->json.empty()) {
      io::write_file_bytes(a->json, engine::result_json(r));
    }
    exit_code = 0;
  });
}

}  // namespace host_sim
