// libFuzzer target for the C3D reader: any input must be read or rejected with host_sim::Error;
// a crash, sanitizer report, hang or other exception is a bug. What was read is also written
// and read back, so the writer sees odd recordings too.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "host_sim/error.hpp"
#include "host_sim/io/c3d.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const host_sim::Recording r = host_sim::io::read_c3d_bytes(data, size, "fuzz.c3d");
    const std::vector<std::uint8_t> w = host_sim::io::write_c3d_bytes(r);
    (void)host_sim::io::read_c3d_bytes(w.data(), w.size(), "fuzz-rt.c3d");
  } catch (const host_sim::Error&) {
  }
  return 0;
}
