// The firmware loop on the real Linux HAL objects on loopback 127.0.0.1: a sender thread streams
// points frames and a flood of bad datagrams (10 per good frame: random bytes, bad CRC, bad
// version); the loop runs 10000 cycles with the allocation harness armed (all threads count).
// Expected: zero allocations after arm, every good frame accepted, every bad one counted by
// reason, the fault LED lit by the bad input, every processed frame published.
#include <time.h>

#include <atomic>
#include <catch2/catch.hpp>
#include <thread>

#include "alloc_counter.hpp"
#include "firmware/loop.hpp"
#include "firmware/source_id_processor.hpp"
#include "firmware/stats_report.hpp"
#include "hal/linux/gpiod_status_output.hpp"
#include "hal/linux/monotonic_clock.hpp"
#include "hal/linux/sd_notify_watchdog.hpp"
#include "hal/linux/udp_frame_sink.hpp"
#include "hal/linux/udp_frame_source.hpp"
#include "io_helpers.hpp"

using core::Status;

namespace {

// Allocation-free random numbers for the flood.
struct XorShift {
  std::uint64_t s = 0x9E3779B97F4A7C15ULL;
  std::uint64_t next() {
    s ^= s << 13U;
    s ^= s >> 7U;
    s ^= s << 17U;
    return s;
  }
};

void sleep_abs(std::uint64_t& next_ns, std::uint64_t period_ns) {
  next_ns += period_ns;
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(next_ns / 1'000'000'000ULL);
  ts.tv_nsec = static_cast<long>(next_ns % 1'000'000'000ULL);
  clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
}

std::uint64_t mono_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000ULL +
         static_cast<std::uint64_t>(ts.tv_nsec);
}

}  // namespace

TEST_CASE("loop on the Linux HAL: 10000 cycles under a malformed flood, no allocation") {
  unsetenv("NOTIFY_SOCKET");
  io_test::UdpPeer tx;    // the camera system
  io_test::UdpPeer rx;    // the consumer of the box's output
  io_test::UdpPeer junk;  // the flood comes from the allowed address too (same host)
  REQUIRE(tx.fd >= 0);
  REQUIRE(rx.fd >= 0);

  static hal::linux::MonotonicClock clock;
  static hal::linux::UdpFrameSource source;
  static hal::linux::UdpFrameSink sink;
  static hal::linux::GpiodStatusOutput leds;  // no lines: show() is a no-op
  static hal::linux::SdNotifyWatchdog watchdog(clock);
  static firmware::SourceIdProcessor processor;
  static firmware::StatsPublisher publisher;
  std::string err;
  hal::linux::UdpSourceConfig in;
  in.bind_address = "127.0.0.1";
  in.allow = {"127.0.0.1"};
  in.receive_buffer_bytes = 4 << 20;
  REQUIRE(source.open(in, err) == Status::kOk);
  hal::linux::UdpSinkConfig out;
  out.host = "127.0.0.1";
  out.port = rx.port;
  REQUIRE(sink.open(out, err) == Status::kOk);
  REQUIRE(leds.open({}, err) == Status::kOk);
  REQUIRE(processor.configure(8) == Status::kOk);
  firmware::LoopConfig lc;
  lc.period_us = 250;  // 4 kHz: 10000 cycles in 2.5 s
  lc.max_frames_per_cycle = 8;
  lc.input_timeout_us = 1'000'000;
  lc.budget_process_us = 200;
  static firmware::Loop loop(clock, source, sink, leds, watchdog, processor, lc);
  loop.set_observer(&publisher);
  REQUIRE(source.start() == Status::kOk);

  const std::uint16_t port = source.local_port();
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> good_sent{0};
  std::atomic<std::uint64_t> random_sent{0};
  std::atomic<std::uint64_t> crc_sent{0};
  std::atomic<std::uint64_t> version_sent{0};
  std::atomic<std::uint64_t> received{0};
  // Everything the threads need is built before arm.
  std::thread sender([&] {
    core::PointFrame f = io_test::make_frame(0, 8);
    std::array<std::uint8_t, core::protocol::kMaxMessageBytes> buf{};
    std::array<std::uint8_t, 300> noise{};
    XorShift rng;
    std::uint64_t next = mono_ns();
    for (std::uint64_t n = 1; !stop.load(); ++n) {
      f.frame_number = n;
      f.stamp_us = n * 1000U;
      std::size_t len = 0;
      (void)core::protocol::encode_points(f, buf.data(), buf.size(), len);
      if (tx.send_to(buf.data(), len, port)) {
        good_sent.fetch_add(1);
      }
      for (int k = 0; k < 10; ++k) {  // 10x the frame rate
        if (k < 6) {
          const std::size_t m = 1 + rng.next() % noise.size();
          for (std::size_t i = 0; i < m; ++i) {
            noise[i] = static_cast<std::uint8_t>(rng.next());
          }
          noise[0] = 0x00;  // never the magic
          if (junk.send_to(noise.data(), m, port)) {
            random_sent.fetch_add(1);
          }
        } else if (k < 8) {
          buf[40] ^= 0xFF;
          if (junk.send_to(buf.data(), len, port)) {
            crc_sent.fetch_add(1);
          }
          buf[40] ^= 0xFF;
        } else {
          buf[4] = 9;
          if (junk.send_to(buf.data(), len, port)) {
            version_sent.fetch_add(1);
          }
          buf[4] = core::protocol::kVersion;
        }
      }
      sleep_abs(next, 1'000'000);  // 1 kHz frames
    }
  });
  std::thread receiver([&] {
    std::array<std::uint8_t, core::protocol::kMaxMessageBytes> b{};
    pollfd p{rx.fd, POLLIN, 0};
    while (!stop.load()) {
      if (::poll(&p, 1, 20) > 0) {
        while (::recv(rx.fd, b.data(), b.size(), MSG_DONTWAIT) > 0) {
          received.fetch_add(1);
        }
      }
    }
  });
  io_test::wait_for([&] { return source.counters().frames_ok > 5; });

  alloc_counter::arm();
  loop.run(10000);
  const std::uint64_t allocations = alloc_counter::disarm();

  const firmware::LoopStats& s = loop.stats();
  const bool fault_lit = loop.levels().fault;
  stop.store(true);
  sender.join();
  // Let the reader and the output consumer settle, then compare counts exactly.
  const std::uint64_t bad_sent = random_sent + crc_sent + version_sent;
  io_test::wait_for([&] {
    const auto c = source.counters();
    return c.frames_ok + c.ring_overflow == good_sent &&
           c.malformed + c.bad_checksum + c.bad_version == bad_sent;
  });
  io_test::wait_for([&] { return received.load() == sink.sent(); }, 2000);
  stop.store(true);
  receiver.join();
  source.stop();

  CHECK(allocations == 0);
  CHECK(s.cycles == 10000);
  const auto c = source.counters();
  INFO("good " << good_sent << " random " << random_sent << " crc " << crc_sent << " version "
               << version_sent << " | ok " << c.frames_ok << " malformed " << c.malformed << " crc "
               << c.bad_checksum << " version " << c.bad_version << " overflow " << c.ring_overflow
               << " | missed deadlines " << s.missed_deadlines
               << " late p99<=" << s.wake_late_us.quantile_upper_bound(0.99) << "us");
  CHECK(c.frames_ok + c.ring_overflow == good_sent);
  CHECK(c.malformed == random_sent);
  CHECK(c.bad_checksum == crc_sent);
  CHECK(c.bad_version == version_sent);
  CHECK(c.rejected_sender == 0);
  CHECK(s.frames_processed > 1000);
  CHECK(s.frames_processed + s.frames_dropped_backlog + s.frames_out_of_order == s.frames_in);
  CHECK(sink.sent() == s.frames_processed);
  CHECK(sink.send_failures() == 0);
  CHECK(received.load() == sink.sent());
  CHECK(fault_lit);  // bad input was seen within fault_hold_us
  firmware::StatsSnapshot snap;
  REQUIRE(publisher.load(snap));
  CHECK(snap.loop.cycles == 10000);
  WARN("io loop: missed deadlines "
       << s.missed_deadlines << " of 10000 cycles at 4 kHz, wake-up "
       << "lateness p99 <= " << s.wake_late_us.quantile_upper_bound(0.99) << " us, max "
       << s.wake_late_us.max() << " us");
}
