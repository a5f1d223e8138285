#include "data_dir.hpp"

#include <cstdlib>

namespace test_support {

std::string data_dir() {
  if (const char* env = std::getenv("GAPLESS_DATA"); env != nullptr && *env != '\0') {
    return env;
  }
  return GAPLESS_DATA_DIR;
}

std::string data_path(const std::string& relative) {
  return data_dir() + "/" + relative;
}

}  // namespace test_support
