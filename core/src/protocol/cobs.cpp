#include "core/protocol/cobs.hpp"

namespace core::protocol {

Status cobs_encode(const std::uint8_t* in, std::size_t n, std::uint8_t* out, std::size_t out_cap,
                   std::size_t& written) noexcept {
  written = 0;
  if (out_cap == 0) {
    return Status::kTooLarge;
  }
  std::size_t code_at = 0;  // where the current block's code byte goes
  std::size_t w = 1;
  std::uint8_t code = 1;
  for (std::size_t i = 0; i < n; ++i) {
    if (in[i] == 0U) {
      out[code_at] = code;
      code = 1;
      code_at = w++;
      if (w > out_cap) {
        return Status::kTooLarge;
      }
      continue;
    }
    if (w >= out_cap) {
      return Status::kTooLarge;
    }
    out[w++] = in[i];
    ++code;
    // A full block (254 data bytes) ends without an implied zero; a new block starts unless the
    // input ends here (then the final code byte 0xFF closes it).
    if (code == 0xFFU && i + 1 < n) {
      out[code_at] = code;
      code = 1;
      code_at = w++;
      if (w > out_cap) {
        return Status::kTooLarge;
      }
    }
  }
  out[code_at] = code;
  written = w;
  return Status::kOk;
}

Status cobs_decode(const std::uint8_t* in, std::size_t n, std::uint8_t* out, std::size_t out_cap,
                   std::size_t& written) noexcept {
  written = 0;
  if (n == 0) {
    return Status::kMalformed;
  }
  std::size_t r = 0;
  std::size_t w = 0;
  while (r < n) {
    const std::uint8_t code = in[r];
    if (code == 0U) {
      return Status::kMalformed;
    }
    if (r + code > n) {
      return Status::kMalformed;  // block runs past the frame: torn or corrupted
    }
    ++r;
    for (std::uint8_t k = 1; k < code; ++k) {
      if (in[r] == 0U) {
        return Status::kMalformed;
      }
      if (w >= out_cap) {
        return Status::kTooLarge;
      }
      out[w++] = in[r++];
    }
    // Every block but a full one (0xFF) and the last one stands for a zero byte after it.
    if (code != 0xFFU && r < n) {
      if (w >= out_cap) {
        return Status::kTooLarge;
      }
      out[w++] = 0U;
    }
  }
  written = w;
  return Status::kOk;
}

}  // namespace core::protocol
