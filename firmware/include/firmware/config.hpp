// gaplessd's configuration: one TOML file (example: firmware/gaplessd.example.toml), read and
// validated completely at start. Every error names the file, the field and expected vs found
// ("gaplessd.toml: input.udp.port: expected 1..65535, found 70000"); unknown keys are errors.
// Callers: gaplessd's main (--config, --check-config), tests. Configure phase only: allocates.
// Units: rate_hz, *_ms, *_s as named.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "hal/linux/gpiod_status_output.hpp"
#include "hal/linux/rt_setup.hpp"
#include "hal/linux/serial_frame_source.hpp"
#include "hal/linux/udp_frame_sink.hpp"
#include "hal/linux/udp_frame_source.hpp"

namespace firmware {

enum class InputKind : std::uint8_t { kUdp = 0, kSerial = 1 };

struct DaemonConfig {
  std::string path;  // the file it came from, for messages
  double rate_hz = 200.0;
  std::uint32_t lag_frames = 0;  // output lag the engine may use for interpolation (0..50)
  /// Work per cycle of the engine's identification from scratch (start-up, total loss): a
  /// larger search goes on over the next cycles (0 = all in one cycle, unbounded).
  std::uint32_t scratch_step_work = 100000;
  std::uint32_t max_frames_per_cycle = 4;
  std::uint32_t input_timeout_ms = 250;
  double stats_interval_s = 5.0;
  /// Marker slots of the source-id labeler (used while no model-based engine is configured).
  std::uint32_t markers = 64;
  std::vector<std::string> names;  // optional marker names, sent in the names message
  std::string model_path;          // optional; validated as readable

  InputKind input = InputKind::kUdp;
  hal::linux::UdpSourceConfig udp_in;
  hal::linux::SerialSourceConfig serial_in;
  hal::linux::UdpSinkConfig udp_out;
  hal::linux::GpioConfig gpio;
  hal::linux::RtConfig realtime;
};

struct ConfigResult {
  DaemonConfig config;
  std::vector<std::string> errors;  // one complete line each; empty = valid
  [[nodiscard]] bool ok() const noexcept { return errors.empty(); }
};

/// Reads and validates a file.
[[nodiscard]] ConfigResult load_config(const std::string& path);
/// Validates TOML text; `name` stands for the file in messages.
[[nodiscard]] ConfigResult parse_config(const std::string& text, const std::string& name);

}  // namespace firmware
