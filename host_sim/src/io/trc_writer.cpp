// TRC writer in OpenSim's strict dialect (OpenSim's TRC reader fails on literal NaN and on
// header layouts other than the eight standard keys).
#include <filesystem>
#include <string>

#include "host_sim/io/recording_io.hpp"
#include "host_sim/io/trc.hpp"
#include "trc_lex.hpp"

namespace host_sim::io {
namespace {

// Tabs and line ends inside a name would break the column layout.
std::string clean_name(const std::string& s, std::size_t m) {
  std::string out;
  for (const char c : s) {
    out.push_back((c == '\t' || c == '\n' || c == '\r') ? ' ' : c);
  }
  if (lex::trim(out).empty()) {
    out = "M" + std::to_string(m + 1);
  }
  return out;
}

// Shortest exact text, so a rate such as 65.0533447265625 Hz survives a round trip.
void append_rate(std::string& out, double rate_hz) {
  lex::append_double(out, rate_hz);
}

}  // namespace

std::string write_trc_text(const Recording& r, const std::string& file_name) {
  const std::size_t n = r.marker_count();
  const std::size_t frames = r.frame_count();
  std::string out;
  out.reserve(256 + 16 * n + frames * (16 + n * 30));
  out += "PathFileType\t4\t(X/Y/Z)\t";
  out += clean_name(file_name, 0);
  out +=
      "\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame"
      "\tOrigNumFrames\n";
  append_rate(out, r.rate_hz);
  out += '\t';
  append_rate(out, r.rate_hz);
  out += '\t' + std::to_string(frames) + '\t' + std::to_string(n) + "\tmm\t";
  append_rate(out, r.rate_hz);
  out += '\t' + std::to_string(r.first_frame) + '\t' + std::to_string(frames) + '\n';
  out += "Frame#\tTime";
  for (std::size_t m = 0; m < n; ++m) {
    out += '\t';
    out += clean_name(m < r.names.size() ? r.names[m] : std::string(), m);
    out += "\t\t";
  }
  out += "\n\t";
  for (std::size_t m = 0; m < n; ++m) {
    const std::string k = std::to_string(m + 1);
    out += "\tX" + k + "\tY" + k + "\tZ" + k;
  }
  out += "\n\n";
  for (std::size_t f = 0; f < frames; ++f) {
    out += std::to_string(r.first_frame + static_cast<std::int64_t>(f));
    out += '\t';
    lex::append_double(out, r.time_s(f));
    for (std::size_t m = 0; m < n; ++m) {
      if (!r.has(f, m)) {
        out += "\t\t\t";
        continue;
      }
      const std::size_t i = 3 * r.index(f, m);
      for (std::size_t a = 0; a < 3; ++a) {
        out += '\t';
        lex::append_float(out, r.xyz_mm[i + a]);
      }
    }
    out += '\n';
  }
  return out;
}

void write_trc(const Recording& r, const std::string& path) {
  const std::string base = std::filesystem::path(path).filename().string();
  write_file_bytes(path, write_trc_text(r, base));
}

}  // namespace host_sim::io
