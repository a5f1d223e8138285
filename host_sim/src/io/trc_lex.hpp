// Line/field lexing and number formatting shared by the text readers and writers (TRC, Vicon CSV,
// Qualisys TSV, wide and headerless CSV). Private to host_sim/src/io.
// Callers: trc_reader.cpp, trc_writer.cpp, vicon_csv_reader.cpp, qualisys_tsv_reader.cpp,
// wide_csv.cpp, recording_io.cpp. Cost: linear in the text; views point into the caller's text
// (no copies), so the text must outlive them. Units: none (numbers are passed through).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace host_sim::io::lex {

struct Line {
  std::string_view text;   // without the line terminator
  std::size_t number = 0;  // 1-based, for error messages
};

/// Splits on "\n", "\r\n" and lone "\r"; drops a leading UTF-8 byte-order mark.
[[nodiscard]] std::vector<Line> split_lines(std::string_view text);

/// Splits one line on `delim` (every delimiter separates, so doubled delimiters give empty
/// fields). `out` is reused to avoid reallocating per line.
void split_fields(std::string_view line, char delim, std::vector<std::string_view>& out);

/// Strips spaces, tabs, CR and other ASCII whitespace at both ends.
[[nodiscard]] std::string_view trim(std::string_view s) noexcept;

/// True when every field of the line is empty after trimming.
[[nodiscard]] bool is_blank(std::string_view line) noexcept;

[[nodiscard]] bool iequals(std::string_view a, std::string_view b) noexcept;
[[nodiscard]] bool istarts_with(std::string_view s, std::string_view prefix) noexcept;

enum class Cell : unsigned char { kNumber, kEmpty, kNaN, kBad };

/// Classifies a trimmed-or-not field: empty, a NaN token in any spelling ("NaN", "nan", "-nan",
/// "NAN", "nan(...)", " NaN "), a finite number (leading '+', exponent notation accepted; inf
/// counts as NaN: no position is infinite), or garbage.
[[nodiscard]] Cell parse_cell(std::string_view field, double& value) noexcept;

/// Parses a whole field as a finite number; false for anything else.
[[nodiscard]] bool parse_number(std::string_view field, double& value) noexcept;

/// Appends the shortest fixed-notation text that reads back as exactly `v`.
void append_float(std::string& out, float v);
void append_double(std::string& out, double v);

/// Reads x, y, z from fields[c0..c0+2] scaled by `scale`; false when the sample is missing
/// (a field absent, empty or NaN, or exact 0,0,0 with zero_is_missing). Throws host_sim::Error
/// "name:line: field k is not a number" on garbage.
[[nodiscard]] bool read_xyz(const std::vector<std::string_view>& fields, std::size_t c0,
                            bool zero_is_missing, double scale, const std::string& name,
                            std::size_t line, Eigen::Vector3f& out);

/// A frame-number field as an integer; host_sim::Error when beyond +-1e12 (so that
/// first_frame + index can never overflow).
[[nodiscard]] std::int64_t to_frame(double v, const std::string& name, std::size_t line);

/// Delimiter guess for one line: tab if it has one, else comma, else semicolon, else tab.
[[nodiscard]] char guess_delimiter(std::string_view line) noexcept;

}  // namespace host_sim::io::lex
