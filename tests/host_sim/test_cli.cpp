// Runs the real `gapless` binary (path from GAPLESS_BIN, set by CTest).
#include <catch2/catch.hpp>
#include <string>

#include "run_cli.hpp"

using test_support::run_gapless;

TEST_CASE("gapless --version and --help") {
  const auto v = run_gapless("--version");
  CHECK(v.code == 0);
  CHECK(v.out.find("gapless 0.1.0") != std::string::npos);
  const auto h = run_gapless("demo --help");
  CHECK(h.code == 0);
  CHECK(h.out.find("--seconds") != std::string::npos);
  const auto s = run_gapless("sim --help");
  CHECK(s.code == 0);
  CHECK(s.out.find("--no-region-relabel") != std::string::npos);
}

TEST_CASE("gapless rejects unknown commands with one line and a non-zero exit") {
  const auto r = run_gapless("no-such-command");
  CHECK(r.code != 0);
  CHECK(r.out.find("gapless:") == 0);
}
