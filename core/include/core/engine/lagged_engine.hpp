// LaggedEngine: the engine with a configurable output lag of N frames (0..kMaxLagFrames). The
// output for frame t is emitted after frame t+N was processed, so it may use input up to t+N:
// a gap that closes within the window is filled from both ends (state interpolated): the
// engine's per-frame predictions (rigid fit / constraints / own history) are corrected by the
// error they had at the reappearance, growing linearly over the gap (zero at the last
// measurement), and blended with a cubic Hermite curve between the measured ends, the more
// the larger that error was; frames without any prediction are interpolated linearly between
// the two measurements. The reappearance blend is then unnecessary and the data is output directly.
// Look-back: the engine's label corrections (Engine::corrections()) are applied to the frames
// still held: a marker identified late from a candidate track gets the candidate's points in
// the earlier frames (they were unlabeled), and an exchange of two markers' points (relabel) is
// carried back through the held frames for as long as the exchange fits the distance
// constraints of that frame better (the frames since the swap began).
// Lag 0 = the engine itself (pure real time).
// Callers: host_sim (clean, sim), firmware when a lag is configured, tests.
// Cost: engine step + O(M x N) for the closed gaps of this frame + O(N x (C + degree)) per
// label correction (C = candidate points in a frame); no heap, no exceptions.
// Large object (~1.7 MB): static or allocated once in the configure phase. Units: mm, frames.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "core/engine/engine.hpp"

namespace core::engine {

inline constexpr int kMaxLagFrames = 50;
/// Error at the reappearance (mm) at which a closed gap's fill is half the corrected
/// prediction, half the Hermite curve between the measured ends (see hermite_blend). Pooled
/// over fault seeds 1-16 (docs/ENGINE.md; before the start term s was added), 10 mm was better
/// than 3, 6, 15 and 30 mm.
inline constexpr float kHermiteBlendMm = 10.0F;
/// A held prediction (or the engine's prediction at the reappearance) further than this (mm)
/// from the extrapolation of the two samples before it jumped: its source changed (see
/// close_gaps). Pooled over fault seeds 1-16 (docs/ENGINE.md): at the reappearance 10 mm was
/// better than 5 and 20 mm; inside the gap better than a bound growing with the rate (10 mm +
/// 50 or 150 m/s^2 x dt^2).
inline constexpr float kJumpMm = 10.0F;
/// A jump inside the gap larger than this (mm): the predictions before it were from a
/// better source (the arm's UA: within 4.4 mm for 14 frames, then a 22 mm step to a worse
/// fit), so they are kept as they are and the correction grows from the jump to the
/// reappearance only, with no Hermite blend (the curve is no better than the predictions
/// kept). A smaller jump keeps the blend, with the correction growing from the jump too.
/// Pooled over fault seeds 1-16 (docs/ENGINE.md): the arm 1.48x -> 1.68x, the sprint at lag
/// 10 2.36x -> 2.39x; without the blend after every jump (no bound) the sprint at lag 25 fell
/// from 2.38x to 2.16x (a drift from the gap's start with one step just over kJumpMm).
/// A single jump larger than this that the reappearance confirms (it went towards the data)
/// is spread back over the frames before it instead (remove_jumps): the arm 1.68x -> 2.18x
/// (one case, seed 12: 9.23 -> 2.77 mm); with 10 mm the sprint at lag 10 2.39x -> 2.37x.
inline constexpr float kBigJumpMm = 15.0F;
/// The Hermite blend is for gaps of at most this long (s, from the last measured sample to the
/// reappearance): it was made and measured at lags of 100 ms. Over longer gaps the cubic from
/// the ends' positions and velocities is no model of the motion (the serve's STRN, seed 3,
/// hidden 47 frames at lag 49, 50 Hz: 40 mm per frame at the start, the curve 200 mm off where
/// the corrected prediction was 11-23 mm off), and the corrected predictions are kept. Fault
/// seeds 1-16 at lags of 48-50 frames, without -> with: the serve 0.66x -> 1.34x, the walk
/// 0.78x -> 1.31x, the sprint 0.92x -> 1.29x, the kneel 2.55x -> 2.24x, the arm 2.51x ->
/// 2.52x (0.2 s: the sprint 0.92x, the kneel 2.55x).
inline constexpr float kHermiteMaxS = 0.12F;
/// The two-sided neighbour fit (two_sided_fit) uses at most this many of the marker's
/// constraint partners, the steadiest distances first.
inline constexpr std::size_t kTwoSidedPartners = 8;
/// Share of the two-sided neighbour fit in the held predictions it is blended into (the rest
/// is the engine's real-time prediction, cleaned of spikes and jumps and smoothed). Pooled over
/// fault seeds 1-32 (docs/ENGINE.md): 0.6 better than the predictions alone in all 22 pairs of
/// case and seed range; 0.7 left the walk at lag 49 on seeds 17-32 a little below them (1.133x
/// -> 1.130x), 0.8 took it to 1.08x, 1 (the fit alone) to 0.97x (neighbours across the knee
/// fitted as one rigid body) with 6 of the 22 pairs below the predictions alone.
inline constexpr float kTwoSidedShare = 0.6F;
/// Rigid fits two_sided_fit may make in one step (two per gap frame): a gap closure that would
/// exceed what is left keeps the held predictions alone. Bounds the step where many markers
/// come back at once after long gaps (0.8 us per fit of 8 partners on the development host:
/// 0.3 ms; the budget covers four gaps of 50 frames).
inline constexpr std::size_t kTwoSidedFitsPerStep = 400;
/// A held prediction whose deviation from its neighbours' midpoint means an acceleration above
/// this (m/s^2: 100 g, beyond a marker on a body; 8 mm at 250 Hz, 200 mm at 50 Hz) is a glitch
/// when it is off the course of the two samples before it too (remove_spikes). Pooled over
/// fault seeds 17-32 (docs/ENGINE.md): the sprint at lag 25 1.60x -> 1.82x; 300 m/s^2 took the
/// serve at lag 5 from 2.29x to 2.11x (seeds 1-16), a racket arm's real bends at 50 Hz.
inline constexpr float kSpikeAccelMps2 = 1000.0F;

class LaggedEngine {
 public:
  /// kInvalidArgument for a bad model/config or a lag outside 0..kMaxLagFrames.
  [[nodiscard]] Status configure(const MarkerModel& model, const EngineConfig& config,
                                 int lag_frames) noexcept;
  void reset() noexcept;
  /// Feeds one frame; true when an output frame (the one `lag` frames back) was written.
  bool step(const PointFrame& in, MarkerFrame& out) noexcept;
  /// After the last input: emits the frames still held, one per call; false when empty.
  bool flush(MarkerFrame& out) noexcept;

  [[nodiscard]] int lag_frames() const noexcept { return lag_; }
  [[nodiscard]] const Engine& engine() const noexcept { return engine_; }
  /// Input point each marker was measured from in the frame last emitted (-1 none).
  [[nodiscard]] int emitted_point(std::size_t m) const noexcept { return emitted_points_[m]; }
  /// Held samples changed by label corrections since reset (look-back relabels).
  [[nodiscard]] std::uint64_t corrected_samples() const noexcept { return corrected_samples_; }
  /// Gap closures since reset that carried the marker on its neighbours from both ends
  /// (two_sided_fit).
  [[nodiscard]] std::uint64_t two_sided_fills() const noexcept { return two_sided_fills_; }

 private:
  struct CandidatePoint {
    std::int16_t candidate = -1;
    std::int16_t point = -1;
    Vec3f pos_mm = Vec3f::Zero();
  };
  void apply_corrections() noexcept;
  void apply_late(std::size_t m, std::size_t candidate, std::size_t frames_back) noexcept;
  void apply_exchange(std::size_t a, std::size_t b) noexcept;
  void close_gaps(std::size_t slot) noexcept;
  /// The first (oldest) jump remove_jumps took out of a gap: `at` frames back from the
  /// reappearance (0: none inside the gap), its size.
  struct Jump {
    std::size_t at = 0;
    float mm = 0.0F;
  };
  void hermite_blend(std::size_t m, std::size_t late, std::size_t gap, std::size_t ramp_frames,
                     const Vec3f& before2, const Vec3f& before, const Vec3f& data,
                     const Vec3f& err) noexcept;
  [[nodiscard]] Vec3f reappearance_error(std::size_t m, std::size_t late, const Vec3f& data,
                                         const Vec3f& err) const noexcept;
  void smooth_predictions(std::size_t m, std::size_t late, std::size_t gap,
                          const Vec3f& pred) noexcept;
  void remove_spikes(std::size_t m, std::size_t late, std::size_t from, std::size_t to,
                     const Vec3f& at_data) noexcept;
  Jump remove_jumps(std::size_t m, std::size_t late, std::size_t gap, const Vec3f& before,
                    const Vec3f& pred, const Vec3f& data, Vec3f* err) noexcept;
  bool two_sided_fit(std::size_t m, std::size_t late, std::size_t gap, const Vec3f& data) noexcept;
  void emit(MarkerFrame& out) noexcept;
  [[nodiscard]] std::size_t slot_back(std::size_t k) const noexcept {
    return (head_ + kSlots - k) % kSlots;
  }
  /// Marker m's output position k frames back.
  [[nodiscard]] Vec3f& held_mm(std::size_t m, std::size_t k) noexcept {
    return ring_[slot_back(k)].markers[m].pos_mm;
  }

  static constexpr std::size_t kSlots = static_cast<std::size_t>(kMaxLagFrames) + 2;
  Engine engine_;
  int lag_ = 0;
  std::array<MarkerFrame, kSlots> ring_{};
  std::array<std::array<std::int16_t, kMaxMarkers>, kSlots> points_{};
  std::array<std::int16_t, kMaxMarkers> emitted_points_{};
  std::array<std::uint8_t, kMaxMarkers> skip_blend_{};
  // Candidate-track points of each held frame (what a late identification labels back).
  std::array<FixedVector<CandidatePoint, kMaxPoints>, kSlots> cand_points_{};
  // This frame's late identifications: frames labeled back and the sample they replaced at the
  // oldest of them (the prediction the gap before it is corrected from).
  std::array<std::uint16_t, kMaxMarkers> late_back_{};
  std::array<MarkerSample, kMaxMarkers> late_replaced_{};
  std::uint64_t corrected_samples_ = 0;
  std::size_t fits_left_ = 0;  // two_sided_fit's budget left in this step
  std::uint64_t two_sided_fills_ = 0;
  std::size_t head_ = 0;   // slot of the newest frame
  std::size_t count_ = 0;  // frames held
  // Frames in the ring, held or already emitted (their measured samples still anchor a gap).
  std::size_t written_ = 0;
};

}  // namespace core::engine
