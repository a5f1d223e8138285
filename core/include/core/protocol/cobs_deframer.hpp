// CobsDeframer: turns a byte stream (serial) into COBS-decoded frames delimited by 0x00.
// Resynchronises at the next delimiter after garbage, a torn frame or an over-long run, and
// reports each bad frame once. Idle delimiters (0x00 0x00) are not frames and not errors.
// Callers: the serial reader thread, tests. Cost: O(1) per byte, a decode per frame; two
// fixed buffers inline (about 11 KB), no heap.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "core/protocol/cobs.hpp"
#include "core/protocol/wire.hpp"
#include "core/status.hpp"

namespace core::protocol {

class CobsDeframer {
 public:
  enum class Event : std::uint8_t {
    kNone = 0,   // byte stored; no frame finished
    kFrame = 1,  // a delimiter ended a frame that COBS-decoded: see frame()/frame_size()
    kError = 2,  // a delimiter ended a bad frame (see error()): COBS error or over-long
  };

  static constexpr std::size_t kMaxEncodedBytes = cobs_max_encoded_bytes(kMaxMessageBytes);

  [[nodiscard]] Event feed(std::uint8_t byte) noexcept {
    if (byte != 0U) {
      if (n_ < enc_.size()) {
        enc_[n_++] = byte;
      } else {
        overflow_ = true;  // keep discarding until the delimiter
      }
      return Event::kNone;
    }
    const std::size_t n = n_;
    const bool overflow = overflow_;
    n_ = 0;
    overflow_ = false;
    if (n == 0 && !overflow) {
      return Event::kNone;  // idle delimiter
    }
    if (overflow) {
      error_ = Status::kTooLarge;
      return Event::kError;
    }
    error_ = cobs_decode(enc_.data(), n, dec_.data(), dec_.size(), dec_n_);
    return error_ == Status::kOk ? Event::kFrame : Event::kError;
  }

  /// Drops a partial frame (e.g. after a read error).
  void reset() noexcept {
    n_ = 0;
    overflow_ = false;
  }

  [[nodiscard]] const std::uint8_t* frame() const noexcept { return dec_.data(); }
  [[nodiscard]] std::size_t frame_size() const noexcept { return dec_n_; }
  [[nodiscard]] Status error() const noexcept { return error_; }

 private:
  std::array<std::uint8_t, kMaxEncodedBytes> enc_{};
  std::array<std::uint8_t, kMaxMessageBytes> dec_{};
  std::size_t n_ = 0;
  std::size_t dec_n_ = 0;
  bool overflow_ = false;
  Status error_ = Status::kOk;
};

}  // namespace core::protocol
