// Runs one of the project's programs as a child process and captures its output, for CLI tests.
// The program comes from the environment CTest sets for every test (GAPLESS_BIN for `gapless`,
// GAPLESSD_BIN for `gaplessd`), already prefixed with qemu under cross builds.
#pragma once

#include <string>

namespace test_support {

struct CliResult {
  int code = -1;    // exit status; -1 when killed by a signal
  std::string out;  // stdout and stderr, interleaved
};

/// Runs "$GAPLESS_BIN <args>" through the shell (args are shell words: quote paths yourself).
[[nodiscard]] CliResult run_gapless(const std::string& args);
/// Runs "$GAPLESSD_BIN <args>".
[[nodiscard]] CliResult run_gaplessd(const std::string& args);
/// Runs "${env_var} <args>"; fails the test when env_var is unset.
[[nodiscard]] CliResult run_program(const char* env_var, const std::string& args);

/// Quotes one argument for the shell.
[[nodiscard]] std::string shell_quote(const std::string& s);

}  // namespace test_support
