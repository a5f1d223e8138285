// TRC (Motion Analysis track row column; OpenSim's dialect) reader and writer.
// Callers: recording_io (format dispatch), `gapless info/convert`, the filter/fill/engine commands,
// tests. Cost: linear in the file size; the whole text is held in memory while reading.
// Units: Recording positions are mm; the file's Units value is kept in units_original and the
// values are scaled on read. The writer always writes mm.
//
// Reader accepts: tab or comma delimiters, CRLF/LF/CR line ends, exponent notation, missing
// samples as empty cells, NaN tokens in any spelling (with surrounding spaces), trailing fields
// left off, and exact 0,0,0 (unless zero_is_missing is false); doubled delimiters in the header
// value row; header counts that disagree with the rows (the rows win, one warning each);
// unlabeled clouds (NumMarkers 0, rows of varying width: markers = widest row, named *1..*n).
// It rejects (host_sim::Error naming the file and the reason) empty and truncated headers and
// cells that are not numbers. TRC has no "filled" state: every sample read is kMeasured.
#pragma once

#include <string>
#include <string_view>

#include "host_sim/recording.hpp"

namespace host_sim::io {

struct TrcReadOptions {
  bool zero_is_missing = true;  // exact 0,0,0 = missing (test_walking.trc, Hamner's zero marker)
};

[[nodiscard]] Recording read_trc(const std::string& path, const TrcReadOptions& opt = {});
[[nodiscard]] Recording read_trc_text(std::string_view text, const std::string& name_for_errors,
                                      const TrcReadOptions& opt = {});

/// Strict OpenSim dialect: PathFileType line, the eight keys, values, names (each followed by
/// two empty fields), X1 Y1 Z1 ... numbered 1..n, a blank line, rows of 2 + 3n fields with empty
/// cells for missing samples (never "NaN"). Filled samples are written as ordinary values.
void write_trc(const Recording& r, const std::string& path);
[[nodiscard]] std::string write_trc_text(const Recording& r,
                                         const std::string& file_name = "gapless.trc");

}  // namespace host_sim::io
