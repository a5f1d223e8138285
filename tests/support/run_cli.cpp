#include "run_cli.hpp"

#include <sys/wait.h>

#include <array>
#include <catch2/catch.hpp>
#include <cstdio>
#include <cstdlib>

namespace test_support {

CliResult run_program(const char* env_var, const std::string& args) {
  const char* bin = std::getenv(env_var);
  INFO("environment variable " << env_var << " (set by CTest)");
  REQUIRE(bin != nullptr);
  const std::string cmd = std::string(bin) + " " + args + " 2>&1";
  CliResult r;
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

CliResult run_gapless(const std::string& args) {
  return run_program("GAPLESS_BIN", args);
}
CliResult run_gaplessd(const std::string& args) {
  return run_program("GAPLESSD_BIN", args);
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'') {
      q += "'\\''";
    } else {
      q += c;
    }
  }
  q += "'";
  return q;
}

}  // namespace test_support
