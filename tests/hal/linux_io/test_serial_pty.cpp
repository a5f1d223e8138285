// Serial source over a pseudo-terminal pair (posix_openpt): frames delivered byte by byte and in
// bursts, garbage between frames, corrupted CRC, torn frames. Nothing good is lost; everything
// bad is counted. Also the baud-rate mapping.
#include <fcntl.h>
#include <stdlib.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <memory>
#include <random>

#include "core/protocol/cobs.hpp"
#include "hal/linux/serial_frame_source.hpp"
#include "io_helpers.hpp"

using core::Status;

namespace {

struct Pty {
  int master = -1;
  std::string slave;
  Pty() {
    master = posix_openpt(O_RDWR | O_NOCTTY);
    if (master < 0 || grantpt(master) != 0 || unlockpt(master) != 0) {
      return;
    }
    const char* name = ptsname(master);
    slave = name != nullptr ? name : "";
  }
  ~Pty() {
    if (master >= 0) {
      ::close(master);
    }
  }
  void write_all(const std::vector<std::uint8_t>& b, bool byte_by_byte = false) const {
    std::size_t off = 0;
    while (off < b.size()) {
      const std::size_t n = byte_by_byte ? 1 : b.size() - off;
      const ssize_t w = ::write(master, b.data() + off, n);
      REQUIRE(w > 0);
      off += static_cast<std::size_t>(w);
    }
  }
};

std::vector<std::uint8_t> serial_frame(const std::vector<std::uint8_t>& msg, bool lead = true) {
  std::vector<std::uint8_t> out(core::protocol::cobs_max_encoded_bytes(msg.size()) + 2);
  std::size_t n = 0;
  REQUIRE(core::protocol::cobs_encode(msg.data(), msg.size(), out.data() + 1, out.size() - 2, n) ==
          Status::kOk);
  out[0] = 0;
  out[n + 1] = 0;
  out.resize(n + 2);
  if (!lead) {
    out.erase(out.begin());
  }
  return out;
}

struct Rig {
  Pty pty;
  hal::linux::SerialFrameSource src;
  bool ok = false;
  Rig() {
    if (pty.master < 0 || pty.slave.empty()) {
      WARN("posix_openpt is not available here; serial tests skipped");
      return;
    }
    hal::linux::SerialSourceConfig cfg;
    cfg.device = pty.slave;
    cfg.baud = 921600;
    std::string err;
    REQUIRE(src.open(cfg, err) == Status::kOk);
    REQUIRE(src.start() == Status::kOk);
    ok = true;
  }
  std::vector<core::PointFrame> drain(std::size_t want) {
    if (!consumer) {
      consumer = std::make_unique<io_test::Consumer>(src);
    }
    return consumer->wait(want);
  }
  /// Starts polling before the writer runs, as the loop does.
  void consume() { consumer = std::make_unique<io_test::Consumer>(src); }
  std::unique_ptr<io_test::Consumer> consumer;
};

}  // namespace

TEST_CASE("serial: frames written byte by byte arrive whole and in order") {
  Rig rig;
  if (!rig.ok) {
    return;
  }
  rig.consume();
  for (std::uint64_t n = 1; n <= 30; ++n) {
    rig.pty.write_all(serial_frame(io_test::encode(io_test::make_frame(n, 3))), true);
  }
  const auto got = rig.drain(30);
  REQUIRE(got.size() == 30);
  for (std::size_t i = 0; i < got.size(); ++i) {
    CHECK(got[i].frame_number == i + 1);
  }
  CHECK(got[29].points[2].pos_mm == core::Vec3f(30.0F, 2.0F, 1000.0F));
  const auto c = rig.src.counters();
  CHECK(c.frames_ok == 30);
  CHECK(c.malformed == 0);  // leading delimiters are idle, not errors
}

TEST_CASE("serial: a burst of frames (one write) and full-size frames") {
  Rig rig;
  if (!rig.ok) {
    return;
  }
  std::vector<std::uint8_t> burst;
  for (std::uint64_t n = 1; n <= 20; ++n) {
    const auto f = serial_frame(io_test::encode(io_test::make_frame(n, n == 20 ? 256 : 10)),
                                n == 1);  // only the first has a leading delimiter
    burst.insert(burst.end(), f.begin(), f.end());
  }
  rig.consume();
  std::thread writer([&] { rig.pty.write_all(burst); });
  const auto got = rig.drain(20);
  writer.join();
  REQUIRE(got.size() == 20);
  CHECK(got[19].points.size() == 256);
  CHECK(rig.src.counters().malformed == 0);
}

TEST_CASE("serial: garbage, bad CRC and torn frames are counted; good frames survive") {
  Rig rig;
  if (!rig.ok) {
    return;
  }
  std::mt19937 rng(9);
  std::vector<std::uint8_t> stream;
  std::uint64_t good = 0;
  std::uint64_t bad_crc = 0;
  std::uint64_t malformed = 0;
  auto append = [&](const std::vector<std::uint8_t>& b) {
    stream.insert(stream.end(), b.begin(), b.end());
  };
  for (std::uint64_t n = 1; n <= 60; ++n) {
    auto msg = io_test::encode(io_test::make_frame(n, 5));
    switch (n % 4) {
      case 0: {  // garbage run (no zeros), then its delimiter
        std::vector<std::uint8_t> g(1 + rng() % 300);
        for (auto& x : g) {
          x = static_cast<std::uint8_t>(1 + rng() % 255);
        }
        g.push_back(0);
        append(g);
        ++malformed;
        break;
      }
      case 1: {  // corrupted payload byte, valid COBS
        auto bad = msg;
        bad[30] ^= 0x40;
        append(serial_frame(bad));
        ++bad_crc;
        break;
      }
      case 2: {  // torn: the first half of a frame, no delimiter; the next frame's leading 0x00
        auto torn = serial_frame(msg);
        torn.resize(torn.size() / 2);
        append(torn);
        ++malformed;
        break;
      }
      default:
        break;
    }
    append(serial_frame(msg));
    ++good;
  }
  // Deliver in random-sized chunks (bursts of up to ~5 frames).
  rig.consume();
  std::thread writer([&] {
    std::size_t off = 0;
    std::mt19937 r2(1);
    while (off < stream.size()) {
      const std::size_t n = std::min<std::size_t>(1 + r2() % 700, stream.size() - off);
      rig.pty.write_all(std::vector<std::uint8_t>(stream.begin() + static_cast<long>(off),
                                                  stream.begin() + static_cast<long>(off + n)));
      off += n;
      // Paced like a line (700 bytes take ~7.6 ms at 921600 baud) so the ring never overflows.
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  });
  const auto got = rig.drain(good);
  writer.join();
  INFO("ok " << rig.src.counters().frames_ok << " malformed " << rig.src.counters().malformed
             << " crc " << rig.src.counters().bad_checksum << " overflow "
             << rig.src.counters().ring_overflow);
  REQUIRE(got.size() == good);
  for (std::size_t i = 0; i < got.size(); ++i) {
    CHECK(got[i].frame_number == i + 1);
  }
  REQUIRE(io_test::wait_for([&] {
    const auto c = rig.src.counters();
    return c.malformed + c.bad_checksum >= malformed + bad_crc;
  }));
  const auto c = rig.src.counters();
  CHECK(c.frames_ok == good);
  CHECK(c.bad_checksum == bad_crc);
  CHECK(c.malformed == malformed);
  CHECK(c.ring_overflow == 0);
}

TEST_CASE("serial: baud rates map to termios constants; unsupported rates are named") {
  unsigned int s = 0;
  CHECK(hal::linux::baud_to_speed(115200, s));
  CHECK(hal::linux::baud_to_speed(921600, s));
#ifdef B1000000
  CHECK(hal::linux::baud_to_speed(1000000, s));
  CHECK(hal::linux::baud_to_speed(2000000, s));
#endif
  CHECK_FALSE(hal::linux::baud_to_speed(123456, s));
  CHECK(hal::linux::supported_bauds().find("921600") != std::string::npos);
  Pty pty;
  if (pty.master < 0) {
    return;
  }
  hal::linux::SerialFrameSource src;
  std::string err;
  CHECK(src.open({pty.slave, 123456}, err) == Status::kInvalidArgument);
  CHECK(err.find("123456") != std::string::npos);
  CHECK(err.find("serial.baud") != std::string::npos);
  CHECK(src.open({"/dev/no-such-tty", 115200}, err) == Status::kIoError);
  CHECK(err.find("/dev/no-such-tty") != std::string::npos);
}
