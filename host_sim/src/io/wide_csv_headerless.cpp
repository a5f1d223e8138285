// Headerless numeric CSV: rows of x,y,z per marker and nothing else (MoGapFill's gait-raw.csv).
// No rate, no names, no units: rate 0 (unknown), M1..Mn, mm, each said once in the warnings.
#include <algorithm>
#include <string>

#include "host_sim/error.hpp"
#include "host_sim/io/text_formats.hpp"
#include "trc_lex.hpp"

namespace host_sim::io {

Recording read_headerless_csv_text(std::string_view text, const std::string& name,
                                   const TextReadOptions& opt) {
  const std::vector<lex::Line> lines = lex::split_lines(text);
  std::vector<std::size_t> rows;
  for (std::size_t k = 0; k < lines.size(); ++k) {
    if (!lex::is_blank(lines[k].text)) {
      rows.push_back(k);
    }
  }
  if (rows.empty()) {
    throw Error(name + ": empty CSV file");
  }
  const char delim = lex::guess_delimiter(lines[rows[0]].text);
  std::vector<std::string_view> fields;
  std::size_t widest = 0;
  for (const std::size_t k : rows) {
    lex::split_fields(lines[k].text, delim, fields);
    std::size_t w = fields.size();
    while (w > 0 && lex::trim(fields[w - 1]).empty()) {
      --w;
    }
    widest = std::max(widest, w);
  }
  Recording r;
  r.format = "csv";
  r.units_original = "mm";
  const std::size_t n = (widest + 2) / 3;
  if (widest % 3 != 0) {
    r.warnings.push_back("widest row has " + std::to_string(widest) +
                         " fields, not a multiple of 3; the last marker is incomplete");
  }
  r.warnings.push_back("headerless CSV: rate unknown (0), markers named M1..M" + std::to_string(n) +
                       ", units taken as mm");
  for (std::size_t m = 0; m < n; ++m) {
    r.names.push_back("M" + std::to_string(m + 1));
  }
  r.resize(rows.size(), n);
  for (std::size_t f = 0; f < rows.size(); ++f) {
    const lex::Line& line = lines[rows[f]];
    lex::split_fields(line.text, delim, fields);
    for (std::size_t m = 0; m < n; ++m) {
      Eigen::Vector3f p;
      if (lex::read_xyz(fields, 3 * m, opt.zero_is_missing, 1.0, name, line.number, p)) {
        r.set(f, m, p, SampleState::kMeasured);
      }
    }
  }
  return r;
}

}  // namespace host_sim::io
