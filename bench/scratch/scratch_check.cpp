// gapless_scratch_check RECORDING [FIRST_FRAME] [FRAMES] [LEARN_FIRST LEARN_LAST] [BUDGET]
// Learns a model from the labeled recording (or from frames [LEARN_FIRST, LEARN_LAST)), then
// runs core::engine::ScratchIdentifier on the shuffled measured points of FRAMES frames from
// FIRST_FRAME and prints, per frame, how many markers it labeled, how many correctly, the work
// spent and the wall time. The numbers in docs/ENGINE.md come from this program.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "core/engine/scratch_id.hpp"
#include "host_sim/engine/model_io.hpp"
#include "host_sim/io/recording_io.hpp"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr,
                 "usage: gapless_scratch_check RECORDING [FIRST_FRAME] [FRAMES] [LEARN_FIRST "
                 "LEARN_LAST] [BUDGET]\n");
    return 2;
  }
  try {
    const host_sim::Recording r = host_sim::io::read_recording(argv[1]);
    const std::size_t first = argc > 2 ? std::stoul(argv[2]) : 0;
    const std::size_t frames = argc > 3 ? std::stoul(argv[3]) : 8;
    host_sim::engine::LearnOptions lo;
    if (argc > 5) {
      lo.first_frame = std::stoul(argv[4]);
      lo.last_frame = std::stoul(argv[5]);
    }
    const auto budget = static_cast<std::uint32_t>(argc > 6 ? std::stoul(argv[6]) : 10000000UL);
    const core::engine::MarkerModel model = host_sim::engine::learn_model(r, lo);
    std::printf("model: %zu markers, %zu clusters, %zu constraints, noise %.3f mm\n",
                model.marker_count, model.clusters.size(), model.constraints.size(),
                static_cast<double>(model.noise_mm));
    auto id = std::make_unique<core::engine::ScratchIdentifier>();
    core::engine::ScratchParams sp;  // as the engine configures it
    sp.rigid_tol_mm = std::max(10.0F, 6.0F * model.noise_mm);
    if (id->configure(&model, sp) != core::Status::kOk) {
      std::fprintf(stderr, "gapless_scratch_check: the learned model is invalid\n");
      return 1;
    }
    std::vector<int> col(model.marker_count, -1);
    for (std::size_t m = 0; m < model.marker_count; ++m) {
      for (std::size_t c = 0; c < r.marker_count(); ++c) {
        if (r.names[c] == host_sim::engine::marker_name(model, m)) {
          col[m] = static_cast<int>(c);
        }
      }
    }
    std::mt19937 rng(1);
    for (std::size_t f = first; f < first + frames && f < r.frame_count(); ++f) {
      std::vector<core::Vec3f> pts;
      std::vector<int> truth;
      for (std::size_t m = 0; m < model.marker_count; ++m) {
        if (col[m] >= 0 && r.has(f, static_cast<std::size_t>(col[m]))) {
          pts.emplace_back(r.pos(f, static_cast<std::size_t>(col[m])));
          truth.push_back(static_cast<int>(m));
        }
      }
      std::vector<std::size_t> perm(pts.size());
      for (std::size_t i = 0; i < perm.size(); ++i) {
        perm[i] = i;
      }
      std::shuffle(perm.begin(), perm.end(), rng);
      std::vector<core::Vec3f> shuffled(pts.size());
      std::vector<int> shuffled_truth(pts.size());
      for (std::size_t i = 0; i < perm.size(); ++i) {
        shuffled[i] = pts[perm[i]];
        shuffled_truth[i] = truth[perm[i]];
      }
      // How many of the model's constraints the true labeling itself breaks (tolerance as the
      // identifier's): a model learned in another posture may not hold.
      std::vector<int> pos_of(model.marker_count, -1);
      for (std::size_t i = 0; i < truth.size(); ++i) {
        pos_of[static_cast<std::size_t>(truth[i])] = static_cast<int>(i);
      }
      int checked = 0;
      int broken = 0;
      for (const core::engine::DistanceConstraint& c : model.constraints) {
        const int pa = pos_of[c.a];
        const int pb = pos_of[c.b];
        if (pa < 0 || pb < 0) {
          continue;
        }
        ++checked;
        const float tol = sp.margin_std * std::sqrt(c.std_mm * c.std_mm +
                                                    2.0F * model.noise_mm * model.noise_mm) +
                          sp.tol_mm;
        // Out to the learned range where it reaches farther, as in the identifier.
        const float below = c.mean_mm - c.tol_below_mm(tol);
        const float above = c.mean_mm + c.tol_above_mm(tol);
        const float d =
            (pts[static_cast<std::size_t>(pa)] - pts[static_cast<std::size_t>(pb)]).norm();
        broken += d < below || d > above ? 1 : 0;
      }
      std::vector<std::int16_t> pom(model.marker_count, -1);
      const auto t0 = std::chrono::steady_clock::now();
      const core::engine::ScratchResult res = id->identify(
          nullptr, nullptr, shuffled.data(), shuffled.size(), true, budget, pom.data());
      const double ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      int ok = 0;
      int wrong = 0;
      for (std::size_t m = 0; m < model.marker_count; ++m) {
        if (pom[m] >= 0) {
          (shuffled_truth[static_cast<std::size_t>(pom[m])] == static_cast<int>(m) ? ok : wrong)++;
        }
      }
      std::printf(
          "frame %zu: points %zu labeled %d correct %d wrong %d work %u time %.1f ms%s; the true "
          "labeling breaks %d of %d constraints\n",
          f, pts.size(), res.labeled, ok, wrong, res.work, ms,
          res.budget_exhausted ? " (budget exhausted)" : "", broken, checked);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gapless_scratch_check: %s\n", e.what());
    return 1;
  }
  return 0;
}
