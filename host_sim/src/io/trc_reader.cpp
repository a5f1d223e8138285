// TRC reader. Real files bend every header rule (see docs/FORMATS_SUPPORT.md), so the header is
// read for names, rate and units only; the data rows decide the frame and marker counts.
#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include "host_sim/error.hpp"
#include "host_sim/io/recording_io.hpp"
#include "host_sim/io/trc.hpp"
#include "trc_lex.hpp"

namespace host_sim::io {
namespace {

std::string where(const std::string& name, std::size_t line) {
  return name + ":" + std::to_string(line) + ": ";
}

// Non-empty trimmed fields (header rows are sometimes padded with doubled or trailing tabs).
std::vector<std::string_view> nonempty(const std::vector<std::string_view>& fields) {
  std::vector<std::string_view> out;
  for (const std::string_view f : fields) {
    const std::string_view t = lex::trim(f);
    if (!t.empty()) {
      out.push_back(t);
    }
  }
  return out;
}

// Number of markers a data row holds: trailing empty fields do not count.
std::size_t row_markers(const std::vector<std::string_view>& fields) {
  std::size_t last = fields.size();
  while (last > 2 && lex::trim(fields[last - 1]).empty()) {
    --last;
  }
  return last <= 2 ? 0 : (last - 2 + 2) / 3;
}

}  // namespace

Recording read_trc_text(std::string_view text, const std::string& name, const TrcReadOptions& opt) {
  const std::vector<lex::Line> lines = lex::split_lines(text);
  std::size_t i = 0;
  while (i < lines.size() && lex::is_blank(lines[i].text)) {
    ++i;
  }
  if (i == lines.size()) {
    throw Error(name + ": empty TRC file");
  }
  Recording r;
  r.format = "trc";

  bool has_path_line = false;
  if (lex::istarts_with(lex::trim(lines[i].text), "PathFileType")) {
    has_path_line = true;
    ++i;
  }
  // The key line: "DataRate CameraRate NumFrames ...". Allow a couple of stray lines before it.
  std::size_t key_line = lines.size();
  for (std::size_t k = i; k < lines.size() && k < i + 3; ++k) {
    if (lex::istarts_with(lex::trim(lines[k].text), "DataRate")) {
      key_line = k;
      break;
    }
  }
  if (key_line == lines.size()) {
    throw Error(name + ": not a TRC file or truncated header: no \"DataRate ...\" key line" +
                (has_path_line ? " after PathFileType" : ""));
  }
  const char delim = lex::guess_delimiter(lines[key_line].text);
  if (key_line + 1 >= lines.size()) {
    throw Error(where(name, lines[key_line].number) +
                "truncated TRC header: the key line has no value line after it");
  }
  std::vector<std::string_view> fields;
  lex::split_fields(lines[key_line].text, delim, fields);
  const std::vector<std::string_view> keys = nonempty(fields);
  lex::split_fields(lines[key_line + 1].text, delim, fields);
  std::vector<std::string_view> values = nonempty(fields);
  if (values.size() != keys.size()) {
    // Positional fallback for a header that has an empty value among its fields.
    std::vector<std::string_view> raw;
    for (const std::string_view f : fields) {
      raw.push_back(lex::trim(f));
    }
    values = raw;
    r.warnings.push_back("header has " + std::to_string(keys.size()) + " keys but " +
                         std::to_string(nonempty(fields).size()) + " values; matched by position");
  }
  std::map<std::string, std::string, std::less<>> header;
  for (std::size_t k = 0; k < keys.size() && k < values.size(); ++k) {
    std::string key(keys[k]);
    std::transform(key.begin(), key.end(), key.begin(), [](char c) {
      return static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    });
    header.emplace(std::move(key), std::string(values[k]));
  }
  auto header_number = [&](const char* key, double& out) {
    const auto it = header.find(key);
    return it != header.end() && lex::parse_number(it->second, out);
  };

  // Names line.
  std::size_t li = key_line + 2;
  if (li >= lines.size() || !lex::istarts_with(lex::trim(lines[li].text), "Frame")) {
    throw Error(where(name, li < lines.size() ? lines[li].number : lines.back().number) +
                "truncated TRC header: expected the \"Frame# Time names...\" line");
  }
  lex::split_fields(lines[li].text, delim, fields);
  std::vector<std::string> names;
  for (std::size_t k = 2; k < fields.size(); ++k) {
    const std::string_view t = lex::trim(fields[k]);
    if (!t.empty()) {
      names.emplace_back(t);
    }
  }
  ++li;
  // Optional coordinate line "X1 Y1 Z1 ...": any non-data line before the rows is header.
  double probe = 0.0;
  auto is_data_row = [&](std::string_view line) {
    lex::split_fields(line, delim, fields);
    return !fields.empty() && lex::parse_number(fields[0], probe);
  };

  std::vector<std::size_t> rows;  // line indices of data rows
  std::size_t widest = 0;
  bool seen_data = false;
  for (; li < lines.size(); ++li) {
    const std::string_view line = lines[li].text;
    if (lex::is_blank(line)) {
      continue;
    }
    if (!is_data_row(line)) {
      if (!seen_data) {
        continue;  // coordinate line, a second blank-ish header line
      }
      throw Error(where(name, lines[li].number) + "expected a data row starting with a frame " +
                  "number, found \"" + std::string(lex::trim(fields[0]).substr(0, 40)) + "\"");
    }
    seen_data = true;
    rows.push_back(li);
    widest = std::max(widest, row_markers(fields));
  }

  // Marker count: the names, unless the rows hold more (then the rows win).
  double declared_markers = -1.0;
  const bool has_declared = header_number("nummarkers", declared_markers);
  std::size_t n = names.size();
  bool cloud = false;
  if (n == 0 && widest > 0) {
    cloud = true;
    r.warnings.push_back("no marker names: unlabeled cloud, " + std::to_string(widest) +
                         " markers (widest row) named *1..*" + std::to_string(widest));
    for (std::size_t k = 0; k < widest; ++k) {
      names.push_back("*" + std::to_string(k + 1));
    }
    n = widest;
  } else if (widest > n) {
    // Motion Analysis appends unlabeled points after the named markers (BTK's Gait.trc): they
    // are not trajectories of any named marker, so the named markers are the recording.
    r.warnings.push_back("rows hold up to " + std::to_string(widest) +
                         " points but the header names " + std::to_string(n) + "; the " +
                         std::to_string(widest - n) + " unnamed extra columns are ignored");
  }
  if (has_declared && static_cast<double>(n) != declared_markers && !cloud) {
    r.warnings.push_back("header NumMarkers " + header.find("nummarkers")->second + " but " +
                         std::to_string(n) + " markers in the names/rows; using " +
                         std::to_string(n));
  }
  if (rows.empty()) {
    r.warnings.push_back("no data rows");
  }
  double declared_frames = -1.0;
  if (header_number("numframes", declared_frames) &&
      declared_frames != static_cast<double>(rows.size())) {
    r.warnings.push_back("header NumFrames " + header.find("numframes")->second + " but " +
                         std::to_string(rows.size()) + " data rows; using the rows");
  }

  // Units.
  double scale = 1.0;
  if (const auto it = header.find("units"); it != header.end() && !it->second.empty()) {
    r.units_original = it->second;
    scale = mm_per_unit(it->second);
    if (scale == 0.0) {
      r.warnings.push_back("unknown Units \"" + it->second + "\"; values taken as mm");
      scale = 1.0;
    }
  } else {
    r.units_original = "mm";
    r.warnings.push_back("no Units in the header; values taken as mm");
  }

  r.names = std::move(names);
  r.resize(rows.size(), n);

  double t_first = 0.0;
  double t_last = 0.0;
  bool have_times = true;
  for (std::size_t f = 0; f < rows.size(); ++f) {
    const lex::Line& line = lines[rows[f]];
    lex::split_fields(line.text, delim, fields);
    if (f == 0) {
      double frame = 1.0;
      (void)lex::parse_number(fields[0], frame);
      r.first_frame = lex::to_frame(frame, name, line.number);
    }
    double t = 0.0;
    if (fields.size() > 1 && lex::parse_number(fields[1], t)) {
      (f == 0 ? t_first : t_last) = t;
    } else {
      have_times = false;
    }
    for (std::size_t m = 0; m < n; ++m) {
      Eigen::Vector3f p;
      if (lex::read_xyz(fields, 2 + 3 * m, opt.zero_is_missing, scale, name, line.number, p)) {
        r.set(f, m, p, SampleState::kMeasured);
      }
    }
  }

  double rate = 0.0;
  if (header_number("datarate", rate) && rate > 0.0) {
    r.rate_hz = rate;
  } else if (header_number("camerarate", rate) && rate > 0.0) {
    r.rate_hz = rate;
    r.warnings.push_back("no usable DataRate; using CameraRate");
  } else if (have_times && rows.size() >= 2 && t_last > t_first) {
    r.rate_hz = static_cast<double>(rows.size() - 1) / (t_last - t_first);
    r.warnings.push_back("no usable DataRate; rate derived from the Time column");
  } else {
    r.rate_hz = 0.0;
    r.warnings.push_back("no usable DataRate; rate unknown (0)");
  }
  return r;
}

Recording read_trc(const std::string& path, const TrcReadOptions& opt) {
  const std::string bytes = read_file_bytes(path);
  return read_trc_text(bytes, path, opt);
}

}  // namespace host_sim::io
