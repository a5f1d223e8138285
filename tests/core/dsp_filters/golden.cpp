#include "golden.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace dsp_golden {

std::vector<Line> read(const std::string& name) {
  const std::string path = std::string(GAPLESS_DSP_GOLDEN_DIR) + "/" + name;
  std::ifstream in(path);
  if (!in) {
    throw std::runtime_error("cannot open golden file " + path);
  }
  std::vector<Line> lines;
  std::string s;
  while (std::getline(in, s)) {
    if (s.empty() || s[0] == '#') {
      continue;
    }
    std::istringstream ss(s);
    Line l;
    std::string t;
    while (ss >> t) {
      l.tok.push_back(t);
    }
    lines.push_back(std::move(l));
  }
  return lines;
}

const std::map<std::string, Signal>& signals() {
  static const std::map<std::string, Signal> all = [] {
    std::map<std::string, Signal> m;
    for (Line& l : read("signals.txt")) {
      const std::string name = l.str();
      Signal s;
      s.rate_hz = l.num();
      s.x = l.nums(l.count());
      m[name] = std::move(s);
    }
    return m;
  }();
  return all;
}

double max_rel_to_range(const std::vector<double>& a, const std::vector<double>& b,
                        const std::vector<double>& scale) {
  const std::vector<double>& ref = scale.empty() ? b : scale;
  const auto [lo, hi] = std::minmax_element(ref.begin(), ref.end());
  // A constant reference (a step's flat part) is compared relative to its level instead.
  double range = *hi - *lo;
  if (!(range > 0.0)) {
    range = std::max(std::abs(*hi), std::abs(*lo));
  }
  if (!(range > 0.0)) {
    range = 1.0;
  }
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) {
    worst = std::max(worst, std::abs(a[i] - b[i]) / range);
  }
  return a.size() == b.size() ? worst : std::numeric_limits<double>::infinity();
}

}  // namespace dsp_golden
