// Config validation: a valid file parses to the expected values; every field's error message
// names the file and the field; unknown keys are errors.
#include <catch2/catch.hpp>
#include <string>

#include "firmware/config.hpp"

namespace {

const std::string kRoot =
    "rate_hz = 200\nlag_frames = 2\nmax_frames_per_cycle = 4\ninput_timeout_ms = 300\n"
    "stats_interval_s = 2.5\nmarkers = 3\nnames = [\"A\", \"B\", \"C\"]\n";
const std::string kUdpIn =
    "[input.udp]\nbind = \"0.0.0.0\"\nport = 45454\nallow = [\"127.0.0.1:5000\", \"10.0.0.2\"]\n";
const std::string kUdpOut = "[output.udp]\nhost = \"127.0.0.1\"\nport = 45455\n";
const std::string kGpio =
    "[gpio]\nchip = \"pinctrl-bcm2711\"\n[gpio.heartbeat]\noffset = 17\n[gpio.tracking]\n"
    "offset = 27\nactive_low = true\n[gpio.fault]\noffset = 22\n[gpio.frame_pulse]\n"
    "offset = 23\nenabled = false\n";
const std::string kRt = "[realtime]\nmlock = true\npriority = 80\ncpu = 3\n";

std::string valid() {
  return kRoot + kUdpIn + kUdpOut + kGpio + kRt;
}

/// Replaces the first occurrence of `from` in the valid config (which must contain it).
std::string with(const std::string& from, const std::string& to) {
  std::string s = valid();
  const std::size_t at = s.find(from);
  REQUIRE(at != std::string::npos);
  s.replace(at, from.size(), to);
  return s;
}

/// The config must be rejected with an error line starting "test.toml: <field>:" and holding
/// `detail`.
void rejects(const std::string& text, const std::string& field, const std::string& detail = "") {
  const firmware::ConfigResult r = firmware::parse_config(text, "test.toml");
  INFO("config:\n" << text);
  REQUIRE_FALSE(r.ok());
  bool found = false;
  for (const std::string& e : r.errors) {
    found = found ||
            (e.rfind("test.toml: " + field + ":", 0) == 0 && e.find(detail) != std::string::npos);
  }
  INFO("want field '" << field << "' with '" << detail << "'; errors:");
  for (const std::string& e : r.errors) {
    INFO(e);
  }
  CHECK(found);
}

}  // namespace

TEST_CASE("a valid config parses to its values") {
  const firmware::ConfigResult r = firmware::parse_config(valid(), "test.toml");
  for (const std::string& e : r.errors) {
    INFO(e);
  }
  REQUIRE(r.ok());
  const firmware::DaemonConfig& c = r.config;
  CHECK(c.rate_hz == 200.0);
  CHECK(c.lag_frames == 2);
  CHECK(c.scratch_step_work == 100000);  // the default: a bounded share per cycle
  CHECK(c.input_timeout_ms == 300);
  CHECK(c.stats_interval_s == 2.5);
  CHECK(c.markers == 3);
  CHECK(c.names.size() == 3);
  CHECK(c.input == firmware::InputKind::kUdp);
  CHECK(c.udp_in.port == 45454);
  CHECK(c.udp_in.allow.size() == 2);
  CHECK_FALSE(c.udp_in.allow_any);
  CHECK(c.udp_out.port == 45455);
  CHECK(c.gpio.tracking.active_low);
  CHECK(c.gpio.heartbeat.enabled);
  CHECK_FALSE(c.gpio.frame_pulse.enabled);
  CHECK(c.gpio.fault.offset == 22);
  CHECK(c.realtime.priority == 80);
  CHECK(c.realtime.cpu == 3);

  const std::string serial =
      kRoot + "[input.serial]\ndevice = \"/dev/ttyAMA0\"\nbaud = 921600\n" + kUdpOut;
  const firmware::ConfigResult s = firmware::parse_config(serial, "test.toml");
  REQUIRE(s.ok());
  CHECK(s.config.input == firmware::InputKind::kSerial);
  CHECK(s.config.serial_in.baud == 921600);
  CHECK(s.config.gpio.chip.empty());  // no [gpio]: no LEDs
}

TEST_CASE("the port error reads exactly as documented") {
  const firmware::ConfigResult r =
      firmware::parse_config(with("port = 45454", "port = 70000"), "gaplessd.toml");
  REQUIRE(r.errors.size() == 1);
  CHECK(r.errors[0].rfind("gaplessd.toml: input.udp.port: expected 1..65535, found 70000", 0) == 0);
}

TEST_CASE("every top-level field is validated and named") {
  rejects(with("rate_hz = 200", "rate_hz = 0"), "rate_hz", "found 0");
  rejects(with("rate_hz = 200", "rate_hz = \"fast\""), "rate_hz", "found a string");
  rejects(with("lag_frames = 2", "lag_frames = 51"), "lag_frames", "expected 0..50, found 51");
  rejects(with("lag_frames = 2", "lag_frames = 2\nscratch_step_work = -1"), "scratch_step_work");
  {
    const firmware::ConfigResult r = firmware::parse_config(
        with("lag_frames = 2", "lag_frames = 2\nscratch_step_work = 0"), "test.toml");
    REQUIRE(r.ok());
    CHECK(r.config.scratch_step_work == 0);  // the whole search in one cycle
  }
  rejects(with("max_frames_per_cycle = 4", "max_frames_per_cycle = 0"), "max_frames_per_cycle");
  rejects(with("input_timeout_ms = 300", "input_timeout_ms = -5"), "input_timeout_ms");
  rejects(with("stats_interval_s = 2.5", "stats_interval_s = 0"), "stats_interval_s");
  rejects(with("markers = 3", "markers = 500"), "markers", "found 500");
  rejects(with("markers = 3", "markers = 2"), "names", "at most");
  rejects(with("names = [\"A\", \"B\", \"C\"]", "names = [1, \"B\"]"), "names[0]",
          "found an integer");
  rejects(with("\"C\"]", "\"0123456789012345678901234567890123\"]"), "names[2]");
  rejects(with("rate_hz = 200", "rate_hz = 200\nmodel = \"/no/such/model.toml\""), "model",
          "cannot read");
  rejects(with("rate_hz = 200", "rate_hz = 200\nrate = 100"), "rate", "unknown key");
  rejects(with("rate_hz = 200", "rate_hz = 200 200"), "syntax");
}

TEST_CASE("input fields are validated and named") {
  rejects(kRoot + kUdpOut, "input", "missing");
  rejects(with("[output.udp]", "[input.serial]\ndevice = \"/dev/ttyS0\"\n[output.udp]"), "input",
          "exactly one");
  rejects(with("bind = \"0.0.0.0\"", "bind = \"any\""), "input.udp.bind", "'any'");
  rejects(with("port = 45454", "prot = 45454"), "input.udp.prot", "unknown key");
  rejects(with("port = 45454", "port = \"45454\""), "input.udp.port", "found a string");
  rejects(with("port = 45454", "port = 45454\nmulticast_group = \"10.1.1.1\""),
          "input.udp.multicast_group", "10.1.1.1");
  rejects(with("port = 45454", "port = 45454\nmulticast_interface = \"lo\""),
          "input.udp.multicast_interface");
  rejects(with("\"127.0.0.1:5000\"", "\"127.0.0.1:0\""), "input.udp.allow[0]", "port");
  rejects(with("allow = [\"127.0.0.1:5000\", \"10.0.0.2\"]", "allow_any = false"),
          "input.udp.allow", "missing");
  rejects(with("port = 45454", "port = 45454\nreceive_buffer_bytes = -1"),
          "input.udp.receive_buffer_bytes");
  const std::string serial = kRoot + "[input.serial]\nbaud = 123456\n" + kUdpOut;
  rejects(serial, "input.serial.baud", "found 123456");
  rejects(serial, "input.serial.device", "missing");
  rejects(kRoot + "[input.serial]\ndevice = \"/dev/ttyS0\"\nparity = \"even\"\n" + kUdpOut,
          "input.serial.parity", "unknown key");
}

TEST_CASE("output, gpio and realtime fields are validated and named") {
  rejects(kRoot + kUdpIn, "output", "missing");
  rejects(with("port = 45455", "porty = 45455"), "output.udp.port", "missing");
  rejects(with("host = \"127.0.0.1\"", "host = 5"), "output.udp.host", "found an integer");
  rejects(with("port = 45455", "port = 45455\nmulticast_ttl = 300"), "output.udp.multicast_ttl");
  rejects(with("port = 45455", "port = 45455\nmulticast_loop = 1"), "output.udp.multicast_loop",
          "true or false");
  rejects(with("port = 45455", "port = 45455\nbind = \"x\""), "output.udp.bind");
  rejects(with("chip = \"pinctrl-bcm2711\"", "label = \"pinctrl-bcm2711\""), "gpio.label",
          "unknown key");
  rejects(with("chip = \"pinctrl-bcm2711\"", "consumer = \"x\""), "gpio.chip", "missing");
  rejects(with("offset = 22", "offset = 2000"), "gpio.fault.offset", "found 2000");
  rejects(with("offset = 27", "offset = 17"), "gpio.tracking.offset", "already used");
  rejects(with("offset = 22", "offset = 22\ncolour = \"red\""), "gpio.fault.colour", "unknown key");
  rejects(with("active_low = true", "active_low = \"yes\""), "gpio.tracking.active_low");
  rejects(with("priority = 80", "priority = 100"), "realtime.priority", "found 100");
  rejects(with("cpu = 3", "cpu = -2"), "realtime.cpu");
  rejects(with("mlock = true", "mlock = \"on\""), "realtime.mlock");
  rejects(with("cpu = 3", "cpu = 3\nnice = 1"), "realtime.nice", "unknown key");
}

TEST_CASE("a missing file is one clear line") {
  const firmware::ConfigResult r = firmware::load_config("/no/such/gaplessd.toml");
  REQUIRE(r.errors.size() == 1);
  CHECK(r.errors[0].find("/no/such/gaplessd.toml") == 0);
}
