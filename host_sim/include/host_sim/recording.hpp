// Recording: a whole marker recording in memory, the one type every reader fills and every
// writer, the simulator and the evaluation read. Positions are always mm (converted on read; the
// file's own unit is kept in `units_original`). Layout: frame-major, samples[f * markers + m].
// Callers: host_sim readers/writers, commands, tests. May allocate (host side).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace host_sim {

enum class SampleState : std::uint8_t {
  kMissing = 0,   // no data (any of the files' missing encodings)
  kMeasured = 1,  // a measured point
  kFilled = 2,    // interpolated / filled / predicted (C3D residual 0)
};

[[nodiscard]] const char* to_string(SampleState s) noexcept;

struct Recording {
  double rate_hz = 0.0;
  std::int64_t first_frame = 1;
  std::string units_original = "mm";      // what the file said ("mm", "m", "cm", ...)
  std::vector<std::string> names;         // one per marker; unlabeled markers e.g. "*12"
  std::vector<std::string> descriptions;  // empty or one per marker

  // Where it came from, for `gapless info` (empty when unknown).
  std::string format;                 // "c3d", "trc", "vicon-csv", "qualisys-tsv", "csv"
  std::string processor;              // C3D only: "intel", "dec", "mips"
  std::string vendor;                 // manufacturer/software if the file names it
  std::string point_encoding;         // C3D only: "int16" or "float"
  std::vector<std::string> warnings;  // non-fatal problems met while reading (one line each)

  /// Sets the size; all samples missing, residuals -1.
  void resize(std::size_t frames, std::size_t markers);

  [[nodiscard]] std::size_t frame_count() const noexcept { return frames_; }
  [[nodiscard]] std::size_t marker_count() const noexcept { return markers_; }
  [[nodiscard]] std::size_t index(std::size_t f, std::size_t m) const noexcept {
    return f * markers_ + m;
  }

  [[nodiscard]] Eigen::Map<Eigen::Vector3f> pos(std::size_t f, std::size_t m) noexcept {
    return Eigen::Map<Eigen::Vector3f>(&xyz_mm[3 * index(f, m)]);
  }
  [[nodiscard]] Eigen::Map<const Eigen::Vector3f> pos(std::size_t f, std::size_t m) const noexcept {
    return Eigen::Map<const Eigen::Vector3f>(&xyz_mm[3 * index(f, m)]);
  }
  [[nodiscard]] SampleState state(std::size_t f, std::size_t m) const noexcept {
    return states[index(f, m)];
  }
  [[nodiscard]] bool has(std::size_t f, std::size_t m) const noexcept {
    return states[index(f, m)] != SampleState::kMissing;
  }
  /// Stores a sample; a missing sample's coordinates are set to 0.
  void set(std::size_t f, std::size_t m, const Eigen::Vector3f& p_mm, SampleState s,
           float residual_mm = -1.0F) noexcept;
  void set_missing(std::size_t f, std::size_t m) noexcept;

  /// Time of frame f in seconds from the first frame.
  [[nodiscard]] double time_s(std::size_t f) const noexcept {
    return rate_hz > 0.0 ? static_cast<double>(f) / rate_hz : 0.0;
  }
  /// Index of a marker by exact name; -1 when absent.
  [[nodiscard]] std::ptrdiff_t find(const std::string& name) const noexcept;

  std::vector<float> xyz_mm;              // frames x markers x 3
  std::vector<SampleState> states;        // frames x markers
  std::vector<float> residual_mm;         // frames x markers; < 0 = none reported
  std::vector<std::uint8_t> camera_mask;  // frames x markers; C3D only, 0 elsewhere

 private:
  std::size_t frames_ = 0;
  std::size_t markers_ = 0;
};

/// Frames [first, last) of `r` (last 0 = to the end), every sample with its state and
/// residual. Throws host_sim::Error when the range is empty.
[[nodiscard]] Recording slice_frames(const Recording& r, std::size_t first, std::size_t last = 0);

/// mm per one unit of `unit` ("mm" 1, "cm" 10, "m" 1000, "in" 25.4, ...); 0 when unknown.
[[nodiscard]] double mm_per_unit(const std::string& unit) noexcept;

/// Gap statistics of one marker or a whole recording.
struct GapStats {
  std::size_t samples = 0;
  std::size_t missing = 0;
  std::size_t gaps = 0;         // maximal runs of missing samples (including leading/trailing)
  std::size_t longest_gap = 0;  // frames
  bool never_visible = false;
};

[[nodiscard]] GapStats gap_stats(const Recording& r, std::size_t marker);
[[nodiscard]] GapStats gap_stats(const Recording& r);

}  // namespace host_sim
