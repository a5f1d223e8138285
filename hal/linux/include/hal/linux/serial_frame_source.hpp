// SerialFrameSource: input points frames from a serial line (UART, USB CDC, a pty in tests):
// termios raw mode 8N1 at the configured baud, the own wire messages COBS-encoded and delimited
// by 0x00. The reader thread reads whatever arrived (byte by byte or in bursts), resynchronises
// at the next delimiter after garbage or a torn frame, and counts each bad frame once.
// Callers: gaplessd (open/start; loop: poll; stats thread: counters); tests over a pty pair.
// Cost: O(1) per byte plus one decode per frame; no heap after start().
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "core/protocol/cobs_deframer.hpp"
#include "hal/linux/reader_frame_source.hpp"

namespace hal::linux {

struct SerialSourceConfig {
  std::string device;  // "/dev/ttyAMA0", "/dev/ttyUSB0", a pty slave
  std::uint32_t baud = 921600;
};

/// The termios speed constant (a Bxxx value) for a numeric baud rate; false when this build's
/// libc has none for it.
[[nodiscard]] bool baud_to_speed(std::uint32_t baud, unsigned int& speed) noexcept;
/// "9600, 19200, ..., 4000000": what baud_to_speed accepts here, for error messages.
[[nodiscard]] std::string supported_bauds();
/// Puts an open tty into raw 8N1 mode at `baud` (also used by `gapless send`'s twin code and
/// tests). `error` names the rate or the OS's reason.
[[nodiscard]] core::Status configure_raw_tty(int fd, std::uint32_t baud, std::string& error);

class SerialFrameSource final : public ReaderFrameSource {
 public:
  SerialFrameSource() = default;
  ~SerialFrameSource() override;

  [[nodiscard]] core::Status open(const SerialSourceConfig& config, std::string& error);
  void close() noexcept;

 protected:
  void read_loop() noexcept override;
  [[nodiscard]] bool is_open() const noexcept override { return fd_ >= 0; }

 private:
  int fd_ = -1;
  core::protocol::CobsDeframer deframer_;
  std::array<std::uint8_t, 4096> chunk_{};
};

}  // namespace hal::linux
