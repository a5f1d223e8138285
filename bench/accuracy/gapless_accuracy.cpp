// gapless_accuracy: cuts artificial gaps into complete real recordings and scores every predictor
// and interpolator against the removed data (docs/ACCURACY.md); --tune measures the Kalman noise
// parameters (docs/KALMAN.md). Usage:
//   gapless_accuracy [--data DIR] [--trials N] [--seed S] [--tune] [files...]
// Files are relative to the data folder (default: the build's GAPLESS_DATA_DIR, or $GAPLESS_DATA).
#include <CLI/CLI.hpp>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include "accuracy/accuracy.hpp"

int main(int argc, char** argv) {
  CLI::App app{"gapless gap-filling accuracy on real recordings"};
  const char* env = std::getenv("GAPLESS_DATA");
  std::string data = env != nullptr ? env : GAPLESS_DATA_DIR;
  host_sim::accuracy::Options opt;
  bool tune = false;
  std::vector<std::string> files = {
      "kineticstoolkit+kineticstoolkit/data/kinematics_tennis_serve.c3d",
      "keenon+nimblephysics/data/osim/Sprinter/run0900cms.trc",
      "opensim-org+opensim-models/Pipelines/Gait10dof18musc/ExperimentalData/subject01_walk.trc",
      "yz-cnsdqz+dynamic_clustering/ActionSegmentation_Pose/HDM05-Parser/data/"
      "HDM_dg_06-03_03_120.c3d",
      "opensim-org+opensim-models/Pipelines/Rajagopal/ExpData/motion_capture_walk.trc",
      "keenon+nimblephysics/data/osim/AlanBug2/step_width.trc",
      "Biomechanical-ToolKit+BTKData/Input/C3DSamples/PiG/PiG_Motion-FlatFoot-Full.c3d",
  };
  std::vector<std::string> given;
  app.add_option("--data", data, "folder of the real recordings");
  app.add_option("--trials", opt.trials_per_marker, "gap places per marker and gap length");
  app.add_option("--seed", opt.seed, "random seed of the gap places");
  app.add_flag("--tune", tune, "measure Kalman noise parameters instead of the gap study");
  app.add_option("files", given, "recordings (relative to --data unless absolute)");
  CLI11_PARSE(app, argc, argv);
  if (!given.empty()) {
    files = given;
  }
  std::vector<std::string> paths;
  for (const std::string& f : files) {
    paths.push_back(!f.empty() && f[0] == '/' ? f : data + "/" + f);
  }
  try {
    if (tune) {
      host_sim::accuracy::run_kalman_tuning(paths, opt, std::cout);
    } else {
      host_sim::accuracy::run_gap_study(paths, opt, std::cout);
    }
  } catch (const std::exception& e) {
    std::cerr << "gapless_accuracy: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
