// libFuzzer target: the TRC reader, then the writer and a re-read of whatever it accepted.
// Only host_sim::Error is an acceptable way to reject input; anything else (a crash, a sanitizer
// report, another exception) is a bug. Seed with the real .trc files (copied to /tmp).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "host_sim/error.hpp"
#include "host_sim/io/trc.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const host_sim::Recording r = host_sim::io::read_trc_text(text, "fuzz.trc");
    const host_sim::Recording again =
        host_sim::io::read_trc_text(host_sim::io::write_trc_text(r), "fuzz-rt.trc");
    if (again.marker_count() != r.marker_count() || again.frame_count() != r.frame_count()) {
      __builtin_trap();  // the writer must produce what the reader accepts, same shape
    }
  } catch (const host_sim::Error&) {
  }
  return 0;
}
