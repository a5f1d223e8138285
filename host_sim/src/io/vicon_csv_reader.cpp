// Vicon Nexus CSV export reader. A Nexus CSV holds several sections (Devices, Joints, Model
// Outputs, Segments, Trajectories), each: title line, rate line, names line, column line, units
// line, rows; sections end at a blank line. Only "Trajectories" is read.
#include <cmath>
#include <string>

#include "host_sim/error.hpp"
#include "host_sim/io/recording_io.hpp"
#include "host_sim/io/text_formats.hpp"
#include "trc_lex.hpp"

namespace host_sim::io {

Recording read_vicon_csv_text(std::string_view text, const std::string& name,
                              const TextReadOptions& opt) {
  const std::vector<lex::Line> lines = lex::split_lines(text);
  std::vector<std::string_view> fields;
  std::size_t title = lines.size();
  char delim = ',';
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const char d = lex::guess_delimiter(lines[i].text);
    lex::split_fields(lines[i].text, d, fields);
    if (lex::iequals(lex::trim(fields[0]), "Trajectories")) {
      title = i;
      delim = d;
      break;
    }
  }
  if (title == lines.size()) {
    throw Error(name + ": not a Vicon Nexus CSV export: no \"Trajectories\" section");
  }
  auto line_at = [&](std::size_t i, const char* what) -> const lex::Line& {
    if (i >= lines.size()) {
      throw Error(name + ": Trajectories section truncated: no " + what + " line");
    }
    return lines[i];
  };
  // A bare "Trajectories" title has no delimiter in it: take it from the column line.
  if (title + 3 < lines.size()) {
    delim = lex::guess_delimiter(lines[title + 3].text);
  }
  Recording r;
  r.format = "vicon-csv";
  r.vendor = "Vicon Nexus";

  const lex::Line& rate_line = line_at(title + 1, "rate");
  lex::split_fields(rate_line.text, delim, fields);
  double rate = 0.0;
  if (!lex::parse_number(fields[0], rate) || rate <= 0.0) {
    throw Error(name + ":" + std::to_string(rate_line.number) +
                ": expected the frame rate after \"Trajectories\"");
  }
  r.rate_hz = rate;

  const lex::Line& names_line = line_at(title + 2, "marker names");
  lex::split_fields(names_line.text, delim, fields);
  std::vector<std::size_t> first_col;  // x column of each marker
  for (std::size_t c = 2; c < fields.size(); ++c) {
    const std::string_view t = lex::trim(fields[c]);
    if (!t.empty()) {
      r.names.emplace_back(t);
      first_col.push_back(c);
    }
  }
  const lex::Line& cols_line = line_at(title + 3, "Frame,Sub Frame,X,Y,Z");
  lex::split_fields(cols_line.text, delim, fields);
  if (!lex::istarts_with(lex::trim(fields[0]), "Frame")) {
    throw Error(name + ":" + std::to_string(cols_line.number) +
                ": expected the \"Frame,Sub Frame,X,Y,Z...\" line");
  }
  std::size_t data = title + 4;
  double scale = 1.0;
  r.units_original = "mm";
  if (data < lines.size()) {
    lex::split_fields(lines[data].text, delim, fields);
    double probe = 0.0;
    if (!lex::parse_number(fields[0], probe)) {  // the units line (absent in some old exports)
      for (std::size_t c = 2; c < fields.size(); ++c) {
        const std::string_view t = lex::trim(fields[c]);
        if (!t.empty()) {
          r.units_original = std::string(t);
          break;
        }
      }
      scale = mm_per_unit(r.units_original);
      if (scale == 0.0) {
        r.warnings.push_back("unknown units \"" + r.units_original + "\"; values taken as mm");
        scale = 1.0;
      }
      ++data;
    } else {
      r.warnings.push_back("no units line; values taken as mm");
    }
  }
  std::size_t end = data;
  double probe = 0.0;
  while (end < lines.size() && !lex::is_blank(lines[end].text)) {
    lex::split_fields(lines[end].text, delim, fields);
    if (!lex::parse_number(fields[0], probe)) {
      break;  // the next section's title
    }
    ++end;
  }
  const std::size_t frames = end - data;
  const std::size_t n = r.names.size();
  r.resize(frames, n);
  for (std::size_t f = 0; f < frames; ++f) {
    const lex::Line& line = lines[data + f];
    lex::split_fields(line.text, delim, fields);
    if (f == 0) {
      double frame = 1.0;
      (void)lex::parse_number(fields[0], frame);
      r.first_frame = lex::to_frame(frame, name, line.number);
    }
    for (std::size_t m = 0; m < n; ++m) {
      Eigen::Vector3f p;
      if (lex::read_xyz(fields, first_col[m], opt.zero_is_missing, scale, name, line.number, p)) {
        r.set(f, m, p, SampleState::kMeasured);
      }
    }
  }
  if (frames == 0) {
    r.warnings.push_back("Trajectories section has no rows");
  }
  return r;
}

Recording read_vicon_csv(const std::string& path, const TextReadOptions& opt) {
  const std::string bytes = read_file_bytes(path);
  return read_vicon_csv_text(bytes, path, opt);
}

}  // namespace host_sim::io
