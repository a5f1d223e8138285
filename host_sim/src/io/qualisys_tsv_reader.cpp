// Qualisys Track Manager TSV (3D) export reader. The header is KEY<TAB>value lines; QTM 2.x
// wrote rows of bare X Y Z triples, later versions add a column header line and Frame/Time
// columns. Missing samples: 0.000 triples (older exports), empty cells or NaN.
#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include "host_sim/error.hpp"
#include "host_sim/io/recording_io.hpp"
#include "host_sim/io/text_formats.hpp"
#include "trc_lex.hpp"

namespace host_sim::io {
namespace {

bool is_key(std::string_view s) {
  if (s.empty()) {
    return false;
  }
  for (const char c : s) {
    if (!((c >= 'A' && c <= 'Z') || c == '_' || (c >= '0' && c <= '9'))) {
      return false;
    }
  }
  return s.front() >= 'A' && s.front() <= 'Z';
}

}  // namespace

Recording read_qualisys_tsv_text(std::string_view text, const std::string& name,
                                 const TextReadOptions& opt) {
  const std::vector<lex::Line> lines = lex::split_lines(text);
  std::vector<std::string_view> fields;
  std::map<std::string, std::vector<std::string>, std::less<>> header;
  std::size_t i = 0;
  for (; i < lines.size(); ++i) {
    if (lex::is_blank(lines[i].text)) {
      continue;
    }
    lex::split_fields(lines[i].text, '\t', fields);
    const std::string_view key = lex::trim(fields[0]);
    if (!is_key(key)) {
      break;
    }
    std::vector<std::string> vals;
    for (std::size_t k = 1; k < fields.size(); ++k) {
      vals.emplace_back(lex::trim(fields[k]));
    }
    while (!vals.empty() && vals.back().empty()) {
      vals.pop_back();
    }
    header[std::string(key)] = std::move(vals);
  }
  if (header.find("NO_OF_FRAMES") == header.end()) {
    throw Error(name + ": not a Qualisys TSV export: no NO_OF_FRAMES header line");
  }
  auto number = [&](const char* key, double& out) {
    const auto it = header.find(key);
    return it != header.end() && !it->second.empty() && lex::parse_number(it->second[0], out);
  };
  Recording r;
  r.format = "qualisys-tsv";
  r.vendor = "Qualisys Track Manager";
  r.units_original = "mm";
  double rate = 0.0;
  if (number("FREQUENCY", rate) && rate > 0.0) {
    r.rate_hz = rate;
  } else {
    r.warnings.push_back("no usable FREQUENCY; rate unknown (0)");
  }
  std::vector<std::string> names;
  if (const auto it = header.find("MARKER_NAMES"); it != header.end()) {
    names = it->second;
  }
  double declared = -1.0;
  if (number("NO_OF_MARKERS", declared) && declared != static_cast<double>(names.size())) {
    r.warnings.push_back("NO_OF_MARKERS " + header["NO_OF_MARKERS"][0] + " but " +
                         std::to_string(names.size()) + " MARKER_NAMES");
  }
  if (const auto it = header.find("DATA_INCLUDED");
      it != header.end() && !it->second.empty() && it->second[0] != "3D") {
    throw Error(name + ": Qualisys TSV holds \"" + it->second[0] + "\" data, only 3D is read");
  }

  // Optional column header line ("Frame Time LASI X ...").
  std::size_t offset = 0;  // columns before the first X
  bool have_frame_col = false;
  if (i < lines.size()) {
    lex::split_fields(lines[i].text, '\t', fields);
    double probe = 0.0;
    if (!lex::parse_number(fields[0], probe) && !lex::trim(fields[0]).empty()) {
      for (std::size_t c = 0; c < fields.size(); ++c) {
        const std::string_view t = lex::trim(fields[c]);
        if (t.size() >= 2 && (t.back() == 'X' || t.back() == 'x') && t[t.size() - 2] == ' ') {
          offset = c;
          break;
        }
      }
      have_frame_col = lex::iequals(lex::trim(fields[0]), "Frame");
      if (offset == 0 && have_frame_col) {
        offset = 2;
      }
      ++i;
    }
  }
  std::vector<std::size_t> rows;
  std::size_t widest = 0;
  for (std::size_t k = i; k < lines.size(); ++k) {
    if (lex::is_blank(lines[k].text)) {
      continue;
    }
    rows.push_back(k);
    lex::split_fields(lines[k].text, '\t', fields);
    widest = std::max(widest, fields.size());
  }
  // Without a column header: Frame/Time columns are present when the width is 3n + 2.
  if (offset == 0 && !names.empty() && widest >= 3 * names.size() + 2) {
    offset = 2;
    have_frame_col = true;
  }
  std::size_t n = names.size();
  if (n == 0 && widest > offset) {
    n = (widest - offset) / 3;
    for (std::size_t m = 0; m < n; ++m) {
      names.push_back("M" + std::to_string(m + 1));
    }
    r.warnings.push_back("no MARKER_NAMES; markers named M1..M" + std::to_string(n));
  }
  double declared_frames = -1.0;
  if (number("NO_OF_FRAMES", declared_frames) &&
      declared_frames != static_cast<double>(rows.size())) {
    r.warnings.push_back("NO_OF_FRAMES " + header["NO_OF_FRAMES"][0] + " but " +
                         std::to_string(rows.size()) + " rows; using the rows");
  }
  r.names = std::move(names);
  r.resize(rows.size(), n);
  for (std::size_t f = 0; f < rows.size(); ++f) {
    const lex::Line& line = lines[rows[f]];
    lex::split_fields(line.text, '\t', fields);
    if (f == 0 && have_frame_col) {
      double frame = 1.0;
      (void)lex::parse_number(fields[0], frame);
      r.first_frame = lex::to_frame(frame, name, line.number);
    }
    for (std::size_t m = 0; m < n; ++m) {
      Eigen::Vector3f p;
      if (lex::read_xyz(fields, offset + 3 * m, opt.zero_is_missing, 1.0, name, line.number, p)) {
        r.set(f, m, p, SampleState::kMeasured);
      }
    }
  }
  return r;
}

Recording read_qualisys_tsv(const std::string& path, const TextReadOptions& opt) {
  const std::string bytes = read_file_bytes(path);
  return read_qualisys_tsv_text(bytes, path, opt);
}

}  // namespace host_sim::io
