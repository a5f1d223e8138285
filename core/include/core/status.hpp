// Status codes returned by every fallible call in core, hal and firmware.
// Callers: everyone. Cost: none (a byte). Bad input is normal: callers reject, count and continue.
#pragma once

#include <cstdint>

namespace core {

enum class Status : std::uint8_t {
  kOk = 0,
  kNoData,           // nothing ready (non-blocking poll)
  kFull,             // fixed capacity reached; the item was not stored
  kInvalidArgument,  // caller passed something out of range
  kMalformed,        // input bytes do not form a valid message
  kBadChecksum,      // CRC mismatch
  kBadVersion,       // protocol version not supported
  kTooLarge,         // input exceeds a compile-time capacity
  kNotReady,         // object used before it was configured/armed
  kIoError,          // the OS refused (hal only)
  kTimeout,          // a deadline passed
};

/// Short stable name for logs and stats ("ok", "no_data", ...). Never null.
[[nodiscard]] const char* to_string(Status s) noexcept;

[[nodiscard]] constexpr bool ok(Status s) noexcept {
  return s == Status::kOk;
}

}  // namespace core
