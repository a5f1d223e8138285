// Readers for the text exports other than TRC (Vicon Nexus CSV, Qualisys TSV, headerless numeric
// CSV) and the wide CSV writer/reader. Callers: recording_io (format dispatch), commands, tests.
// Cost: linear in the file size; the whole text is held in memory while reading.
// Units: Recording positions are mm (Vicon's units line is honoured; QTM and headerless CSV
// are taken as mm). Missing: empty cells, NaN in any spelling, and exact 0,0,0 unless
// zero_is_missing is false. None of these formats holds a "filled" state: samples are kMeasured.
#pragma once

#include <string>
#include <string_view>

#include "host_sim/recording.hpp"

namespace host_sim::io {

struct TextReadOptions {
  bool zero_is_missing = true;
};

/// Vicon Nexus CSV export: the "Trajectories" section (title line, rate line, subject:marker
/// names every three columns, X/Y/Z line, units line, rows "Frame,Sub Frame,x,y,z,...").
/// Reading stops at the next section title or blank line. Names are kept as written
/// ("subject:marker").
[[nodiscard]] Recording read_vicon_csv(const std::string& path, const TextReadOptions& opt = {});
[[nodiscard]] Recording read_vicon_csv_text(std::string_view text, const std::string& name,
                                            const TextReadOptions& opt = {});

/// Qualisys Track Manager TSV export: key/value header lines (NO_OF_FRAMES, FREQUENCY,
/// NO_OF_MARKERS, MARKER_NAMES, TRAJECTORY_TYPES, ...), an optional column header line
/// ("Frame Time name X ..."), then rows with or without the Frame/Time columns.
[[nodiscard]] Recording read_qualisys_tsv(const std::string& path, const TextReadOptions& opt = {});
[[nodiscard]] Recording read_qualisys_tsv_text(std::string_view text, const std::string& name,
                                               const TextReadOptions& opt = {});

/// Headerless numeric CSV (rows of x,y,z per marker, e.g. MoGapFill's gait-raw.csv): rate 0
/// (unknown, with a warning), names M1..Mn, units taken as mm, first frame 1.
[[nodiscard]] Recording read_headerless_csv_text(std::string_view text, const std::string& name,
                                                 const TextReadOptions& opt = {});

/// Wide CSV: header "Frame,Time,<name>_X,<name>_Y,<name>_Z,...", then one row per frame, mm,
/// empty cells for missing samples. Names with commas or quotes are quoted (RFC 4180).
void write_wide_csv(const Recording& r, const std::string& path);
[[nodiscard]] std::string write_wide_csv_text(const Recording& r);
/// Reads what write_wide_csv writes; the rate comes from the Time column (0 + warning if it
/// cannot be derived).
[[nodiscard]] Recording read_wide_csv_text(std::string_view text, const std::string& name,
                                           const TextReadOptions& opt = {});

}  // namespace host_sim::io
