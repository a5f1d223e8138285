// What the libgpiod fake (fake_gpiod.cpp) recorded. Tests reset it with state() = {}.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace fake_gpiod {

inline constexpr unsigned int kLines = 58;

struct LineState {
  bool requested = false;
  bool active_low = false;
  int physical = -1;  // level on the pin; -1 = never driven
  int writes = 0;
  int releases = 0;
  std::string consumer;
};

struct State {
  std::array<LineState, kLines> lines{};
  std::vector<std::string> calls;
  int chips_open = 0;
};

State& state();

}  // namespace fake_gpiod
