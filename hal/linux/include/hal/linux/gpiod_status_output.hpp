// GpiodStatusOutput: the status LEDs on GPIO lines through libgpiod's v1 API (Debian bookworm,
// Raspberry Pi OS bookworm: libgpiod 1.6). Lines are found by chip label (or name/path) and
// offset from the config; active-low per line. Lines are requested once (configure phase) and
// released in the destructor. Callers: gaplessd's loop via StatusOutput::show. Cost: one
// ioctl per line whose level changed.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "hal/status_output.hpp"

struct gpiod_chip;
struct gpiod_line;

namespace hal::linux {

struct GpioLineConfig {
  bool enabled = false;
  std::uint32_t offset = 0;
  bool active_low = false;
};

struct GpioConfig {
  /// Chip label ("pinctrl-bcm2711", "pinctrl-rp1"), name ("gpiochip0") or path ("/dev/gpiochip0").
  std::string chip;
  std::string consumer = "gaplessd";
  GpioLineConfig heartbeat;
  GpioLineConfig tracking;
  GpioLineConfig fault;
  GpioLineConfig frame_pulse;
};

class GpiodStatusOutput final : public StatusOutput {
 public:
  GpiodStatusOutput() = default;
  ~GpiodStatusOutput() override;

  /// Opens the chip and requests the enabled lines as outputs, all dark. On failure `error`
  /// names the chip or line and the reason, and nothing stays requested.
  [[nodiscard]] core::Status open(const GpioConfig& config, std::string& error);
  /// Releases lines and chip (also done by the destructor).
  void close() noexcept;

  [[nodiscard]] core::Status show(const StatusLevels& levels) noexcept override;
  [[nodiscard]] std::uint64_t write_errors() const noexcept { return write_errors_; }

 private:
  struct Line {
    gpiod_line* line = nullptr;
    bool active_low = false;
    int last = -1;  // physical value last written; -1 = never
  };
  gpiod_chip* chip_ = nullptr;
  std::array<Line, 4> lines_{};  // heartbeat, tracking, fault, frame_pulse
  std::uint64_t write_errors_ = 0;
};

}  // namespace hal::linux
