// Error: what host-side code throws for bad input or bad usage. main() prints what() as one line
// ("gapless: <what>") and exits non-zero. Messages name the file/field and the reason.
#pragma once

#include <stdexcept>
#include <string>

namespace host_sim {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace host_sim
