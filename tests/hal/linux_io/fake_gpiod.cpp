// A link-time fake of the libgpiod v1 functions GpiodStatusOutput uses. It models one chip
// ("gpiochip0", label "pinctrl-bcm2711", 58 lines) and the kernel's active-low inversion, and
// records every call so tests can check requests, writes and releases. Not thread-safe.
#include "fake_gpiod.hpp"

#include <gpiod.h>

#include <cerrno>
#include <cstring>

struct gpiod_line {
  unsigned int offset = 0;
};
struct gpiod_chip {
  gpiod_line lines[fake_gpiod::kLines];
};
struct gpiod_chip_iter {
  int next = 0;
};

namespace fake_gpiod {

State& state() {
  static State s;
  return s;
}

namespace {
gpiod_chip g_chip;
bool g_init = false;
gpiod_chip* chip() {
  if (!g_init) {
    for (unsigned int i = 0; i < kLines; ++i) {
      g_chip.lines[i].offset = i;
    }
    g_init = true;
  }
  return &g_chip;
}
}  // namespace

}  // namespace fake_gpiod

using fake_gpiod::state;

extern "C" {

gpiod_chip* gpiod_chip_open_lookup(const char* descr) {
  state().calls.push_back(std::string("open_lookup ") + descr);
  if (std::strcmp(descr, "gpiochip0") == 0 || std::strcmp(descr, "/dev/gpiochip0") == 0 ||
      std::strcmp(descr, "0") == 0) {
    ++state().chips_open;
    return fake_gpiod::chip();
  }
  errno = ENOENT;
  return nullptr;
}

void gpiod_chip_close(gpiod_chip* /*chip*/) {
  state().calls.emplace_back("chip_close");
  --state().chips_open;
}

const char* gpiod_chip_label(gpiod_chip* /*chip*/) {
  return "pinctrl-bcm2711";
}

gpiod_chip_iter* gpiod_chip_iter_new(void) {
  static gpiod_chip_iter it;
  it.next = 0;
  return &it;
}

gpiod_chip* gpiod_chip_iter_next_noclose(gpiod_chip_iter* iter) {
  if (iter->next++ == 0) {
    ++state().chips_open;
    return fake_gpiod::chip();
  }
  return nullptr;
}

void gpiod_chip_iter_free_noclose(gpiod_chip_iter* /*iter*/) {}

gpiod_line* gpiod_chip_get_line(gpiod_chip* chip, unsigned int offset) {
  if (offset >= fake_gpiod::kLines) {
    errno = EINVAL;
    return nullptr;
  }
  return &chip->lines[offset];
}

int gpiod_line_request_output_flags(gpiod_line* line, const char* consumer, int flags,
                                    int default_val) {
  fake_gpiod::LineState& l = state().lines[line->offset];
  if (l.requested) {
    errno = EBUSY;
    return -1;
  }
  l.requested = true;
  l.active_low = (flags & GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW) != 0;
  l.consumer = consumer;
  l.physical = (default_val != 0) != l.active_low ? 1 : 0;
  state().calls.push_back("request " + std::to_string(line->offset));
  return 0;
}

int gpiod_line_set_value(gpiod_line* line, int value) {
  fake_gpiod::LineState& l = state().lines[line->offset];
  if (!l.requested) {
    errno = EPERM;
    return -1;
  }
  ++l.writes;
  l.physical = (value != 0) != l.active_low ? 1 : 0;  // what the kernel drives on the pin
  state().calls.push_back("set " + std::to_string(line->offset) + "=" + std::to_string(value));
  return 0;
}

void gpiod_line_release(gpiod_line* line) {
  fake_gpiod::LineState& l = state().lines[line->offset];
  l.requested = false;
  ++l.releases;
  state().calls.push_back("release " + std::to_string(line->offset));
}

}  // extern "C"
