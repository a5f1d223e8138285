// `gapless info FILE [--json] [--markers]`: what a recording holds and how complete it is.
// The JSON layout is a stable interface (schema "gapless.info/1", docs/FORMATS_SUPPORT.md):
// fields are only ever added, never renamed or removed.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "host_sim/commands.hpp"
#include "host_sim/io/recording_io.hpp"
#include "host_sim/recording.hpp"

namespace host_sim {
namespace {

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    switch (ch) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\b':
        out += "\\b";
        break;
      case '\f':
        out += "\\f";
        break;
      default:
        if (c < 0x20 || c == 0x7F) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += ch;
        }
    }
  }
  out += '"';
  return out;
}

// Replaces invalid UTF-8 sequences by U+FFFD so the JSON document stays valid.
std::string valid_utf8(const std::string& s) {
  std::string out;
  std::size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    std::size_t len = 0;
    if (c < 0x80) {
      len = 1;
    } else if (c >= 0xC2 && c <= 0xDF) {
      len = 2;
    } else if (c >= 0xE0 && c <= 0xEF) {
      len = 3;
    } else if (c >= 0xF0 && c <= 0xF4) {
      len = 4;
    }
    bool ok = len > 0 && i + len <= s.size();
    for (std::size_t k = 1; ok && k < len; ++k) {
      ok = (static_cast<unsigned char>(s[i + k]) & 0xC0) == 0x80;
    }
    if (ok) {
      out.append(s, i, len);
      i += len;
    } else {
      out += "\xEF\xBF\xBD";
      ++i;
    }
  }
  return out;
}

std::string jstr(const std::string& s) {
  return json_string(valid_utf8(s));
}
std::string jstr_or_null(const std::string& s) {
  return s.empty() ? "null" : jstr(s);
}

std::string jnum(double v) {
  std::array<char, 64> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), res.ptr);
}

double percent(std::size_t part, std::size_t whole) {
  return whole == 0
             ? 0.0
             : std::round(1e4 * static_cast<double>(part) / static_cast<double>(whole)) / 1e2;
}

struct Summary {
  GapStats total;
  std::size_t never_visible = 0;
  std::size_t filled = 0;
  std::vector<GapStats> per_marker;
};

Summary summarize(const Recording& r) {
  Summary s;
  s.total = gap_stats(r);
  for (std::size_t m = 0; m < r.marker_count(); ++m) {
    s.per_marker.push_back(gap_stats(r, m));
    s.never_visible += s.per_marker.back().never_visible ? 1U : 0U;
  }
  for (const SampleState st : r.states) {
    s.filled += st == SampleState::kFilled ? 1U : 0U;
  }
  return s;
}

void print_json(const std::string& path, const Recording& r, const Summary& s, bool markers) {
  std::string o = "{\n";
  o += "  \"schema\": \"gapless.info/1\",\n";
  o += "  \"file\": " + jstr(path) + ",\n";
  o += "  \"format\": " + jstr_or_null(r.format) + ",\n";
  o += "  \"processor\": " + jstr_or_null(r.processor) + ",\n";
  o += "  \"point_encoding\": " + jstr_or_null(r.point_encoding) + ",\n";
  o += "  \"vendor\": " + jstr_or_null(r.vendor) + ",\n";
  o += "  \"rate_hz\": " + jnum(r.rate_hz) + ",\n";
  o += "  \"frames\": " + std::to_string(r.frame_count()) + ",\n";
  o += "  \"first_frame\": " + std::to_string(r.first_frame) + ",\n";
  o += "  \"duration_s\": " +
       jnum(r.rate_hz > 0.0 ? static_cast<double>(r.frame_count()) / r.rate_hz : 0.0) + ",\n";
  o += "  \"markers\": " + std::to_string(r.marker_count()) + ",\n";
  o += "  \"never_visible\": " + std::to_string(s.never_visible) + ",\n";
  o += "  \"units\": \"mm\",\n";
  o += "  \"units_original\": " + jstr(r.units_original) + ",\n";
  o += "  \"samples\": " + std::to_string(s.total.samples) + ",\n";
  o += "  \"missing_samples\": " + std::to_string(s.total.missing) + ",\n";
  o += "  \"filled_samples\": " + std::to_string(s.filled) + ",\n";
  o += "  \"missing_percent\": " + jnum(percent(s.total.missing, s.total.samples)) + ",\n";
  o += "  \"gaps\": " + std::to_string(s.total.gaps) + ",\n";
  o += "  \"longest_gap_frames\": " + std::to_string(s.total.longest_gap) + ",\n";
  o += "  \"warnings\": [";
  for (std::size_t k = 0; k < r.warnings.size(); ++k) {
    o += (k == 0 ? "" : ", ") + jstr(r.warnings[k]);
  }
  o += "]";
  if (markers) {
    o += ",\n  \"marker_table\": [";
    for (std::size_t m = 0; m < r.marker_count(); ++m) {
      const GapStats& g = s.per_marker[m];
      o += std::string(m == 0 ? "\n" : ",\n") + "    {\"name\": " + jstr(r.names[m]) +
           ", \"missing_samples\": " + std::to_string(g.missing) +
           ", \"missing_percent\": " + jnum(percent(g.missing, g.samples)) +
           ", \"gaps\": " + std::to_string(g.gaps) +
           ", \"longest_gap_frames\": " + std::to_string(g.longest_gap) +
           ", \"never_visible\": " + (g.never_visible ? "true" : "false") + "}";
    }
    o += r.marker_count() == 0 ? "]" : "\n  ]";
  }
  o += "\n}\n";
  std::fputs(o.c_str(), stdout);
}

void print_text(const std::string& path, const Recording& r, const Summary& s, bool markers) {
  std::printf("file:       %s\n", path.c_str());
  std::string fmt = r.format;
  if (!r.processor.empty() || !r.point_encoding.empty()) {
    fmt += " (";
    if (!r.processor.empty()) {
      fmt += "processor " + r.processor;
    }
    if (!r.point_encoding.empty()) {
      fmt += std::string(r.processor.empty() ? "" : ", ") + "points " + r.point_encoding;
    }
    fmt += ")";
  }
  std::printf("format:     %s\n", fmt.c_str());
  if (!r.vendor.empty()) {
    std::printf("vendor:     %s\n", r.vendor.c_str());
  }
  if (r.rate_hz > 0.0) {
    std::printf("rate:       %g Hz\n", r.rate_hz);
  } else {
    std::printf("rate:       unknown\n");
  }
  std::printf("frames:     %zu (first frame %lld", r.frame_count(),
              static_cast<long long>(r.first_frame));
  if (r.rate_hz > 0.0) {
    std::printf(", %.3f s", static_cast<double>(r.frame_count()) / r.rate_hz);
  }
  std::printf(")\n");
  std::printf("markers:    %zu (%zu never visible)\n", r.marker_count(), s.never_visible);
  std::printf("units:      mm (file: %s)\n", r.units_original.c_str());
  std::printf("missing:    %.2f %% of %zu samples, %zu gaps, longest %zu frames\n",
              percent(s.total.missing, s.total.samples), s.total.samples, s.total.gaps,
              s.total.longest_gap);
  if (s.filled > 0) {
    std::printf("filled:     %zu samples (interpolated in the file)\n", s.filled);
  }
  std::printf("warnings:   %zu\n", r.warnings.size());
  for (const std::string& w : r.warnings) {
    std::printf("  - %s\n", w.c_str());
  }
  if (markers) {
    std::size_t width = 6;
    for (const std::string& n : r.names) {
      width = std::max(width, n.size());
    }
    std::printf("\n%-*s %9s %6s %8s\n", static_cast<int>(width), "marker", "missing%", "gaps",
                "longest");
    for (std::size_t m = 0; m < r.marker_count(); ++m) {
      const GapStats& g = s.per_marker[m];
      std::printf("%-*s %9.2f %6zu %8zu%s\n", static_cast<int>(width), r.names[m].c_str(),
                  percent(g.missing, g.samples), g.gaps, g.longest_gap,
                  g.never_visible ? "  never visible" : "");
    }
  }
}

}  // namespace

void add_info_command(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("info", "Describe a recording: format, rate, markers, gaps");
  auto file = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  auto markers = std::make_shared<bool>(false);
  auto keep_zeros = std::make_shared<bool>(false);
  cmd->add_option("FILE", *file, "Recording (.c3d, .trc, Vicon .csv, Qualisys .tsv, numeric .csv)")
      ->required();
  cmd->add_flag("--json", *json, "Machine-readable output (schema gapless.info/1)");
  cmd->add_flag("--markers", *markers, "Add a per-marker table (missing %, gaps, longest gap)");
  cmd->add_flag("--keep-zeros", *keep_zeros, "Treat exact 0,0,0 as a position, not as missing");
  cmd->callback([&exit_code, file, json, markers, keep_zeros] {
    io::ReadOptions opt;
    opt.zero_is_missing = !*keep_zeros;
    const Recording r = io::read_recording(*file, opt);
    const Summary s = summarize(r);
    if (*json) {
      print_json(*file, r, s, *markers);
    } else {
      print_text(*file, r, s, *markers);
    }
    exit_code = 0;
  });
}

}  // namespace host_sim
