// The own wire protocol of gapless, version 1 (specified byte by byte in docs/protocol.md):
// a 28-byte header (magic "GPLS", version, type, flags, frame number, capture stamp, count),
// a fixed type-specific prefix, `count` fixed-size records, then a CRC-32 (zlib's) of every byte
// before it. Little-endian. One message per UDP datagram; COBS + 0x00 delimiter on serial.
// Encoders write into the caller's buffer; decoders validate the whole message (magic, version,
// type, count, exact length, CRC) before touching the output. No heap, no exceptions.
// Callers: hal/linux UDP and serial sources and sinks, the host tool (send/listen), tests.
// Cost: O(message bytes). Units: mm, µs.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>

#include "core/fixed_vector.hpp"
#include "core/limits.hpp"
#include "core/status.hpp"
#include "core/types.hpp"

namespace core::protocol {

inline constexpr std::array<std::uint8_t, 4> kMagic = {'G', 'P', 'L', 'S'};
inline constexpr std::uint8_t kVersion = 1;

enum class MessageType : std::uint8_t {
  kPoints = 1,   // input: one capture frame of anonymous/hinted points
  kMarkers = 2,  // output: one labeled, filled marker frame
  kStats = 3,    // output: loop and I/O statistics, every few seconds
  kNames = 4,    // output: the marker names, index = name index of kMarkers records
};

inline constexpr std::size_t kHeaderBytes = 28;
inline constexpr std::size_t kCrcBytes = 4;
inline constexpr std::size_t kPointRecordBytes = 20;
inline constexpr std::size_t kMarkersPrefixBytes = 16;
inline constexpr std::size_t kMarkerRecordBytes = 20;
inline constexpr std::size_t kStatsFieldCount = 22;
inline constexpr std::size_t kStatsRecordBytes = 8;
inline constexpr std::size_t kNameRecordBytes = kMaxNameLength + 1;  // 32, NUL-padded

/// Largest count a v1 receiver accepts per type (kTooLarge above).
inline constexpr std::size_t kMaxPointRecords = kMaxPoints;
inline constexpr std::size_t kMaxMarkerRecords = kMaxMarkers;
inline constexpr std::size_t kMaxNameRecords = kMaxMarkers;

[[nodiscard]] constexpr std::size_t points_message_bytes(std::size_t n) noexcept {
  return kHeaderBytes + n * kPointRecordBytes + kCrcBytes;
}
[[nodiscard]] constexpr std::size_t markers_message_bytes(std::size_t n) noexcept {
  return kHeaderBytes + kMarkersPrefixBytes + n * kMarkerRecordBytes + kCrcBytes;
}
[[nodiscard]] constexpr std::size_t names_message_bytes(std::size_t n) noexcept {
  return kHeaderBytes + n * kNameRecordBytes + kCrcBytes;
}
inline constexpr std::size_t kStatsMessageBytes =
    kHeaderBytes + kStatsFieldCount * kStatsRecordBytes + kCrcBytes;

/// Largest v1 message of any type: a receive buffer of this size always suffices.
inline constexpr std::size_t kMaxMessageBytes =
    std::max({points_message_bytes(kMaxPointRecords), markers_message_bytes(kMaxMarkerRecords),
              names_message_bytes(kMaxNameRecords), kStatsMessageBytes});

struct Header {
  MessageType type = MessageType::kPoints;
  std::uint16_t flags = 0;  // none defined in v1; senders write 0, receivers ignore
  std::uint64_t frame_number = 0;
  std::uint64_t stamp_us = 0;
  std::uint16_t count = 0;
};

/// Loop and I/O statistics (the kStats message). Field order is the wire order.
struct StatsMessage {
  std::uint64_t frame_number = 0;  // header: last frame processed
  std::uint64_t stamp_us = 0;      // header: daemon uptime when the snapshot was taken
  std::uint64_t cycles = 0;
  std::uint64_t frames_in = 0;
  std::uint64_t frames_processed = 0;
  std::uint64_t frames_dropped_backlog = 0;
  std::uint64_t frames_missing = 0;
  std::uint64_t frames_out_of_order = 0;
  std::uint64_t publish_failures = 0;
  std::uint64_t overruns = 0;
  std::uint64_t missed_deadlines = 0;
  std::uint64_t input_lost_events = 0;
  std::uint64_t input_lost = 0;        // 1 while the input is lost
  std::uint64_t wake_late_p99_us = 0;  // upper bound of the p99 bucket
  std::uint64_t wake_late_max_us = 0;
  std::uint64_t process_p99_us = 0;
  std::uint64_t process_max_us = 0;
  std::uint64_t source_frames_ok = 0;
  std::uint64_t source_malformed = 0;
  std::uint64_t source_bad_checksum = 0;
  std::uint64_t source_bad_version = 0;
  std::uint64_t source_rejected_sender = 0;
  std::uint64_t source_ring_overflow = 0;
  std::uint64_t sink_send_failures = 0;
};

struct MarkerName {
  std::array<char, kNameRecordBytes> text{};  // NUL-terminated, NUL-padded
};
using MarkerNames = FixedVector<MarkerName, kMaxNameRecords>;

/// Copies `name` (NUL-terminated) into a MarkerName, truncated to kMaxNameLength bytes.
[[nodiscard]] MarkerName make_marker_name(const char* name) noexcept;

// Encoders: kTooLarge when the frame has more records than the type allows or `cap` is smaller
// than the message; `written` is the message size on success, 0 otherwise.
[[nodiscard]] Status encode_points(const PointFrame& frame, std::uint8_t* buf, std::size_t cap,
                                   std::size_t& written) noexcept;
[[nodiscard]] Status encode_markers(const MarkerFrame& frame, std::uint8_t* buf, std::size_t cap,
                                    std::size_t& written) noexcept;
[[nodiscard]] Status encode_stats(const StatsMessage& stats, std::uint8_t* buf, std::size_t cap,
                                  std::size_t& written) noexcept;
/// `frame_number` of a names message: the number of the first marker frame the names apply to
/// (0 = from the start).
[[nodiscard]] Status encode_names(const MarkerName* names, std::size_t n, std::uint8_t* buf,
                                  std::size_t cap, std::size_t& written) noexcept;

/// Validates a whole message of any type: length >= 32 else kMalformed; magic else kMalformed;
/// version else kBadVersion; type known else kMalformed; count within the type's capacity else
/// kTooLarge; exact length for (type, count) else kMalformed; CRC else kBadChecksum.
[[nodiscard]] Status check_message(const std::uint8_t* data, std::size_t len,
                                   Header& header) noexcept;

// Decoders: check_message, then kMalformed if the type is not the one asked for (or a marker
// record has an unknown state or the header's health is unknown). `out` is only written on kOk.
[[nodiscard]] Status decode_points(const std::uint8_t* data, std::size_t len,
                                   PointFrame& out) noexcept;
/// Marker records are placed at their name index; indices never sent stay kMissing.
[[nodiscard]] Status decode_markers(const std::uint8_t* data, std::size_t len,
                                    MarkerFrame& out) noexcept;
[[nodiscard]] Status decode_stats(const std::uint8_t* data, std::size_t len,
                                  StatsMessage& out) noexcept;
[[nodiscard]] Status decode_names(const std::uint8_t* data, std::size_t len,
                                  MarkerNames& out) noexcept;

}  // namespace core::protocol
