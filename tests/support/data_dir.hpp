// Where the real recordings are: $GAPLESS_DATA if set, else ../shared/data beside the repository
// (the path CMake baked in). Callers: tests built with REAL_DATA.
#pragma once

#include <string>

namespace test_support {

/// The data folder (may not exist).
[[nodiscard]] std::string data_dir();
/// data_dir() + "/" + relative.
[[nodiscard]] std::string data_path(const std::string& relative);

}  // namespace test_support
