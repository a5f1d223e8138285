// UDP source and sink on loopback (127.0.0.1, plus 127.0.0.2 as a second local sender):
// frames in, allowlist by address and port, malformed/CRC/version counting, oversize
// datagrams, multicast join on loopback (skipped with a message if the kernel refuses), and the
// sink's marker/stats/names messages.
#include <catch2/catch.hpp>
#include <random>

#include "hal/linux/udp_frame_sink.hpp"
#include "hal/linux/udp_frame_source.hpp"
#include "io_helpers.hpp"

using core::Status;
using io_test::UdpPeer;

namespace {

hal::linux::UdpSourceConfig loopback(std::vector<std::string> allow) {
  hal::linux::UdpSourceConfig c;
  c.bind_address = "127.0.0.1";
  c.port = 0;
  c.allow = std::move(allow);
  c.receive_buffer_bytes = 4 << 20;
  return c;
}

std::vector<core::PointFrame> drain(hal::linux::UdpFrameSource& s, std::size_t want) {
  std::vector<core::PointFrame> got;
  io_test::wait_for([&] {
    core::PointFrame f;
    while (s.poll(f) == Status::kOk) {
      got.push_back(f);
    }
    return got.size() >= want;
  });
  return got;
}

}  // namespace

TEST_CASE("udp source delivers whole frames from the allowed sender in order") {
  UdpPeer sender;
  REQUIRE(sender.fd >= 0);
  hal::linux::UdpFrameSource src;
  std::string err;
  REQUIRE(src.open(loopback({"127.0.0.1:" + std::to_string(sender.port)}), err) == Status::kOk);
  REQUIRE(src.start() == Status::kOk);
  for (std::uint64_t n = 1; n <= 20; ++n) {
    const auto b = io_test::encode(io_test::make_frame(n, n % 7));
    REQUIRE(sender.send_to(b.data(), b.size(), src.local_port()));
  }
  const auto got = drain(src, 20);
  REQUIRE(got.size() == 20);
  for (std::size_t i = 0; i < got.size(); ++i) {
    CHECK(got[i].frame_number == i + 1);
    CHECK(got[i].points.size() == (i + 1) % 7);
  }
  CHECK(got[5].points[2].pos_mm == core::Vec3f(6.0F, 2.0F, 1000.0F));
  CHECK(src.counters().frames_ok == 20);
  CHECK(src.counters().malformed == 0);
  core::PointFrame none;
  CHECK(src.poll(none) == Status::kNoData);  // never blocks
}

TEST_CASE("udp allowlist rejects other ports and other addresses") {
  UdpPeer good;
  UdpPeer other_port;
  UdpPeer other_addr("127.0.0.2");
  REQUIRE(good.fd >= 0);
  REQUIRE(other_port.fd >= 0);
  if (other_addr.fd < 0) {
    WARN("cannot bind 127.0.0.2 here; the address part of the allowlist is not exercised");
  }
  hal::linux::UdpFrameSource src;
  std::string err;
  REQUIRE(src.open(loopback({"127.0.0.1:" + std::to_string(good.port)}), err) == Status::kOk);
  REQUIRE(src.start() == Status::kOk);
  const auto b = io_test::encode(io_test::make_frame(1, 3));
  std::uint64_t rejected = 0;
  for (int i = 0; i < 5; ++i) {
    REQUIRE(other_port.send_to(b.data(), b.size(), src.local_port()));
    ++rejected;
    if (other_addr.fd >= 0) {
      REQUIRE(other_addr.send_to(b.data(), b.size(), src.local_port()));
      ++rejected;
    }
  }
  REQUIRE(good.send_to(b.data(), b.size(), src.local_port()));
  const auto got = drain(src, 1);
  CHECK(got.size() == 1);
  REQUIRE(io_test::wait_for([&] { return src.counters().rejected_sender == rejected; }));
  CHECK(src.counters().frames_ok == 1);

  // An address-only entry accepts any port of that address, and only that address.
  if (other_addr.fd >= 0) {
    hal::linux::UdpFrameSource by_addr;
    REQUIRE(by_addr.open(loopback({"127.0.0.2"}), err) == Status::kOk);
    REQUIRE(by_addr.start() == Status::kOk);
    REQUIRE(other_addr.send_to(b.data(), b.size(), by_addr.local_port()));
    REQUIRE(good.send_to(b.data(), b.size(), by_addr.local_port()));
    CHECK(drain(by_addr, 1).size() == 1);
    REQUIRE(io_test::wait_for([&] { return by_addr.counters().rejected_sender == 1; }));
  }
  // An empty allowlist without allow_any accepts nobody; allow_any accepts everybody.
  hal::linux::UdpFrameSource nobody;
  REQUIRE(nobody.open(loopback({}), err) == Status::kOk);
  REQUIRE(nobody.start() == Status::kOk);
  REQUIRE(good.send_to(b.data(), b.size(), nobody.local_port()));
  REQUIRE(io_test::wait_for([&] { return nobody.counters().rejected_sender == 1; }));
  auto any_cfg = loopback({});
  any_cfg.allow_any = true;
  hal::linux::UdpFrameSource anybody;
  REQUIRE(anybody.open(any_cfg, err) == Status::kOk);
  REQUIRE(anybody.start() == Status::kOk);
  REQUIRE(other_port.send_to(b.data(), b.size(), anybody.local_port()));
  CHECK(drain(anybody, 1).size() == 1);
}

TEST_CASE("udp source counts bad datagrams by reason and keeps the good ones") {
  UdpPeer sender;
  hal::linux::UdpFrameSource src;
  std::string err;
  REQUIRE(src.open(loopback({"127.0.0.1"}), err) == Status::kOk);
  REQUIRE(src.start() == Status::kOk);
  io_test::Consumer consumer(src);
  std::mt19937 rng(5);
  std::uint64_t want_malformed = 0;
  std::uint64_t want_crc = 0;
  std::uint64_t want_version = 0;
  std::uint64_t want_ok = 0;
  for (int i = 0; i < 300; ++i) {
    auto b = io_test::encode(io_test::make_frame(static_cast<std::uint64_t>(i + 1), 4));
    switch (i % 6) {
      case 0:
        ++want_ok;
        break;
      case 1:
        b[b.size() - 1] ^= 0x01;  // CRC
        ++want_crc;
        break;
      case 2:
        b[4] = 7;  // version
        ++want_version;
        break;
      case 3:
        b.resize(b.size() - 3);  // truncated
        ++want_malformed;
        break;
      case 4:
        b.assign(1 + rng() % 100, 0);
        for (auto& x : b) {
          x = static_cast<std::uint8_t>(rng());
        }
        b[0] = 'X';  // random bytes that cannot carry the magic
        ++want_malformed;
        break;
      case 5:
        b.assign(core::protocol::kMaxMessageBytes + 100, 0x47);  // oversize
        ++want_malformed;
        break;
    }
    REQUIRE(sender.send_to(b.data(), b.size(), src.local_port()));
    if (i % 6 == 5) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));  // ~1 kHz of good frames
    }
  }
  REQUIRE(io_test::wait_for([&] {
    const auto c = src.counters();
    return c.malformed + c.bad_checksum + c.bad_version + c.frames_ok + c.ring_overflow == 300;
  }));
  const auto got = consumer.wait(src.counters().frames_ok);
  // On a loaded machine the consumer may be starved long enough for the ring to fill: such
  // frames are counted as ring_overflow, never lost silently.
  CHECK(got.size() + src.counters().ring_overflow == want_ok);
  const auto c = src.counters();
  CHECK(c.frames_ok == got.size());
  CHECK(c.malformed == want_malformed);
  CHECK(c.bad_checksum == want_crc);
  CHECK(c.bad_version == want_version);
  if (c.ring_overflow != 0) {
    WARN("consumer starved on this machine: " << c.ring_overflow << " frames hit a full ring");
  }
}

TEST_CASE("udp sink sends marker, stats and names messages that decode") {
  UdpPeer rx;
  hal::linux::UdpSinkConfig cfg;
  cfg.host = "127.0.0.1";
  cfg.port = rx.port;
  hal::linux::UdpFrameSink sink;
  std::string err;
  REQUIRE(sink.open(cfg, err) == Status::kOk);
  core::MarkerFrame f;
  f.frame_number = 9;
  f.health = core::Health::kAllMeasured;
  core::MarkerSample s;
  s.state = core::MarkerState::kMeasured;
  s.pos_mm = core::Vec3f(1, 2, 3);
  (void)f.markers.push_back(s);
  REQUIRE(sink.publish(f) == Status::kOk);
  auto b = rx.recv();
  core::MarkerFrame g;
  REQUIRE(core::protocol::decode_markers(b.data(), b.size(), g) == Status::kOk);
  CHECK(g.frame_number == 9);
  CHECK(g.markers[0].pos_mm == s.pos_mm);

  core::protocol::StatsMessage st;
  st.cycles = 1234;
  REQUIRE(sink.publish_stats(st) == Status::kOk);
  b = rx.recv();
  core::protocol::StatsMessage st2;
  REQUIRE(core::protocol::decode_stats(b.data(), b.size(), st2) == Status::kOk);
  CHECK(st2.cycles == 1234);

  const core::protocol::MarkerName names[] = {core::protocol::make_marker_name("HEAD")};
  REQUIRE(sink.publish_names(names, 1) == Status::kOk);
  b = rx.recv();
  core::protocol::MarkerNames n;
  REQUIRE(core::protocol::decode_names(b.data(), b.size(), n) == Status::kOk);
  CHECK(std::string(n[0].text.data()) == "HEAD");
  CHECK(sink.sent() == 3);
  CHECK(sink.send_failures() == 0);

  hal::linux::UdpFrameSink bad;
  cfg.port = 0;
  CHECK(bad.open(cfg, err) == Status::kInvalidArgument);
  CHECK(err.find("udp.port") != std::string::npos);
  CHECK(bad.publish(f) != Status::kOk);  // not open: counted, never blocks
  CHECK(bad.send_failures() == 1);
}

TEST_CASE("udp multicast on loopback: join, TTL 0, IP_MULTICAST_IF 127.0.0.1") {
  const char* group = "239.255.42.117";
  // Find a free port by binding an ephemeral unicast socket first.
  std::uint16_t port = 0;
  {
    UdpPeer probe;
    port = probe.port;
  }
  hal::linux::UdpSourceConfig cfg;
  cfg.bind_address = "0.0.0.0";
  cfg.port = port;
  cfg.multicast_group = group;
  cfg.multicast_interface = "127.0.0.1";
  cfg.allow = {"127.0.0.1"};
  hal::linux::UdpFrameSource src;
  std::string err;
  if (src.open(cfg, err) != Status::kOk) {
    WARN("multicast join refused by this kernel/sandbox, test skipped: " << err);
    return;
  }
  REQUIRE(src.start() == Status::kOk);
  hal::linux::UdpSinkConfig out;
  out.host = group;
  out.port = port;
  out.bind_address = "127.0.0.1";
  out.multicast_ttl = 0;
  out.multicast_interface = "127.0.0.1";
  hal::linux::UdpFrameSink sink;
  if (sink.open(out, err) != Status::kOk) {
    WARN("multicast sender options refused here, test skipped: " << err);
    return;
  }
  // The sink sends markers; a points frame needs a raw sender with the same options.
  UdpPeer tx("127.0.0.1");
  const unsigned char ttl = 0;
  setsockopt(tx.fd, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl);
  in_addr ifa{};
  inet_pton(AF_INET, "127.0.0.1", &ifa);
  setsockopt(tx.fd, IPPROTO_IP, IP_MULTICAST_IF, &ifa, sizeof ifa);
  const auto b = io_test::encode(io_test::make_frame(77, 2));
  if (!tx.send_to(b.data(), b.size(), port, group)) {
    WARN("multicast send refused here (no route for 239/8 via lo?), test skipped");
    return;
  }
  const auto got = drain(src, 1);
  if (got.empty()) {
    WARN("multicast: join accepted but nothing delivered on loopback here, test skipped");
    return;
  }
  CHECK(got[0].frame_number == 77);
  core::MarkerFrame m;
  (void)m.markers.resize(1);
  CHECK(sink.publish(m) == Status::kOk);
  // The source rejects it as a markers message (not points): counted malformed, not lost
  // silently.
  CHECK(io_test::wait_for([&] { return src.counters().malformed == 1; }, 2000));
}

TEST_CASE("udp source open errors name the field") {
  hal::linux::UdpFrameSource src;
  std::string err;
  auto cfg = loopback({"not-an-address"});
  CHECK(src.open(cfg, err) == Status::kInvalidArgument);
  CHECK(err.find("udp.allow") != std::string::npos);
  cfg = loopback({});
  cfg.multicast_group = "10.0.0.1";
  CHECK(src.open(cfg, err) == Status::kInvalidArgument);
  CHECK(err.find("multicast_group") != std::string::npos);
  CHECK(src.start() == Status::kNotReady);
}
