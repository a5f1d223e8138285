// Inputs that once crashed, hung or misbehaved in the C3D reader (most found by fuzz_c3d): each
// must now be read or rejected with a host_sim::Error naming the input, nothing else.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "host_sim/error.hpp"
#include "host_sim/io/c3d.hpp"

TEST_CASE("committed regression inputs are read or rejected cleanly") {
  std::size_t n = 0;
  for (const auto& e : std::filesystem::directory_iterator(C3D_REGRESSION_DIR)) {
    if (!e.is_regular_file() || e.path().filename().string().rfind("crash-", 0) != 0) {
      continue;
    }
    const std::string name = e.path().filename().string();
    CAPTURE(name);
    std::ifstream in(e.path(), std::ios::binary);
    const std::vector<std::uint8_t> b((std::istreambuf_iterator<char>(in)),
                                      std::istreambuf_iterator<char>());
    try {
      const host_sim::Recording r = host_sim::io::read_c3d_bytes(b.data(), b.size(), name);
      CHECK(r.states.size() == r.frame_count() * r.marker_count());
      // Whatever was read can be written and read back.
      const std::vector<std::uint8_t> w = host_sim::io::write_c3d_bytes(r);
      const host_sim::Recording back = host_sim::io::read_c3d_bytes(w.data(), w.size(), "rt");
      CHECK(back.frame_count() == r.frame_count());
    } catch (const host_sim::Error& err) {
      CHECK(std::string(err.what()).rfind(name + ": ", 0) == 0);
    }
    ++n;
  }
  SUCCEED(std::to_string(n) + " regression inputs");
}
