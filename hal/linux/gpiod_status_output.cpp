#include "hal/linux/gpiod_status_output.hpp"

#include <gpiod.h>

#include <cerrno>
#include <cstring>

namespace hal::linux {
namespace {

gpiod_chip* open_chip(const std::string& spec) {
  if (spec.empty()) {
    return nullptr;
  }
  // gpiod_chip_open_lookup accepts a path, a name or a number; labels need a scan.
  if (gpiod_chip* c = gpiod_chip_open_lookup(spec.c_str())) {
    return c;
  }
  gpiod_chip_iter* it = gpiod_chip_iter_new();
  if (it == nullptr) {
    return nullptr;
  }
  gpiod_chip* found = nullptr;
  gpiod_chip* c = nullptr;
  gpiod_foreach_chip_noclose(it, c) {
    if (found == nullptr && std::strcmp(gpiod_chip_label(c), spec.c_str()) == 0) {
      found = c;
    } else {
      gpiod_chip_close(c);
    }
  }
  gpiod_chip_iter_free_noclose(it);
  return found;
}

}  // namespace

GpiodStatusOutput::~GpiodStatusOutput() {
  close();
}

core::Status GpiodStatusOutput::open(const GpioConfig& config, std::string& error) {
  close();
  const std::array<const GpioLineConfig*, 4> wanted = {&config.heartbeat, &config.tracking,
                                                       &config.fault, &config.frame_pulse};
  const std::array<const char*, 4> names = {"heartbeat", "tracking", "fault", "frame_pulse"};
  bool any = false;
  for (const GpioLineConfig* w : wanted) {
    any = any || w->enabled;
  }
  if (!any) {
    return core::Status::kOk;  // no LEDs configured: show() does nothing
  }
  chip_ = open_chip(config.chip);
  if (chip_ == nullptr) {
    error = "gpio: cannot open chip '" + config.chip +
            "' (by path, name or label): " + std::strerror(errno);
    return core::Status::kIoError;
  }
  for (std::size_t i = 0; i < wanted.size(); ++i) {
    if (!wanted[i]->enabled) {
      continue;
    }
    gpiod_line* line = gpiod_chip_get_line(chip_, wanted[i]->offset);
    if (line == nullptr) {
      error = std::string("gpio.") + names[i] + ": chip '" + config.chip + "' has no line " +
              std::to_string(wanted[i]->offset);
      close();
      return core::Status::kInvalidArgument;
    }
    const int flags = wanted[i]->active_low ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0;
    // Dark at start: logical 0 (the kernel applies active-low for us).
    if (gpiod_line_request_output_flags(line, config.consumer.c_str(), flags, 0) != 0) {
      error = std::string("gpio.") + names[i] + ": cannot request line " +
              std::to_string(wanted[i]->offset) + " of '" + config.chip +
              "' as output: " + std::strerror(errno);
      close();
      return core::Status::kIoError;
    }
    lines_[i].line = line;
    lines_[i].active_low = wanted[i]->active_low;
    lines_[i].last = 0;
  }
  return core::Status::kOk;
}

void GpiodStatusOutput::close() noexcept {
  for (Line& l : lines_) {
    if (l.line != nullptr) {
      gpiod_line_release(l.line);
      l.line = nullptr;
      l.last = -1;
    }
  }
  if (chip_ != nullptr) {
    gpiod_chip_close(chip_);
    chip_ = nullptr;
  }
}

core::Status GpiodStatusOutput::show(const StatusLevels& levels) noexcept {
  const std::array<bool, 4> want = {levels.heartbeat, levels.tracking, levels.fault,
                                    levels.frame_pulse};
  core::Status result = core::Status::kOk;
  for (std::size_t i = 0; i < lines_.size(); ++i) {
    Line& l = lines_[i];
    const int v = want[i] ? 1 : 0;
    if (l.line == nullptr || l.last == v) {
      continue;
    }
    if (gpiod_line_set_value(l.line, v) != 0) {
      ++write_errors_;
      result = core::Status::kIoError;
      continue;
    }
    l.last = v;
  }
  return result;
}

}  // namespace hal::linux
