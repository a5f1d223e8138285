#include "host_sim/recording.hpp"

#include <algorithm>
#include <cctype>

#include "host_sim/error.hpp"

namespace host_sim {

const char* to_string(SampleState s) noexcept {
  switch (s) {
    case SampleState::kMissing:
      return "missing";
    case SampleState::kMeasured:
      return "measured";
    case SampleState::kFilled:
      return "filled";
  }
  return "unknown";
}

void Recording::resize(std::size_t frames, std::size_t markers) {
  frames_ = frames;
  markers_ = markers;
  const std::size_t n = frames * markers;
  xyz_mm.assign(3 * n, 0.0F);
  states.assign(n, SampleState::kMissing);
  residual_mm.assign(n, -1.0F);
  camera_mask.assign(n, 0);
  if (names.size() != markers) {
    names.resize(markers);
  }
}

void Recording::set(std::size_t f, std::size_t m, const Eigen::Vector3f& p_mm, SampleState s,
                    float residual) noexcept {
  const std::size_t i = index(f, m);
  if (s == SampleState::kMissing) {
    set_missing(f, m);
    return;
  }
  xyz_mm[3 * i] = p_mm.x();
  xyz_mm[3 * i + 1] = p_mm.y();
  xyz_mm[3 * i + 2] = p_mm.z();
  states[i] = s;
  residual_mm[i] = residual;
}

void Recording::set_missing(std::size_t f, std::size_t m) noexcept {
  const std::size_t i = index(f, m);
  xyz_mm[3 * i] = 0.0F;
  xyz_mm[3 * i + 1] = 0.0F;
  xyz_mm[3 * i + 2] = 0.0F;
  states[i] = SampleState::kMissing;
  residual_mm[i] = -1.0F;
  camera_mask[i] = 0;
}

std::ptrdiff_t Recording::find(const std::string& name) const noexcept {
  const auto it = std::find(names.begin(), names.end(), name);
  return it == names.end() ? -1 : it - names.begin();
}

double mm_per_unit(const std::string& unit) noexcept {
  std::string u;
  for (char c : unit) {
    if (!std::isspace(static_cast<unsigned char>(c))) {
      u.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
    }
  }
  if (u == "mm" || u == "millimeters" || u == "millimetres") {
    return 1.0;
  }
  if (u == "cm" || u == "centimeters" || u == "centimetres") {
    return 10.0;
  }
  if (u == "m" || u == "meters" || u == "metres") {
    return 1000.0;
  }
  if (u == "dm") {
    return 100.0;
  }
  if (u == "in" || u == "inch" || u == "inches") {
    return 25.4;
  }
  if (u == "ft" || u == "feet") {
    return 304.8;
  }
  return 0.0;
}

GapStats gap_stats(const Recording& r, std::size_t marker) {
  GapStats g;
  g.samples = r.frame_count();
  std::size_t run = 0;
  for (std::size_t f = 0; f < r.frame_count(); ++f) {
    if (r.has(f, marker)) {
      run = 0;
      continue;
    }
    ++g.missing;
    if (run == 0) {
      ++g.gaps;
    }
    ++run;
    g.longest_gap = std::max(g.longest_gap, run);
  }
  g.never_visible = g.samples > 0 && g.missing == g.samples;
  return g;
}

GapStats gap_stats(const Recording& r) {
  GapStats total;
  for (std::size_t m = 0; m < r.marker_count(); ++m) {
    const GapStats g = gap_stats(r, m);
    total.samples += g.samples;
    total.missing += g.missing;
    total.gaps += g.gaps;
    total.longest_gap = std::max(total.longest_gap, g.longest_gap);
  }
  total.never_visible = false;
  return total;
}

Recording slice_frames(const Recording& r, std::size_t first, std::size_t last) {
  last = last == 0 ? r.frame_count() : std::min(last, r.frame_count());
  if (first >= last) {
    throw Error("recording: empty frame range [" + std::to_string(first) + ", " +
                std::to_string(last) + ")");
  }
  Recording s = r;
  s.resize(last - first, r.marker_count());
  s.names = r.names;
  for (std::size_t f = first; f < last; ++f) {
    for (std::size_t m = 0; m < r.marker_count(); ++m) {
      if (r.has(f, m)) {
        s.set(f - first, m, r.pos(f, m), r.state(f, m), r.residual_mm[r.index(f, m)]);
      }
    }
  }
  return s;
}

}  // namespace host_sim
