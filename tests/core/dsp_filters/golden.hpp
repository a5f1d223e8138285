// Reader of the SciPy golden vectors in golden/ (written by scripts/gen_golden_dsp.py): one case
// per line, whitespace-separated tokens, '#' comments. Test code only (may allocate).
#pragma once

#include <cstddef>
#include <map>
#include <string>
#include <vector>

namespace dsp_golden {

struct Line {
  std::vector<std::string> tok;
  std::size_t pos = 0;
  std::string str() { return tok.at(pos++); }
  double num() { return std::stod(tok.at(pos++)); }
  std::size_t count() { return static_cast<std::size_t>(std::stoul(tok.at(pos++))); }
  std::vector<double> nums(std::size_t n) {
    std::vector<double> v(n);
    for (double& x : v) {
      x = num();
    }
    return v;
  }
  [[nodiscard]] bool done() const { return pos == tok.size(); }
};

/// All non-comment lines of golden/<name>; throws std::runtime_error when the file is missing.
std::vector<Line> read(const std::string& name);

struct Signal {
  double rate_hz = 0.0;
  std::vector<double> x;
};
/// golden/signals.txt by name.
const std::map<std::string, Signal>& signals();

/// max |a - b| / range(scale) (scale's level when it is constant; scale defaults to b).
/// Filter tests pass the input signal as scale: "relative to the signal range".
double max_rel_to_range(const std::vector<double>& a, const std::vector<double>& b,
                        const std::vector<double>& scale = {});

}  // namespace dsp_golden
