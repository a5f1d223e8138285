#include "firmware/config.hpp"

#include <unistd.h>

#include <cmath>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <string_view>
#include "firmware/loop.hpp"
#include "firmware/toml.hpp"

#include "hal/linux/ipv4.hpp"

namespace firmware {
namespace {

std::string type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a float";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::table:
      return "a table";
    default:
      return "a date/time";
  }
}

std::string join(std::initializer_list<std::string_view> keys) {
  std::string s;
  for (std::string_view k : keys) {
    s += (s.empty() ? "" : ", ") + std::string(k);
  }
  return s;
}

// Collects errors with the file name and dotted field path; every getter checks type and range
// and returns the default when the key is absent (or marks it missing when required).
class Checker {
 public:
  explicit Checker(std::string file) : file_(std::move(file)) {}

  void error(const std::string& field, const std::string& what, const toml::node* at = nullptr) {
    std::string line = file_ + ": " + field + ": " + what;
    if (at != nullptr && at->source().begin.line > 0) {
      line += " (line " + std::to_string(at->source().begin.line) + ")";
    }
    errors_.push_back(line);
  }

  /// Reports keys of `t` that are not in `known`.
  void known_keys(const toml::table& t, const std::string& prefix,
                  std::initializer_list<std::string_view> known) {
    for (const auto& [k, v] : t) {
      bool found = false;
      for (std::string_view name : known) {
        found = found || k.str() == name;
      }
      if (!found) {
        error(path(prefix, k.str()), "unknown key (known here: " + join(known) + ")", &v);
      }
    }
  }

  const toml::table* table(const toml::table& t, const std::string& prefix, std::string_view key,
                           bool required) {
    const toml::node* n = t.get(key);
    if (n == nullptr) {
      if (required) {
        error(path(prefix, key), "missing (a table is required)");
      }
      return nullptr;
    }
    if (!n->is_table()) {
      error(path(prefix, key), "expected a table, found " + type_name(*n), n);
      return nullptr;
    }
    return n->as_table();
  }

  std::int64_t integer(const toml::table& t, const std::string& prefix, std::string_view key,
                       std::int64_t lo, std::int64_t hi, std::int64_t def, bool required = false) {
    const toml::node* n = t.get(key);
    if (n == nullptr) {
      if (required) {
        error(path(prefix, key), "missing (expected an integer " + range(lo, hi) + ")");
      }
      return def;
    }
    if (!n->is_integer()) {
      error(path(prefix, key), "expected an integer " + range(lo, hi) + ", found " + type_name(*n),
            n);
      return def;
    }
    const std::int64_t v = n->as_integer()->get();
    if (v < lo || v > hi) {
      error(path(prefix, key), "expected " + range(lo, hi) + ", found " + std::to_string(v), n);
      return def;
    }
    return v;
  }

  double number(const toml::table& t, const std::string& prefix, std::string_view key, double lo,
                double hi, double def) {
    const toml::node* n = t.get(key);
    if (n == nullptr) {
      return def;
    }
    double v = 0.0;
    if (n->is_integer()) {
      v = static_cast<double>(n->as_integer()->get());
    } else if (n->is_floating_point()) {
      v = n->as_floating_point()->get();
    } else {
      error(path(prefix, key), "expected a number " + range(lo, hi) + ", found " + type_name(*n),
            n);
      return def;
    }
    if (!std::isfinite(v) || v < lo || v > hi) {
      std::ostringstream f;
      f << v;
      error(path(prefix, key), "expected " + range(lo, hi) + ", found " + f.str(), n);
      return def;
    }
    return v;
  }

  bool boolean(const toml::table& t, const std::string& prefix, std::string_view key, bool def) {
    const toml::node* n = t.get(key);
    if (n == nullptr) {
      return def;
    }
    if (!n->is_boolean()) {
      error(path(prefix, key), "expected true or false, found " + type_name(*n), n);
      return def;
    }
    return n->as_boolean()->get();
  }

  std::string string(const toml::table& t, const std::string& prefix, std::string_view key,
                     const std::string& def, bool required = false) {
    const toml::node* n = t.get(key);
    if (n == nullptr) {
      if (required) {
        error(path(prefix, key), "missing (expected a string)");
      }
      return def;
    }
    if (!n->is_string()) {
      error(path(prefix, key), "expected a string, found " + type_name(*n), n);
      return def;
    }
    return n->as_string()->get();
  }

  std::vector<std::string> strings(const toml::table& t, const std::string& prefix,
                                   std::string_view key) {
    std::vector<std::string> out;
    const toml::node* n = t.get(key);
    if (n == nullptr) {
      return out;
    }
    if (!n->is_array()) {
      error(path(prefix, key), "expected an array of strings, found " + type_name(*n), n);
      return out;
    }
    std::size_t i = 0;
    for (const toml::node& e : *n->as_array()) {
      if (!e.is_string()) {
        error(path(prefix, key) + "[" + std::to_string(i) + "]",
              "expected a string, found " + type_name(e), &e);
      } else {
        out.push_back(e.as_string()->get());
      }
      ++i;
    }
    return out;
  }

  static std::string path(const std::string& prefix, std::string_view key) {
    return prefix.empty() ? std::string(key) : prefix + "." + std::string(key);
  }
  static std::string range(std::int64_t lo, std::int64_t hi) {
    return std::to_string(lo) + ".." + std::to_string(hi);
  }
  static std::string range(double lo, double hi) {
    std::ostringstream s;
    s << lo << ".." << hi;
    return s.str();
  }

  std::vector<std::string>& errors() { return errors_; }
  const std::string& file() const { return file_; }

 private:
  std::string file_;
  std::vector<std::string> errors_;
};

void check_ipv4(Checker& c, const std::string& field, const std::string& v, const toml::table& t,
                std::string_view key) {
  std::uint32_t a = 0;
  if (!hal::linux::parse_ipv4(v, a)) {
    c.error(field, "expected a dotted IPv4 address, found '" + v + "'", t.get(key));
  }
}

void read_udp_input(Checker& c, const toml::table& t, DaemonConfig& cfg) {
  const std::string p = "input.udp";
  c.known_keys(t, p,
               {"bind", "port", "multicast_group", "multicast_interface", "allow", "allow_any",
                "receive_buffer_bytes"});
  hal::linux::UdpSourceConfig& u = cfg.udp_in;
  u.bind_address = c.string(t, p, "bind", "0.0.0.0");
  check_ipv4(c, p + ".bind", u.bind_address, t, "bind");
  u.port = static_cast<std::uint16_t>(c.integer(t, p, "port", 1, 65535, 0, true));
  u.multicast_group = c.string(t, p, "multicast_group", "");
  if (!u.multicast_group.empty()) {
    std::uint32_t g = 0;
    if (!hal::linux::parse_ipv4(u.multicast_group, g) || !hal::linux::is_multicast(g)) {
      c.error(p + ".multicast_group",
              "expected an IPv4 multicast address (224.0.0.0 to 239.255.255.255), found '" +
                  u.multicast_group + "'",
              t.get("multicast_group"));
    }
  }
  u.multicast_interface = c.string(t, p, "multicast_interface", "0.0.0.0");
  check_ipv4(c, p + ".multicast_interface", u.multicast_interface, t, "multicast_interface");
  u.allow = c.strings(t, p, "allow");
  u.allow_any = c.boolean(t, p, "allow_any", false);
  if (u.allow.size() > hal::linux::UdpFrameSource::kMaxAllow) {
    c.error(p + ".allow",
            "expected at most " + std::to_string(hal::linux::UdpFrameSource::kMaxAllow) +
                " senders, found " + std::to_string(u.allow.size()),
            t.get("allow"));
  }
  for (std::size_t i = 0; i < u.allow.size(); ++i) {
    hal::linux::Ipv4Endpoint e;
    std::string why;
    if (!hal::linux::parse_ipv4_endpoint(u.allow[i], e, why)) {
      c.error(p + ".allow[" + std::to_string(i) + "]", why, t.get("allow"));
    }
  }
  if (u.allow.empty() && !u.allow_any) {
    c.error(p + ".allow",
            "missing: name the sender(s) (\"a.b.c.d\" or \"a.b.c.d:port\"), or set allow_any = "
            "true to accept any sender");
  }
  u.receive_buffer_bytes =
      static_cast<int>(c.integer(t, p, "receive_buffer_bytes", 0, 64 * 1024 * 1024, 0));
}

void read_serial_input(Checker& c, const toml::table& t, DaemonConfig& cfg) {
  const std::string p = "input.serial";
  c.known_keys(t, p, {"device", "baud"});
  cfg.serial_in.device = c.string(t, p, "device", "", true);
  if (cfg.serial_in.device.empty() && t.get("device") != nullptr) {
    c.error(p + ".device", "expected a device path, found an empty string", t.get("device"));
  }
  const std::int64_t baud = c.integer(t, p, "baud", 1, 100'000'000, 921600);
  unsigned int speed = 0;
  if (!hal::linux::baud_to_speed(static_cast<std::uint32_t>(baud), speed)) {
    c.error(p + ".baud",
            "expected one of " + hal::linux::supported_bauds() + ", found " + std::to_string(baud),
            t.get("baud"));
  }
  cfg.serial_in.baud = static_cast<std::uint32_t>(baud);
}

void read_udp_output(Checker& c, const toml::table& t, DaemonConfig& cfg) {
  const std::string p = "output.udp";
  c.known_keys(t, p,
               {"host", "port", "bind", "bind_port", "multicast_ttl", "multicast_interface",
                "multicast_loop"});
  hal::linux::UdpSinkConfig& o = cfg.udp_out;
  o.host = c.string(t, p, "host", "", true);
  if (!o.host.empty()) {
    std::uint32_t a = 0;
    std::string why;
    if (!hal::linux::resolve_ipv4(o.host, a, why)) {
      c.error(p + ".host", why, t.get("host"));
    }
  }
  o.port = static_cast<std::uint16_t>(c.integer(t, p, "port", 1, 65535, 0, true));
  o.bind_address = c.string(t, p, "bind", "0.0.0.0");
  check_ipv4(c, p + ".bind", o.bind_address, t, "bind");
  o.bind_port = static_cast<std::uint16_t>(c.integer(t, p, "bind_port", 0, 65535, 0));
  o.multicast_ttl = static_cast<int>(c.integer(t, p, "multicast_ttl", 0, 255, 1));
  o.multicast_interface = c.string(t, p, "multicast_interface", "");
  if (!o.multicast_interface.empty()) {
    check_ipv4(c, p + ".multicast_interface", o.multicast_interface, t, "multicast_interface");
  }
  o.multicast_loop = c.boolean(t, p, "multicast_loop", true);
}

void read_gpio(Checker& c, const toml::table& t, DaemonConfig& cfg) {
  const std::string p = "gpio";
  c.known_keys(t, p, {"chip", "consumer", "heartbeat", "tracking", "fault", "frame_pulse"});
  cfg.gpio.chip = c.string(t, p, "chip", "");
  cfg.gpio.consumer = c.string(t, p, "consumer", "gaplessd");
  struct Named {
    std::string_view key;
    hal::linux::GpioLineConfig* line;
  };
  const Named lines[] = {{"heartbeat", &cfg.gpio.heartbeat},
                         {"tracking", &cfg.gpio.tracking},
                         {"fault", &cfg.gpio.fault},
                         {"frame_pulse", &cfg.gpio.frame_pulse}};
  bool any = false;
  for (const Named& n : lines) {
    const toml::table* lt = c.table(t, p, n.key, false);
    if (lt == nullptr) {
      continue;
    }
    const std::string lp = p + "." + std::string(n.key);
    c.known_keys(*lt, lp, {"offset", "active_low", "enabled"});
    n.line->enabled = c.boolean(*lt, lp, "enabled", true);
    n.line->offset = static_cast<std::uint32_t>(c.integer(*lt, lp, "offset", 0, 1023, 0, true));
    n.line->active_low = c.boolean(*lt, lp, "active_low", false);
    any = any || n.line->enabled;
  }
  if (any && cfg.gpio.chip.empty()) {
    c.error(p + ".chip",
            "missing: lines are enabled but no chip is named (label such as \"pinctrl-bcm2711\" "
            "or \"pinctrl-rp1\", name \"gpiochip0\" or path \"/dev/gpiochip0\")");
  }
  for (std::size_t i = 0; i < 4; ++i) {
    for (std::size_t j = i + 1; j < 4; ++j) {
      if (lines[i].line->enabled && lines[j].line->enabled &&
          lines[i].line->offset == lines[j].line->offset) {
        c.error(p + "." + std::string(lines[j].key) + ".offset",
                "line " + std::to_string(lines[j].line->offset) + " is already used by gpio." +
                    std::string(lines[i].key));
      }
    }
  }
}

void read_root(Checker& c, const toml::table& root, DaemonConfig& cfg) {
  c.known_keys(
      root, "",
      {"rate_hz", "lag_frames", "scratch_step_work", "max_frames_per_cycle", "input_timeout_ms",
       "stats_interval_s", "markers", "names", "model", "input", "output", "gpio", "realtime"});
  cfg.rate_hz = c.number(root, "", "rate_hz", 1.0, 2000.0, 200.0);
  cfg.lag_frames = static_cast<std::uint32_t>(c.integer(root, "", "lag_frames", 0, 50, 0));
  cfg.scratch_step_work = static_cast<std::uint32_t>(
      c.integer(root, "", "scratch_step_work", 0, 1'000'000'000, DaemonConfig{}.scratch_step_work));
  cfg.max_frames_per_cycle = static_cast<std::uint32_t>(
      c.integer(root, "", "max_frames_per_cycle", 1, firmware::kMaxFramesPerCycle, 4));
  cfg.input_timeout_ms =
      static_cast<std::uint32_t>(c.integer(root, "", "input_timeout_ms", 1, 60'000, 250));
  cfg.stats_interval_s = c.number(root, "", "stats_interval_s", 0.1, 3600.0, 5.0);
  cfg.markers = static_cast<std::uint32_t>(
      c.integer(root, "", "markers", 1, static_cast<std::int64_t>(core::kMaxMarkers), 64));
  cfg.names = c.strings(root, "", "names");
  if (cfg.names.size() > cfg.markers && root.get("markers") != nullptr) {
    c.error("names",
            "expected at most markers = " + std::to_string(cfg.markers) + " names, found " +
                std::to_string(cfg.names.size()),
            root.get("names"));
  } else if (!cfg.names.empty() && root.get("markers") == nullptr) {
    cfg.markers =
        static_cast<std::uint32_t>(std::min<std::size_t>(cfg.names.size(), core::kMaxMarkers));
  }
  for (std::size_t i = 0; i < cfg.names.size(); ++i) {
    if (cfg.names[i].empty() || cfg.names[i].size() > core::kMaxNameLength) {
      c.error("names[" + std::to_string(i) + "]",
              "expected 1.." + std::to_string(core::kMaxNameLength) + " bytes, found " +
                  std::to_string(cfg.names[i].size()),
              root.get("names"));
    }
  }
  cfg.model_path = c.string(root, "", "model", "");
  if (root.get("model") != nullptr) {
    if (cfg.model_path.empty()) {
      c.error("model", "expected a file path, found an empty string", root.get("model"));
    } else if (::access(cfg.model_path.c_str(), R_OK) != 0) {
      c.error("model", "cannot read '" + cfg.model_path + "'", root.get("model"));
    } else {
      std::ifstream probe(cfg.model_path);
      if (!probe.good()) {
        c.error("model", "cannot read '" + cfg.model_path + "'", root.get("model"));
      }
    }
  }

  if (const toml::table* in = c.table(root, "", "input", true)) {
    c.known_keys(*in, "input", {"udp", "serial"});
    const toml::table* udp = c.table(*in, "input", "udp", false);
    const toml::table* serial = c.table(*in, "input", "serial", false);
    if ((udp != nullptr) == (serial != nullptr)) {
      c.error("input", std::string("expected exactly one of input.udp, input.serial, found ") +
                           (udp != nullptr ? "both" : "neither"));
    } else if (udp != nullptr) {
      cfg.input = InputKind::kUdp;
      read_udp_input(c, *udp, cfg);
    } else {
      cfg.input = InputKind::kSerial;
      read_serial_input(c, *serial, cfg);
    }
  }
  if (const toml::table* out = c.table(root, "", "output", true)) {
    c.known_keys(*out, "output", {"udp"});
    if (const toml::table* udp = c.table(*out, "output", "udp", true)) {
      read_udp_output(c, *udp, cfg);
    }
  }
  if (const toml::table* g = c.table(root, "", "gpio", false)) {
    read_gpio(c, *g, cfg);
  }
  if (const toml::table* rt = c.table(root, "", "realtime", false)) {
    c.known_keys(*rt, "realtime", {"mlock", "priority", "cpu"});
    cfg.realtime.mlock = c.boolean(*rt, "realtime", "mlock", true);
    cfg.realtime.priority = static_cast<int>(c.integer(*rt, "realtime", "priority", 0, 99, 0));
    cfg.realtime.cpu = static_cast<int>(c.integer(*rt, "realtime", "cpu", -1, 1023, -1));
  }
}

}  // namespace

ConfigResult parse_config(const std::string& text, const std::string& name) {
  ConfigResult r;
  r.config.path = name;
  Checker c(name);
  try {
    const toml::table root = toml::parse(text, name);
    read_root(c, root, r.config);
  } catch (const toml::parse_error& e) {
    c.error("syntax", std::string(e.description()) + " (line " +
                          std::to_string(e.source().begin.line) + ", column " +
                          std::to_string(e.source().begin.column) + ")");
  }
  r.errors = std::move(c.errors());
  return r;
}

ConfigResult load_config(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f.good()) {
    ConfigResult r;
    r.config.path = path;
    r.errors.push_back(path + ": cannot open the config file");
    return r;
  }
  std::ostringstream s;
  s << f.rdbuf();
  return parse_config(s.str(), path);
}

}  // namespace firmware
