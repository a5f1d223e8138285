// ReaderFrameSource: the common half of the Linux input sources (UDP, serial). A reader thread
// (the subclass's read_loop) validates whole messages with the wire codec and pushes PointFrames
// into a fixed SPSC ring; the loop thread's poll() pops without blocking. Counters are relaxed
// atomics, so counters() may be called from any thread. The thread is started once after
// configure (start) and stopped by stop() or the destructor.
// Callers: UdpFrameSource, SerialFrameSource; the loop (poll) and the stats thread (counters).
// Cost: poll = one ring pop (a PointFrame copy); accept = one decode + one push. No heap after
// start() (the ring and the scratch frame are members).
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <thread>

#include "core/spsc_ring.hpp"
#include "core/status.hpp"
#include "core/types.hpp"
#include "hal/frame_source.hpp"

namespace hal::linux {

class ReaderFrameSource : public FrameSource {
 public:
  /// Ring slots (one stays empty): 31 frames, 155 ms at 200 Hz, before overflow drops frames.
  static constexpr std::size_t kRingSlots = 32;

  ~ReaderFrameSource() override;

  [[nodiscard]] core::Status poll(core::PointFrame& out) noexcept override {
    return ring_.pop(out);
  }
  [[nodiscard]] SourceCounters counters() const noexcept override;

  /// Starts the reader thread (configure phase: creating a thread allocates). kNotReady when the
  /// subclass is not open; kOk if already running.
  [[nodiscard]] core::Status start();
  /// Stops and joins the reader thread (returns within about one poll timeout, 50 ms).
  void stop() noexcept;
  [[nodiscard]] bool running() const noexcept { return thread_.joinable(); }

 protected:
  ReaderFrameSource() = default;

  /// Reader thread body: runs until stop_requested().
  virtual void read_loop() noexcept = 0;
  [[nodiscard]] virtual bool is_open() const noexcept = 0;
  [[nodiscard]] bool stop_requested() const noexcept {
    return stop_.load(std::memory_order_relaxed);
  }
  /// Validates one whole message; a points frame goes into the ring, anything else is counted.
  void accept(const std::uint8_t* msg, std::size_t len) noexcept;
  /// Counts a frame that was bad before it reached the codec (torn, too long, COBS error).
  void count_malformed() noexcept { malformed_.fetch_add(1, std::memory_order_relaxed); }
  void count_rejected_sender() noexcept {
    rejected_sender_.fetch_add(1, std::memory_order_relaxed);
  }

 private:
  core::SpscRing<core::PointFrame, kRingSlots> ring_;
  core::PointFrame scratch_;  // reader thread only
  std::atomic<std::uint64_t> frames_ok_{0};
  std::atomic<std::uint64_t> malformed_{0};
  std::atomic<std::uint64_t> bad_checksum_{0};
  std::atomic<std::uint64_t> bad_version_{0};
  std::atomic<std::uint64_t> rejected_sender_{0};
  std::atomic<std::uint64_t> ring_overflow_{0};
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace hal::linux
