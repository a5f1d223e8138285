// libFuzzer target: the CSV/TSV readers (Vicon Nexus, Qualisys, headerless, wide) and the
// content-sniffing dispatch for text input. C3D-looking input is skipped (fuzzed by the C3D
// target). Only host_sim::Error is an acceptable way to reject input.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "host_sim/error.hpp"
#include "host_sim/io/recording_io.hpp"
#include "host_sim/io/text_formats.hpp"

namespace {
template <typename F>
void guarded(F&& f) {
  try {
    f();
  } catch (const host_sim::Error&) {
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace io = host_sim::io;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  guarded([&] { (void)io::read_vicon_csv_text(text, "fuzz.csv"); });
  guarded([&] { (void)io::read_qualisys_tsv_text(text, "fuzz.tsv"); });
  guarded([&] { (void)io::read_headerless_csv_text(text, "fuzz.csv"); });
  guarded([&] {
    const host_sim::Recording r = io::read_wide_csv_text(text, "fuzz.csv");
    (void)io::read_wide_csv_text(io::write_wide_csv_text(r), "fuzz-rt.csv");
  });
  if (io::sniff_format(text) != io::FileFormat::kC3d) {
    guarded([&] { (void)io::read_recording_bytes(text, "fuzz.csv"); });
  }
  return 0;
}
