// Wide CSV: one row per frame, the layout spreadsheets and pandas read directly.
#include <algorithm>
#include <cmath>
#include <string>

#include "host_sim/error.hpp"
#include "host_sim/io/recording_io.hpp"
#include "host_sim/io/text_formats.hpp"
#include "trc_lex.hpp"

namespace host_sim::io {
namespace {

void append_csv_field(std::string& out, const std::string& raw) {
  std::string s = raw;
  for (char& c : s) {
    c = (c == '\r' || c == '\n') ? ' ' : c;  // the reader is line-based
  }
  if (s.find_first_of(",\"\r\n") == std::string::npos) {
    out += s;
    return;
  }
  out += '"';
  for (const char c : s) {
    if (c == '"') {
      out += '"';
    }
    out += c;
  }
  out += '"';
}

// RFC 4180 split of one header line (quoted fields may hold commas and doubled quotes).
std::vector<std::string> split_quoted(std::string_view line) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cur += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        cur += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

}  // namespace

std::string write_wide_csv_text(const Recording& r) {
  const std::size_t n = r.marker_count();
  const std::size_t frames = r.frame_count();
  std::string out;
  out.reserve(64 + 24 * n + frames * (16 + n * 30));
  out += "Frame,Time";
  for (std::size_t m = 0; m < n; ++m) {
    const std::string& nm = m < r.names.size() ? r.names[m] : std::string();
    for (const char* axis : {"_X", "_Y", "_Z"}) {
      out += ',';
      append_csv_field(out, nm + axis);
    }
  }
  out += '\n';
  for (std::size_t f = 0; f < frames; ++f) {
    out += std::to_string(r.first_frame + static_cast<std::int64_t>(f));
    out += ',';
    lex::append_double(out, r.time_s(f));
    for (std::size_t m = 0; m < n; ++m) {
      if (!r.has(f, m)) {
        out += ",,,";
        continue;
      }
      const std::size_t i = 3 * r.index(f, m);
      for (std::size_t a = 0; a < 3; ++a) {
        out += ',';
        lex::append_float(out, r.xyz_mm[i + a]);
      }
    }
    out += '\n';
  }
  return out;
}

void write_wide_csv(const Recording& r, const std::string& path) {
  write_file_bytes(path, write_wide_csv_text(r));
}

Recording read_wide_csv_text(std::string_view text, const std::string& name,
                             const TextReadOptions& opt) {
  const std::vector<lex::Line> lines = lex::split_lines(text);
  std::size_t i = 0;
  while (i < lines.size() && lex::is_blank(lines[i].text)) {
    ++i;
  }
  if (i == lines.size()) {
    throw Error(name + ": empty CSV file");
  }
  const std::vector<std::string> head = split_quoted(lines[i].text);
  if (head.size() < 2 || !lex::iequals(lex::trim(head[0]), "Frame") ||
      !lex::iequals(lex::trim(head[1]), "Time")) {
    throw Error(name + ":" + std::to_string(lines[i].number) +
                ": not a wide CSV: the header must start with \"Frame,Time\"");
  }
  Recording r;
  r.format = "wide-csv";
  r.units_original = "mm";
  std::vector<std::string> names;
  for (std::size_t c = 2; c < head.size(); c += 3) {
    std::string nm = head[c];
    if (nm.size() >= 2 && nm[nm.size() - 2] == '_' && (nm.back() == 'X' || nm.back() == 'x')) {
      nm.resize(nm.size() - 2);
    }
    names.push_back(nm);
  }
  if ((head.size() - 2) % 3 != 0) {
    r.warnings.push_back("header has " + std::to_string(head.size() - 2) +
                         " coordinate columns, not a multiple of 3");
  }
  std::vector<std::size_t> rows;
  for (std::size_t k = i + 1; k < lines.size(); ++k) {
    if (!lex::is_blank(lines[k].text)) {
      rows.push_back(k);
    }
  }
  const std::size_t n = names.size();
  r.names = std::move(names);
  r.resize(rows.size(), n);
  std::vector<std::string_view> fields;
  double t_first = 0.0;
  double t_last = 0.0;
  for (std::size_t f = 0; f < rows.size(); ++f) {
    const lex::Line& line = lines[rows[f]];
    lex::split_fields(line.text, ',', fields);
    double frame = 0.0;
    if (!lex::parse_number(fields[0], frame)) {
      throw Error(name + ":" + std::to_string(line.number) + ": frame number is not a number");
    }
    if (f == 0) {
      r.first_frame = lex::to_frame(frame, name, line.number);
    }
    double t = 0.0;
    if (fields.size() > 1 && lex::parse_number(fields[1], t)) {
      (f == 0 ? t_first : t_last) = t;
    }
    for (std::size_t m = 0; m < n; ++m) {
      Eigen::Vector3f p;
      if (lex::read_xyz(fields, 2 + 3 * m, opt.zero_is_missing, 1.0, name, line.number, p)) {
        r.set(f, m, p, SampleState::kMeasured);
      }
    }
  }
  if (rows.size() >= 2 && t_last > t_first) {
    r.rate_hz = static_cast<double>(rows.size() - 1) / (t_last - t_first);
  } else {
    r.warnings.push_back("rate cannot be derived from the Time column; rate unknown (0)");
  }
  return r;
}

}  // namespace host_sim::io
