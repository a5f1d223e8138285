// libFuzzer target: the TOML readers (through firmware/toml.hpp): the marker model reader, then
// the writer and a re-read of whatever it accepted; the daemon config parser; the simulator's
// fault profile. A parser's error result (false, ConfigResult::errors, host_sim::Error) is the
// only acceptable way to reject input; a crash, an assert, a sanitizer report or another
// exception is a bug. Seeds: tests/fuzz/corpus/fuzz_model_toml/ (scripts/run-fuzzers).
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/engine/marker_model.hpp"
#include "firmware/config.hpp"
#include "firmware/model_file.hpp"
#include "host_sim/engine/sim.hpp"
#include "host_sim/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  static core::engine::MarkerModel model;  // large: never on the stack
  std::string error;
  if (firmware::model_from_toml(text, "fuzz-model.toml", model, error)) {
    const std::string again = firmware::model_to_toml(model);
    static core::engine::MarkerModel model2;
    if (!firmware::model_from_toml(again, "fuzz-model-rt.toml", model2, error) ||
        model2.marker_count != model.marker_count) {
      __builtin_trap();  // the writer must produce what the reader accepts
    }
  } else if (error.empty()) {
    __builtin_trap();  // a rejection must say why
  }
  const firmware::ConfigResult c = firmware::parse_config(text, "fuzz-gaplessd.toml");
  (void)c.ok();
  try {
    (void)host_sim::engine::fault_profile_from_toml(text, "fuzz-faults.toml");
  } catch (const host_sim::Error&) {
  }
  return 0;
}
