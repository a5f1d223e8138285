// gapless_engine_callgrind: steps one engine scene (scenes.hpp) for callgrind. The timed part is
// the function gapless_measured_steps alone, so run it as
//   valgrind --tool=callgrind --collect-atstart=no --toggle-collect=gapless_measured_steps
//     gapless_engine_callgrind KIND MARKERS GHOSTS FRAMES   (one command line)
// and Ir / FRAMES is the instruction count per frame after warm-up (configure, the
// kWarmupFrames warm-up steps and building the frames are outside the collected function).
// KIND: typical, anonymous, packed, mismatch. Not a test: nothing is asserted.
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "core/engine/engine.hpp"
#include "scenes.hpp"

extern "C" __attribute__((noinline)) void gapless_measured_steps(core::engine::Engine* engine,
                                                                 const core::PointFrame* frames,
                                                                 std::size_t n,
                                                                 core::MarkerFrame* out) {
  for (std::size_t i = 0; i < n; ++i) {
    engine->step(frames[i], *out);
  }
  asm volatile("" : : "r"(out) : "memory");  // keep the output alive
}

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fputs("usage: gapless_engine_callgrind KIND MARKERS GHOSTS FRAMES\n", stderr);
    return 2;
  }
  bench_engine::Case c;
  c.kind = argv[1];
  c.markers = std::strtoul(argv[2], nullptr, 10);
  c.ghosts = std::strtoul(argv[3], nullptr, 10);
  const std::size_t frames = std::strtoul(argv[4], nullptr, 10);
  if (c.kind != "typical" && c.kind != "anonymous" && c.kind != "packed" && c.kind != "mismatch") {
    std::fprintf(stderr, "gapless_engine_callgrind: unknown kind '%s'\n", argv[1]);
    return 2;
  }
  const host_sim::SyntheticScene scene(bench_engine::input_options(c));
  auto engine = std::make_unique<core::engine::Engine>();
  if (engine->configure(bench_engine::model_for(c), core::engine::EngineConfig{}) !=
      core::Status::kOk) {
    std::fputs("gapless_engine_callgrind: engine configure failed\n", stderr);
    return 1;
  }
  auto out = std::make_unique<core::MarkerFrame>();
  std::vector<core::PointFrame> input(frames);
  std::uint64_t f = 0;
  for (; f < bench_engine::kWarmupFrames; ++f) {
    scene.frame(f, input[0]);
    engine->step(input[0], *out);
  }
  double points = 0.0;
  for (std::size_t i = 0; i < frames; ++i) {
    scene.frame(f + i, input[i]);
    points += static_cast<double>(input[i].points.size());
  }
  gapless_measured_steps(engine.get(), input.data(), frames, out.get());
  std::printf("kind=%s markers=%zu ghosts=%zu frames=%zu points_per_frame=%.1f\n", c.kind.c_str(),
              c.markers, c.ghosts, frames, frames > 0 ? points / static_cast<double>(frames) : 0.0);
  return 0;
}
