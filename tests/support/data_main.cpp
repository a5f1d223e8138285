// Catch2 main for tests that read the real recordings. Without the data folder the whole binary
// is skipped (exit 77, CTest's SKIP_RETURN_CODE) with a message saying why, unless
// GAPLESS_REQUIRE_DATA=1 (set by .ci/run), which turns the absence into a failure.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "data_dir.hpp"

int main(int argc, char** argv) {
  const std::string dir = test_support::data_dir();
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    const char* req = std::getenv("GAPLESS_REQUIRE_DATA");
    const bool required = req != nullptr && std::string(req) == "1";
    std::fprintf(stderr,
                 "%s: real recordings not found at '%s' (set GAPLESS_DATA to the shared/data "
                 "folder)%s\n",
                 argv[0], dir.c_str(),
                 required ? "; GAPLESS_REQUIRE_DATA=1, so this is a failure" : ": SKIPPED");
    return required ? 1 : 77;
  }
  return Catch::Session().run(argc, argv);
}
