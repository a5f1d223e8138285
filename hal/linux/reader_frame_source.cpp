#include "hal/linux/reader_frame_source.hpp"

#include "core/protocol/wire.hpp"

namespace hal::linux {

ReaderFrameSource::~ReaderFrameSource() {
  stop();
}

SourceCounters ReaderFrameSource::counters() const noexcept {
  SourceCounters c;
  c.frames_ok = frames_ok_.load(std::memory_order_relaxed);
  c.malformed = malformed_.load(std::memory_order_relaxed);
  c.bad_checksum = bad_checksum_.load(std::memory_order_relaxed);
  c.bad_version = bad_version_.load(std::memory_order_relaxed);
  c.rejected_sender = rejected_sender_.load(std::memory_order_relaxed);
  c.ring_overflow = ring_overflow_.load(std::memory_order_relaxed);
  return c;
}

core::Status ReaderFrameSource::start() {
  if (!is_open()) {
    return core::Status::kNotReady;
  }
  if (thread_.joinable()) {
    return core::Status::kOk;
  }
  stop_.store(false, std::memory_order_relaxed);
  thread_ = std::thread([this] { read_loop(); });
  return core::Status::kOk;
}

void ReaderFrameSource::stop() noexcept {
  stop_.store(true, std::memory_order_relaxed);
  if (thread_.joinable()) {
    thread_.join();
  }
}

void ReaderFrameSource::accept(const std::uint8_t* msg, std::size_t len) noexcept {
  switch (core::protocol::decode_points(msg, len, scratch_)) {
    case core::Status::kOk:
      if (ring_.push(scratch_) == core::Status::kOk) {
        frames_ok_.fetch_add(1, std::memory_order_relaxed);
      } else {
        ring_overflow_.fetch_add(1, std::memory_order_relaxed);
      }
      return;
    case core::Status::kBadChecksum:
      bad_checksum_.fetch_add(1, std::memory_order_relaxed);
      return;
    case core::Status::kBadVersion:
      bad_version_.fetch_add(1, std::memory_order_relaxed);
      return;
    default:  // kMalformed, kTooLarge, or a valid message of another type
      malformed_.fetch_add(1, std::memory_order_relaxed);
      return;
  }
}

}  // namespace hal::linux
