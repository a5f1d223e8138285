// Runs the real `gapless` binary (path from GAPLESS_BIN, set by CTest).
#include <sys/wait.h>
#include <array>
#include <catch2/catch.hpp>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace {
struct Run {
  int code = -1;
  std::string out;
};
Run run(const std::string& args) {
  const char* bin = std::getenv("GAPLESS_BIN");
  REQUIRE(bin != nullptr);
  const std::string cmd = std::string(bin) + " " + args + " 2>&1";
  Run r;
  FILE* p = popen(cmd.c_str(), "r");
  REQUIRE(p != nullptr);
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), static_cast<int>(buf.size()), p) != nullptr) {
    r.out += buf.data();
  }
  const int st = pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}
}  // namespace

TEST_CASE("gapless --version and --help") {
  const Run v = run("--version");
  CHECK(v.code == 0);
  CHECK(v.out.find("gapless 0.1.0") != std::string::npos);
  const Run h = run("demo --help");
  CHECK(h.code == 0);
  CHECK(h.out.find("--seconds") != std::string::npos);
}

TEST_CASE("gapless rejects unknown commands with one line and a non-zero exit") {
  const Run r = run("no-such-command");
  CHECK(r.code != 0);
  CHECK(r.out.find("gapless:") == 0);
}

TEST_CASE("gapless demo runs end to end") {
  const Run r = run("demo --seconds 2");
  CHECK(r.code == 0);
  CHECK(r.out.find("gapless demo") != std::string::npos);
  CHECK(r.out.find("missed deadlines 0") != std::string::npos);
}
