#include "core/protocol/wire.hpp"

#include <bit>

#include "core/protocol/crc32.hpp"

namespace core::protocol {
namespace {

// Explicit little-endian stores and loads: the same bytes on any host.
void put_u16(std::uint8_t* p, std::uint16_t v) noexcept {
  p[0] = static_cast<std::uint8_t>(v & 0xFFU);
  p[1] = static_cast<std::uint8_t>(v >> 8U);
}
void put_u32(std::uint8_t* p, std::uint32_t v) noexcept {
  for (int i = 0; i < 4; ++i) {
    p[i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFFU);
  }
}
void put_u64(std::uint8_t* p, std::uint64_t v) noexcept {
  for (int i = 0; i < 8; ++i) {
    p[i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFFU);
  }
}
void put_f32(std::uint8_t* p, float v) noexcept {
  put_u32(p, std::bit_cast<std::uint32_t>(v));
}

std::uint16_t get_u16(const std::uint8_t* p) noexcept {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8U));
}
std::uint32_t get_u32(const std::uint8_t* p) noexcept {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) {
    v = (v << 8U) | p[i];
  }
  return v;
}
std::uint64_t get_u64(const std::uint8_t* p) noexcept {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) {
    v = (v << 8U) | p[i];
  }
  return v;
}
float get_f32(const std::uint8_t* p) noexcept {
  return std::bit_cast<float>(get_u32(p));
}

void put_header(std::uint8_t* p, MessageType type, std::uint64_t frame_number,
                std::uint64_t stamp_us, std::size_t count) noexcept {
  for (std::size_t i = 0; i < kMagic.size(); ++i) {
    p[i] = kMagic[i];
  }
  p[4] = kVersion;
  p[5] = static_cast<std::uint8_t>(type);
  put_u16(p + 6, 0);  // flags
  put_u64(p + 8, frame_number);
  put_u64(p + 16, stamp_us);
  put_u16(p + 24, static_cast<std::uint16_t>(count));
  put_u16(p + 26, 0);  // reserved
}

void put_crc(std::uint8_t* buf, std::size_t total) noexcept {
  put_u32(buf + total - kCrcBytes, crc32(buf, total - kCrcBytes));
}

// Per type: records allowed, and the message size for a count.
bool type_known(std::uint8_t t) noexcept {
  return t >= 1U && t <= 4U;
}
std::size_t max_count(MessageType t) noexcept {
  switch (t) {
    case MessageType::kPoints:
      return kMaxPointRecords;
    case MessageType::kMarkers:
      return kMaxMarkerRecords;
    case MessageType::kStats:
      return kStatsFieldCount;
    case MessageType::kNames:
      return kMaxNameRecords;
  }
  return 0;
}
std::size_t message_bytes(MessageType t, std::size_t n) noexcept {
  switch (t) {
    case MessageType::kPoints:
      return points_message_bytes(n);
    case MessageType::kMarkers:
      return markers_message_bytes(n);
    case MessageType::kStats:
      return kHeaderBytes + n * kStatsRecordBytes + kCrcBytes;
    case MessageType::kNames:
      return names_message_bytes(n);
  }
  return 0;
}

bool state_known(std::uint8_t s) noexcept {
  return s <= 4U;
}
bool health_known(std::uint8_t h) noexcept {
  return h <= 3U;
}

// The stats fields in wire order.
constexpr std::array<std::uint64_t StatsMessage::*, kStatsFieldCount> kStatsFields = {
    &StatsMessage::cycles,
    &StatsMessage::frames_in,
    &StatsMessage::frames_processed,
    &StatsMessage::frames_dropped_backlog,
    &StatsMessage::frames_missing,
    &StatsMessage::frames_out_of_order,
    &StatsMessage::publish_failures,
    &StatsMessage::overruns,
    &StatsMessage::missed_deadlines,
    &StatsMessage::input_lost_events,
    &StatsMessage::input_lost,
    &StatsMessage::wake_late_p99_us,
    &StatsMessage::wake_late_max_us,
    &StatsMessage::process_p99_us,
    &StatsMessage::process_max_us,
    &StatsMessage::source_frames_ok,
    &StatsMessage::source_malformed,
    &StatsMessage::source_bad_checksum,
    &StatsMessage::source_bad_version,
    &StatsMessage::source_rejected_sender,
    &StatsMessage::source_ring_overflow,
    &StatsMessage::sink_send_failures,
};

}  // namespace

MarkerName make_marker_name(const char* name) noexcept {
  MarkerName m;
  for (std::size_t i = 0; name != nullptr && i < kMaxNameLength && name[i] != '\0'; ++i) {
    m.text[i] = name[i];
  }
  return m;
}

Status encode_points(const PointFrame& frame, std::uint8_t* buf, std::size_t cap,
                     std::size_t& written) noexcept {
  written = 0;
  const std::size_t n = frame.points.size();
  const std::size_t total = points_message_bytes(n);
  if (n > kMaxPointRecords || cap < total) {
    return Status::kTooLarge;
  }
  put_header(buf, MessageType::kPoints, frame.frame_number, frame.stamp_us, n);
  std::uint8_t* r = buf + kHeaderBytes;
  for (const Point& p : frame.points) {
    put_f32(r + 0, p.pos_mm.x());
    put_f32(r + 4, p.pos_mm.y());
    put_f32(r + 8, p.pos_mm.z());
    put_u32(r + 12, p.source_id);
    put_f32(r + 16, p.residual_mm);
    r += kPointRecordBytes;
  }
  put_crc(buf, total);
  written = total;
  return Status::kOk;
}

Status encode_markers(const MarkerFrame& frame, std::uint8_t* buf, std::size_t cap,
                      std::size_t& written) noexcept {
  written = 0;
  const std::size_t n = frame.markers.size();
  const std::size_t total = markers_message_bytes(n);
  if (n > kMaxMarkerRecords || cap < total) {
    return Status::kTooLarge;
  }
  put_header(buf, MessageType::kMarkers, frame.frame_number, frame.stamp_us, n);
  std::uint8_t* q = buf + kHeaderBytes;
  const FrameCounters& c = frame.counters;
  put_u16(q + 0, c.ghosts_rejected);
  put_u16(q + 2, c.unassigned_points);
  put_u16(q + 4, c.new_tracks);
  put_u16(q + 6, c.swaps_repaired);
  put_u16(q + 8, c.relabels);
  put_u16(q + 10, c.points_dropped);
  q[12] = static_cast<std::uint8_t>(frame.health);
  q[13] = 0;
  q[14] = 0;
  q[15] = 0;
  std::uint8_t* r = q + kMarkersPrefixBytes;
  for (std::size_t i = 0; i < n; ++i) {
    const MarkerSample& m = frame.markers[i];
    put_u16(r + 0, static_cast<std::uint16_t>(i));
    r[2] = static_cast<std::uint8_t>(m.state);
    r[3] = 0;
    put_f32(r + 4, m.pos_mm.x());
    put_f32(r + 8, m.pos_mm.y());
    put_f32(r + 12, m.pos_mm.z());
    put_f32(r + 16, m.expected_error_mm);
    r += kMarkerRecordBytes;
  }
  put_crc(buf, total);
  written = total;
  return Status::kOk;
}

Status encode_stats(const StatsMessage& stats, std::uint8_t* buf, std::size_t cap,
                    std::size_t& written) noexcept {
  written = 0;
  if (cap < kStatsMessageBytes) {
    return Status::kTooLarge;
  }
  put_header(buf, MessageType::kStats, stats.frame_number, stats.stamp_us, kStatsFieldCount);
  std::uint8_t* r = buf + kHeaderBytes;
  for (std::uint64_t StatsMessage::*f : kStatsFields) {
    put_u64(r, stats.*f);
    r += kStatsRecordBytes;
  }
  put_crc(buf, kStatsMessageBytes);
  written = kStatsMessageBytes;
  return Status::kOk;
}

Status encode_names(const MarkerName* names, std::size_t n, std::uint8_t* buf, std::size_t cap,
                    std::size_t& written) noexcept {
  written = 0;
  const std::size_t total = names_message_bytes(n);
  if (n > kMaxNameRecords || cap < total) {
    return Status::kTooLarge;
  }
  put_header(buf, MessageType::kNames, 0, 0, n);
  std::uint8_t* r = buf + kHeaderBytes;
  for (std::size_t i = 0; i < n; ++i) {
    // Bytes after the first NUL are written as NUL, and the last byte is always NUL.
    bool ended = false;
    for (std::size_t k = 0; k < kNameRecordBytes; ++k) {
      const char ch = k + 1 < kNameRecordBytes && !ended ? names[i].text[k] : '\0';
      ended = ended || ch == '\0';
      r[k] = static_cast<std::uint8_t>(ch);
    }
    r += kNameRecordBytes;
  }
  put_crc(buf, total);
  written = total;
  return Status::kOk;
}

Status check_message(const std::uint8_t* data, std::size_t len, Header& header) noexcept {
  if (data == nullptr || len < kHeaderBytes + kCrcBytes) {
    return Status::kMalformed;
  }
  for (std::size_t i = 0; i < kMagic.size(); ++i) {
    if (data[i] != kMagic[i]) {
      return Status::kMalformed;
    }
  }
  if (data[4] != kVersion) {
    return Status::kBadVersion;
  }
  if (!type_known(data[5])) {
    return Status::kMalformed;
  }
  const auto type = static_cast<MessageType>(data[5]);
  const std::uint16_t count = get_u16(data + 24);
  if (count > max_count(type)) {
    return Status::kTooLarge;
  }
  if (type == MessageType::kStats && count != kStatsFieldCount) {
    return Status::kMalformed;
  }
  if (len != message_bytes(type, count)) {
    return Status::kMalformed;
  }
  if (get_u32(data + len - kCrcBytes) != crc32(data, len - kCrcBytes)) {
    return Status::kBadChecksum;
  }
  header.type = type;
  header.flags = get_u16(data + 6);
  header.frame_number = get_u64(data + 8);
  header.stamp_us = get_u64(data + 16);
  header.count = count;
  return Status::kOk;
}

Status decode_points(const std::uint8_t* data, std::size_t len, PointFrame& out) noexcept {
  Header h;
  const Status s = check_message(data, len, h);
  if (s != Status::kOk) {
    return s;
  }
  if (h.type != MessageType::kPoints) {
    return Status::kMalformed;
  }
  out.frame_number = h.frame_number;
  out.stamp_us = h.stamp_us;
  (void)out.points.resize(h.count);  // count <= kMaxPoints was checked
  const std::uint8_t* r = data + kHeaderBytes;
  for (Point& p : out.points) {
    p.pos_mm = Vec3f(get_f32(r + 0), get_f32(r + 4), get_f32(r + 8));
    p.source_id = get_u32(r + 12);
    p.residual_mm = get_f32(r + 16);
    r += kPointRecordBytes;
  }
  return Status::kOk;
}

Status decode_markers(const std::uint8_t* data, std::size_t len, MarkerFrame& out) noexcept {
  Header h;
  const Status s = check_message(data, len, h);
  if (s != Status::kOk) {
    return s;
  }
  if (h.type != MessageType::kMarkers) {
    return Status::kMalformed;
  }
  const std::uint8_t* q = data + kHeaderBytes;
  const std::uint8_t* records = q + kMarkersPrefixBytes;
  if (!health_known(q[12])) {
    return Status::kMalformed;
  }
  std::size_t size = 0;
  for (std::size_t i = 0; i < h.count; ++i) {
    const std::uint8_t* r = records + i * kMarkerRecordBytes;
    const std::uint16_t index = get_u16(r);
    if (index >= kMaxMarkerRecords || !state_known(r[2])) {
      return Status::kMalformed;
    }
    size = std::max<std::size_t>(size, std::size_t{index} + 1U);
  }
  out.frame_number = h.frame_number;
  out.stamp_us = h.stamp_us;
  out.counters.ghosts_rejected = get_u16(q + 0);
  out.counters.unassigned_points = get_u16(q + 2);
  out.counters.new_tracks = get_u16(q + 4);
  out.counters.swaps_repaired = get_u16(q + 6);
  out.counters.relabels = get_u16(q + 8);
  out.counters.points_dropped = get_u16(q + 10);
  out.health = static_cast<Health>(q[12]);
  (void)out.markers.resize(size);
  for (MarkerSample& m : out.markers) {
    m = MarkerSample{};
  }
  for (std::size_t i = 0; i < h.count; ++i) {
    const std::uint8_t* r = records + i * kMarkerRecordBytes;
    MarkerSample& m = out.markers[get_u16(r)];
    m.state = static_cast<MarkerState>(r[2]);
    m.pos_mm = Vec3f(get_f32(r + 4), get_f32(r + 8), get_f32(r + 12));
    m.expected_error_mm = get_f32(r + 16);
  }
  return Status::kOk;
}

Status decode_stats(const std::uint8_t* data, std::size_t len, StatsMessage& out) noexcept {
  Header h;
  const Status s = check_message(data, len, h);
  if (s != Status::kOk) {
    return s;
  }
  if (h.type != MessageType::kStats) {
    return Status::kMalformed;
  }
  out.frame_number = h.frame_number;
  out.stamp_us = h.stamp_us;
  const std::uint8_t* r = data + kHeaderBytes;
  for (std::uint64_t StatsMessage::*f : kStatsFields) {
    out.*f = get_u64(r);
    r += kStatsRecordBytes;
  }
  return Status::kOk;
}

Status decode_names(const std::uint8_t* data, std::size_t len, MarkerNames& out) noexcept {
  Header h;
  const Status s = check_message(data, len, h);
  if (s != Status::kOk) {
    return s;
  }
  if (h.type != MessageType::kNames) {
    return Status::kMalformed;
  }
  const std::uint8_t* r = data + kHeaderBytes;
  for (std::size_t i = 0; i < h.count; ++i) {
    if (r[i * kNameRecordBytes + kNameRecordBytes - 1] != 0U) {
      return Status::kMalformed;  // not NUL-terminated
    }
  }
  (void)out.resize(h.count);
  for (MarkerName& n : out) {
    for (std::size_t k = 0; k < kNameRecordBytes; ++k) {
      n.text[k] = static_cast<char>(r[k]);
    }
    r += kNameRecordBytes;
  }
  return Status::kOk;
}

}  // namespace core::protocol
