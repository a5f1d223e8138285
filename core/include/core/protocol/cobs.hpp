// COBS (Consistent Overhead Byte Stuffing, Cheshire & Baker 1999): removes every 0x00 from a
// message so that 0x00 can delimit frames on a byte stream (serial). Encoded size is at most
// n + n/254 + 1 bytes. Buffers are the caller's; nothing is allocated.
// Callers: the serial source (decode), `gapless send` over serial (encode), tests.
// Cost: O(n), one pass.
#pragma once

#include <cstddef>
#include <cstdint>

#include "core/status.hpp"

namespace core::protocol {

/// Worst-case encoded size (without the 0x00 delimiter) of an n-byte message.
[[nodiscard]] constexpr std::size_t cobs_max_encoded_bytes(std::size_t n) noexcept {
  return n + n / 254U + 1U;
}

/// Encodes `in[0..n)` into `out` (no delimiter is appended). kTooLarge when `out_cap` is too
/// small (then `written` is 0). An empty message encodes to the single byte 0x01.
[[nodiscard]] Status cobs_encode(const std::uint8_t* in, std::size_t n, std::uint8_t* out,
                                 std::size_t out_cap, std::size_t& written) noexcept;

/// Decodes one encoded frame (delimiter already removed). kMalformed when the frame contains a
/// 0x00, is empty, or a code byte points past its end; kTooLarge when `out_cap` is too small.
/// On error `written` is 0.
[[nodiscard]] Status cobs_decode(const std::uint8_t* in, std::size_t n, std::uint8_t* out,
                                 std::size_t out_cap, std::size_t& written) noexcept;

}  // namespace core::protocol
