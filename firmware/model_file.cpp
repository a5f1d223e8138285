#include "firmware/model_file.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>
#include "firmware/toml.hpp"

namespace firmware {

using core::engine::MarkerIndex;
using core::engine::MarkerModel;

std::string model_marker_name(const MarkerModel& m, std::size_t i) {
  return std::string(m.names[i].text.data());
}

namespace {

// Internal to this file: the parser below reports by throwing, the public functions turn it
// into false + one line.
struct ModelError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace

namespace {

std::string fmt(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.4f", v);
  return buf;
}

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out.push_back('\\');
    }
    out.push_back(c);
  }
  out.push_back('"');
  return out;
}

}  // namespace

std::string model_to_toml(const MarkerModel& m) {
  std::ostringstream o;
  o << "# gapless marker model (docs/MODEL_FORMAT.md). Units: mm. Editable by hand.\n";
  o << "format = \"gapless-model\"\nversion = 1\n";
  o << "# frame rate of the trial it was learned from (informative)\n";
  o << "rate_hz = " << fmt(static_cast<double>(m.rate_hz)) << "\n";
  o << "# measurement noise, 1 sigma per coordinate\n";
  o << "noise_mm = " << fmt(static_cast<double>(m.noise_mm)) << "\n";
  o << "# largest distance between two markers in the trial (ghost rule 'far from all')\n";
  o << "extent_mm = " << fmt(static_cast<double>(m.extent_mm)) << "\n";
  o << "markers = [";
  for (std::size_t i = 0; i < m.marker_count; ++i) {
    o << (i == 0 ? "" : ", ") << quoted(model_marker_name(m, i));
  }
  o << "]\n";
  for (const auto& c : m.clusters) {
    o << "\n[[cluster]]\n# members on one rigid segment; layout in the cluster frame (centroid "
         "0)\n";
    o << "members = [";
    for (std::size_t k = 0; k < c.members.size(); ++k) {
      o << (k == 0 ? "" : ", ") << quoted(model_marker_name(m, c.members[k]));
    }
    o << "]\nlayout_mm = [";
    for (std::size_t k = 0; k < c.members.size(); ++k) {
      const core::Vec3f& p = c.layout_mm[k];
      o << (k == 0 ? "" : ", ") << "[" << fmt(static_cast<double>(p.x())) << ", "
        << fmt(static_cast<double>(p.y())) << ", " << fmt(static_cast<double>(p.z())) << "]";
    }
    o << "]\n";
  }
  if (!m.constraints.empty()) {
    o << "\n# [[constraint]]: the distance between a and b, its mean and std over the trial and "
         "(optional)\n# range_mm, the range it kept with its tails left out (`gapless model`: "
         "the 0.5th and 99.5th\n# percentiles by default)\n";
  }
  for (const auto& c : m.constraints) {
    o << "\n[[constraint]]\na = " << quoted(model_marker_name(m, c.a))
      << "\nb = " << quoted(model_marker_name(m, c.b))
      << "\nmean_mm = " << fmt(static_cast<double>(c.mean_mm))
      << "\nstd_mm = " << fmt(static_cast<double>(c.std_mm)) << "\n";
    if (c.has_range()) {
      o << "range_mm = [" << fmt(static_cast<double>(c.lo_mm)) << ", "
        << fmt(static_cast<double>(c.hi_mm)) << "]\n";
    }
  }
  for (const auto& c : m.chiralities) {
    o << "\n[[chirality]]\n# sign of ((b - a) x (c - a)) . (d - a) / (|b - a| |c - a| |d - a|); "
         "its magnitude was >= min_abs\n";
    o << "a = " << quoted(model_marker_name(m, c.a))
      << "\nb = " << quoted(model_marker_name(m, c.b))
      << "\nc = " << quoted(model_marker_name(m, c.c))
      << "\nd = " << quoted(model_marker_name(m, c.d)) << "\nsign = " << static_cast<int>(c.sign)
      << "\nmin_abs = " << fmt(static_cast<double>(c.min_abs)) << "\n";
  }
  return o.str();
}

namespace {

[[noreturn]] void fail(const std::string& name, const toml::node* n, const std::string& what) {
  std::string where = name;
  if (n != nullptr && n->source().begin.line > 0) {
    where += ":" + std::to_string(n->source().begin.line);
  }
  throw ModelError(where + ": " + what);
}

double get_number(const std::string& name, const toml::node* n, const std::string& field) {
  if (n == nullptr) {
    fail(name, n, "missing field '" + field + "'");
  }
  if (auto v = n->value<double>()) {
    return *v;
  }
  fail(name, n, "field '" + field + "' must be a number");
}

std::size_t marker_ref(const std::string& name, const MarkerModel& m, const toml::node* n,
                       const std::string& field) {
  if (n == nullptr || !n->is_string()) {
    fail(name, n, "field '" + field + "' must be a marker name (string)");
  }
  const std::string s = *n->value<std::string>();
  const int i = m.find(s.c_str());
  if (i < 0) {
    fail(name, n, "field '" + field + "': unknown marker '" + s + "'");
  }
  return static_cast<std::size_t>(i);
}

}  // namespace

namespace {

MarkerModel parse_model(const std::string& text, const std::string& name) {
  toml::table t;
  try {
    t = toml::parse(text, name);
  } catch (const toml::parse_error& e) {
    throw ModelError(name + ":" + std::to_string(e.source().begin.line) + ": " +
                     std::string(e.description()));
  }
  MarkerModel m;
  if (auto f = t["format"].value<std::string>(); !f || *f != "gapless-model") {
    fail(name, t.get("format"), "field 'format' must be \"gapless-model\"");
  }
  if (auto v = t["version"].value<std::int64_t>(); !v || *v != 1) {
    fail(name, t.get("version"), "field 'version' must be 1");
  }
  const toml::array* markers = t["markers"].as_array();
  if (markers == nullptr || markers->empty()) {
    fail(name, t.get("markers"), "field 'markers' must be a non-empty array of names");
  }
  for (const auto& e : *markers) {
    if (!e.is_string()) {
      fail(name, &e, "'markers' entries must be strings");
    }
    const std::string s = *e.value<std::string>();
    if (s.size() > core::kMaxNameLength) {
      fail(
          name, &e,
          "marker name '" + s + "' longer than " + std::to_string(core::kMaxNameLength) + " bytes");
    }
    if (m.find(s.c_str()) >= 0) {
      fail(name, &e, "marker '" + s + "' listed twice");
    }
    if (m.add_marker(s.c_str()) != core::Status::kOk) {
      fail(name, &e, "more than " + std::to_string(core::kMaxMarkers) + " markers");
    }
  }
  m.noise_mm = static_cast<float>(get_number(name, t.get("noise_mm"), "noise_mm"));
  if (!(m.noise_mm > 0.0F)) {
    fail(name, t.get("noise_mm"), "noise_mm must be > 0");
  }
  if (t.get("rate_hz") != nullptr) {
    m.rate_hz = static_cast<float>(get_number(name, t.get("rate_hz"), "rate_hz"));
  }
  if (t.get("extent_mm") != nullptr) {
    m.extent_mm = static_cast<float>(get_number(name, t.get("extent_mm"), "extent_mm"));
  }
  if (const toml::array* cl = t["cluster"].as_array()) {
    for (const auto& node : *cl) {
      const toml::table* c = node.as_table();
      if (c == nullptr) {
        fail(name, &node, "[[cluster]] must be a table");
      }
      const toml::array* mem = (*c)["members"].as_array();
      const toml::array* lay = (*c)["layout_mm"].as_array();
      if (mem == nullptr || lay == nullptr || mem->size() != lay->size() || mem->size() < 3) {
        fail(name, &node,
             "[[cluster]] needs 'members' (>= 3 names) and 'layout_mm' (one [x,y,z] each)");
      }
      std::vector<MarkerIndex> idx;
      std::vector<core::Vec3f> pos;
      for (std::size_t k = 0; k < mem->size(); ++k) {
        idx.push_back(static_cast<MarkerIndex>(marker_ref(name, m, mem->get(k), "members")));
        const toml::array* p = lay->get(k)->as_array();
        if (p == nullptr || p->size() != 3) {
          fail(name, lay->get(k), "layout_mm entries must be [x, y, z]");
        }
        core::Vec3f v;
        for (int d = 0; d < 3; ++d) {
          v[d] = static_cast<float>(
              get_number(name, p->get(static_cast<std::size_t>(d)), "layout_mm"));
        }
        pos.push_back(v);
      }
      const core::Status s = m.add_cluster(idx.data(), pos.data(), idx.size());
      if (s != core::Status::kOk) {
        fail(name, &node,
             s == core::Status::kFull ? "too many clusters or members"
                                      : "cluster members must be distinct and in no other cluster");
      }
    }
  }
  if (const toml::array* cs = t["constraint"].as_array()) {
    for (const auto& node : *cs) {
      const toml::table* c = node.as_table();
      if (c == nullptr) {
        fail(name, &node, "[[constraint]] must be a table");
      }
      const std::size_t a = marker_ref(name, m, c->get("a"), "a");
      const std::size_t b = marker_ref(name, m, c->get("b"), "b");
      const double mean = get_number(name, c->get("mean_mm"), "mean_mm");
      const double sd = get_number(name, c->get("std_mm"), "std_mm");
      double lo = 0.0;
      double hi = 0.0;
      if (const toml::node* rn = c->get("range_mm")) {
        const toml::array* ra = rn->as_array();
        if (ra == nullptr || ra->size() != 2) {
          fail(name, rn, "field 'range_mm' must be [lo, hi]");
        }
        lo = get_number(name, ra->get(0), "range_mm");
        hi = get_number(name, ra->get(1), "range_mm");
        if (!(lo >= 0.0 && lo <= mean && mean <= hi && std::isfinite(hi))) {
          fail(name, rn, "field 'range_mm' needs 0 <= lo <= mean_mm <= hi");
        }
      }
      const core::Status s = m.add_constraint(
          static_cast<MarkerIndex>(a), static_cast<MarkerIndex>(b), static_cast<float>(mean),
          static_cast<float>(sd), static_cast<float>(lo), static_cast<float>(hi));
      if (s != core::Status::kOk) {
        fail(name, &node,
             s == core::Status::kFull
                 ? "more than " + std::to_string(core::engine::kMaxConstraints) + " constraints"
                 : "constraint needs two different markers, mean_mm > 0, std_mm > 0");
      }
    }
  }
  if (const toml::array* cs = t["chirality"].as_array()) {
    for (const auto& node : *cs) {
      const toml::table* c = node.as_table();
      if (c == nullptr) {
        fail(name, &node, "[[chirality]] must be a table");
      }
      core::engine::Chirality q;
      q.a = static_cast<MarkerIndex>(marker_ref(name, m, c->get("a"), "a"));
      q.b = static_cast<MarkerIndex>(marker_ref(name, m, c->get("b"), "b"));
      q.c = static_cast<MarkerIndex>(marker_ref(name, m, c->get("c"), "c"));
      q.d = static_cast<MarkerIndex>(marker_ref(name, m, c->get("d"), "d"));
      const double sign = get_number(name, c->get("sign"), "sign");
      if (sign != 1.0 && sign != -1.0) {
        fail(name, c->get("sign"), "field 'sign' must be 1 or -1");
      }
      q.sign = static_cast<std::int8_t>(sign);
      q.min_abs = static_cast<float>(get_number(name, c->get("min_abs"), "min_abs"));
      const core::Status s = m.add_chirality(q);
      if (s != core::Status::kOk) {
        fail(name, &node,
             s == core::Status::kFull
                 ? "more than " + std::to_string(core::engine::kMaxChiralities) + " chiralities"
                 : "chirality needs four different markers and 0 < min_abs <= 1");
      }
    }
  }
  if (m.validate() != core::Status::kOk) {
    throw ModelError(name + ": model is inconsistent");
  }
  return m;
}

}  // namespace

bool model_from_toml(const std::string& text, const std::string& name, MarkerModel& out,
                     std::string& error) {
  try {
    out = parse_model(text, name);
    return true;
  } catch (const ModelError& e) {
    error = e.what();
  } catch (const std::exception& e) {
    error = name + ": " + e.what();
  }
  return false;
}

bool read_model_file(const std::string& path, MarkerModel& out, std::string& error) {
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    error = path + ": cannot read the model file: " + std::strerror(errno);
    return false;
  }
  std::stringstream s;
  s << f.rdbuf();
  if (f.bad()) {
    error = path + ": error while reading the model file";
    return false;
  }
  return model_from_toml(s.str(), path, out, error);
}

}  // namespace firmware
