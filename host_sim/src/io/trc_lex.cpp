#include "trc_lex.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <system_error>

#include "host_sim/error.hpp"

namespace host_sim::io::lex {

std::vector<Line> split_lines(std::string_view text) {
  if (text.size() >= 3 && static_cast<unsigned char>(text[0]) == 0xEF &&
      static_cast<unsigned char>(text[1]) == 0xBB && static_cast<unsigned char>(text[2]) == 0xBF) {
    text.remove_prefix(3);
  }
  std::vector<Line> lines;
  std::size_t start = 0;
  std::size_t number = 1;
  const std::size_t n = text.size();
  for (std::size_t i = 0; i < n; ++i) {
    const char c = text[i];
    if (c != '\n' && c != '\r') {
      continue;
    }
    lines.push_back(Line{text.substr(start, i - start), number++});
    if (c == '\r' && i + 1 < n && text[i + 1] == '\n') {
      ++i;
    }
    start = i + 1;
  }
  if (start < n) {
    lines.push_back(Line{text.substr(start), number});
  }
  return lines;
}

void split_fields(std::string_view line, char delim, std::vector<std::string_view>& out) {
  out.clear();
  std::size_t start = 0;
  for (;;) {
    const std::size_t pos = line.find(delim, start);
    if (pos == std::string_view::npos) {
      out.push_back(line.substr(start));
      return;
    }
    out.push_back(line.substr(start, pos - start));
    start = pos + 1;
  }
}

namespace {
bool is_space(char c) noexcept {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f';
}
char lower(char c) noexcept {
  return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c;
}
}  // namespace

std::string_view trim(std::string_view s) noexcept {
  while (!s.empty() && is_space(s.front())) {
    s.remove_prefix(1);
  }
  while (!s.empty() && is_space(s.back())) {
    s.remove_suffix(1);
  }
  return s;
}

bool is_blank(std::string_view line) noexcept {
  for (const char c : line) {
    if (!is_space(c) && c != ',' && c != ';') {
      return false;
    }
  }
  return true;
}

bool iequals(std::string_view a, std::string_view b) noexcept {
  if (a.size() != b.size()) {
    return false;
  }
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (lower(a[i]) != lower(b[i])) {
      return false;
    }
  }
  return true;
}

bool istarts_with(std::string_view s, std::string_view prefix) noexcept {
  return s.size() >= prefix.size() && iequals(s.substr(0, prefix.size()), prefix);
}

bool parse_number(std::string_view field, double& value) noexcept {
  std::string_view s = trim(field);
  if (!s.empty() && s.front() == '+') {
    s.remove_prefix(1);
  }
  if (s.empty()) {
    return false;
  }
  // from_chars also takes "nan"/"inf"; positions and header numbers must be finite.
  const char* first = s.data();
  const char* last = s.data() + s.size();
  const auto res = std::from_chars(first, last, value);
  return res.ec == std::errc() && res.ptr == last && std::isfinite(value);
}

Cell parse_cell(std::string_view field, double& value) noexcept {
  std::string_view s = trim(field);
  if (s.empty()) {
    return Cell::kEmpty;
  }
  std::string_view body = s;
  if (body.front() == '-' || body.front() == '+') {
    body.remove_prefix(1);
  }
  if (istarts_with(body, "nan") && (body.size() == 3 || (body[3] == '(' && body.back() == ')'))) {
    return Cell::kNaN;
  }
  if (iequals(body, "inf") || iequals(body, "infinity") || iequals(body, "1.#inf") ||
      iequals(body, "1.#ind") || iequals(body, "1.#qnan")) {
    return Cell::kNaN;
  }
  return parse_number(s, value) ? Cell::kNumber : Cell::kBad;
}

void append_float(std::string& out, float v) {
  std::array<char, 128> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v, std::chars_format::fixed);
  if (res.ec != std::errc()) {
    out += "0";
    return;
  }
  out.append(buf.data(), res.ptr);
}

void append_double(std::string& out, double v) {
  std::array<char, 400> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v, std::chars_format::fixed);
  if (res.ec != std::errc()) {
    out += "0";
    return;
  }
  out.append(buf.data(), res.ptr);
}

bool read_xyz(const std::vector<std::string_view>& fields, std::size_t c0, bool zero_is_missing,
              double scale, const std::string& name, std::size_t line, Eigen::Vector3f& out) {
  double v[3] = {0.0, 0.0, 0.0};
  bool ok = true;
  for (std::size_t a = 0; a < 3; ++a) {
    if (c0 + a >= fields.size()) {
      ok = false;
      continue;
    }
    const Cell cell = parse_cell(fields[c0 + a], v[a]);
    if (cell == Cell::kBad) {
      throw Error(name + ":" + std::to_string(line) + ": field " + std::to_string(c0 + a + 1) +
                  " is not a number: \"" + std::string(trim(fields[c0 + a]).substr(0, 40)) + "\"");
    }
    ok = ok && cell == Cell::kNumber;
  }
  if (!ok || (zero_is_missing && v[0] == 0.0 && v[1] == 0.0 && v[2] == 0.0)) {
    return false;
  }
  for (const double x : v) {
    // A double beyond float range cannot be converted (undefined behaviour); it is no position.
    if (std::abs(x * scale) > 1e30) {
      throw Error(name + ":" + std::to_string(line) + ": coordinate " + std::to_string(x) +
                  " is out of range");
    }
  }
  out = Eigen::Vector3f(static_cast<float>(v[0] * scale), static_cast<float>(v[1] * scale),
                        static_cast<float>(v[2] * scale));
  return true;
}

std::int64_t to_frame(double v, const std::string& name, std::size_t line) {
  if (!(std::abs(v) <= 1e12)) {
    throw Error(name + ":" + std::to_string(line) + ": frame number " + std::to_string(v) +
                " is out of range");
  }
  return static_cast<std::int64_t>(std::llround(v));
}

char guess_delimiter(std::string_view line) noexcept {
  if (line.find('\t') != std::string_view::npos) {
    return '\t';
  }
  if (line.find(',') != std::string_view::npos) {
    return ',';
  }
  if (line.find(';') != std::string_view::npos) {
    return ';';
  }
  return '\t';
}

}  // namespace host_sim::io::lex
