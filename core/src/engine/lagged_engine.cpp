#include "core/engine/lagged_engine.hpp"

#include <algorithm>

#include "core/dsp/rigid_fit.hpp"

namespace core::engine {

namespace {

// Weight of the reappearance error j frames back in a gap of `gap` frames: 1 at the
// reappearance (j = 0), 0 at the measured sample before the gap (j = gap + 1).
float ramp(std::size_t gap, std::size_t j) noexcept {
  return static_cast<float>(gap + 1 - j) / static_cast<float>(gap + 1);
}

// The same from `from` frames back (a jump inside the gap) to the reappearance, 0 before.
float ramp_from(std::size_t from, std::size_t j) noexcept {
  return j <= from ? ramp(from, j) : 0.0F;
}

}  // namespace

Status LaggedEngine::configure(const MarkerModel& model, const EngineConfig& config,
                               int lag_frames) noexcept {
  if (lag_frames < 0 || lag_frames > kMaxLagFrames) {
    return Status::kInvalidArgument;
  }
  const Status s = engine_.configure(model, config);
  if (s != Status::kOk) {
    return s;
  }
  lag_ = lag_frames;
  reset();
  return Status::kOk;
}

void LaggedEngine::reset() noexcept {
  engine_.reset();
  head_ = kSlots - 1;
  count_ = 0;
  written_ = 0;
  emitted_points_.fill(-1);
  skip_blend_.fill(0);
  late_back_.fill(0);
  for (auto& c : cand_points_) {
    c.clear();
  }
  corrected_samples_ = 0;
  two_sided_fills_ = 0;
}

bool LaggedEngine::step(const PointFrame& in, MarkerFrame& out) noexcept {
  head_ = (head_ + 1) % kSlots;
  MarkerFrame& cur = ring_[head_];
  engine_.step(in, cur);
  const std::size_t n = engine_.marker_count();
  for (std::size_t m = 0; m < n; ++m) {
    points_[head_][m] = static_cast<std::int16_t>(engine_.assigned_point(m));
  }
  count_ = count_ < kSlots ? count_ + 1 : kSlots;
  written_ = written_ < kSlots ? written_ + 1 : kSlots;
  if (lag_ > 0) {
    FixedVector<CandidatePoint, kMaxPoints>& cp = cand_points_[head_];
    cp.clear();
    const std::size_t np = std::min(in.points.size(), kMaxPoints);
    for (std::size_t p = 0; p < np; ++p) {
      if (engine_.point_fate(p) == PointFate::kCandidate && engine_.point_candidate(p) >= 0) {
        CandidatePoint c;
        c.candidate = static_cast<std::int16_t>(engine_.point_candidate(p));
        c.point = static_cast<std::int16_t>(p);
        c.pos_mm = in.points[p].pos_mm;
        (void)cp.push_back(c);
      }
    }
    apply_corrections();
    close_gaps(head_);
  }
  if (static_cast<int>(count_) > lag_) {
    emit(out);
    return true;
  }
  return false;
}

bool LaggedEngine::flush(MarkerFrame& out) noexcept {
  if (count_ == 0) {
    return false;
  }
  emit(out);
  return true;
}

void LaggedEngine::emit(MarkerFrame& out) noexcept {
  const std::size_t slot = slot_back(count_ - 1);
  out = ring_[slot];
  for (std::size_t m = 0; m < engine_.marker_count(); ++m) {
    emitted_points_[m] = points_[slot][m];
  }
  --count_;
}

void LaggedEngine::apply_corrections() noexcept {
  for (const LabelCorrection& c : engine_.corrections()) {
    if (c.kind == LabelCorrection::Kind::kLate) {
      apply_late(c.a, c.candidate, c.frames_back);
    } else {
      apply_exchange(c.a, c.b);
    }
  }
}

void LaggedEngine::apply_late(std::size_t m, std::size_t candidate,
                              std::size_t frames_back) noexcept {
  // The candidate held one point in each of its earlier frames (consecutive engine steps);
  // label them as the marker, newest first, until a frame where the marker had a point of its
  // own or the frame is no longer held.
  const std::size_t held = count_ - 1;
  std::size_t done = 0;
  for (std::size_t k = 1; k <= frames_back && k <= held; ++k) {
    const std::size_t slot = slot_back(k);
    if (points_[slot][m] >= 0) {
      break;
    }
    const CandidatePoint* hit = nullptr;
    for (const CandidatePoint& c : cand_points_[slot]) {
      if (static_cast<std::size_t>(c.candidate) == candidate) {
        hit = &c;
        break;
      }
    }
    if (hit == nullptr) {
      break;
    }
    MarkerSample& s = ring_[slot].markers[m];
    late_replaced_[m] = s;
    s.pos_mm = hit->pos_mm;
    s.state = MarkerState::kMeasured;
    s.expected_error_mm = engine_.model().noise_mm;
    points_[slot][m] = hit->point;
    done = k;
    ++corrected_samples_;
  }
  late_back_[m] = static_cast<std::uint16_t>(done);
}

void LaggedEngine::apply_exchange(std::size_t a, std::size_t b) noexcept {
  // The engine exchanged a's and b's points this frame. Going back, the frames in which both
  // were measured and the exchange fits the distance constraints better are the swapped ones
  // (a continuous misfit, not broken counts: just before the relabel the swapped points are
  // still within tolerance). Where both fit equally (the markers met) the swap began.
  const std::size_t held = count_ - 1;
  const int ia = static_cast<int>(a);
  const int ib = static_cast<int>(b);
  for (std::size_t k = 1; k <= held; ++k) {
    const std::size_t slot = slot_back(k);
    if (points_[slot][a] < 0 || points_[slot][b] < 0) {
      break;
    }
    MarkerFrame& f = ring_[slot];
    const Vec3f pa = f.markers[a].pos_mm;
    const Vec3f pb = f.markers[b].pos_mm;
    const float now =
        engine_.constraint_misfit(f, a, pa, ia, ib) + engine_.constraint_misfit(f, b, pb, ia, ib);
    const float swapped =
        engine_.constraint_misfit(f, a, pb, ia, ib) + engine_.constraint_misfit(f, b, pa, ia, ib);
    // Or, as for the engine's mirror repair, the pair's chiralities see the mirror image there
    // and the distances fit the exchange no worse.
    if (!(swapped < now) && !(swapped <= now && engine_.mirror_balance(f, a, b) > 0)) {
      break;
    }
    std::swap(f.markers[a], f.markers[b]);
    std::swap(points_[slot][a], points_[slot][b]);
    corrected_samples_ += 2;
  }
}

void LaggedEngine::hermite_blend(std::size_t m, std::size_t late, std::size_t gap,
                                 std::size_t ramp_frames, const Vec3f& before2, const Vec3f& before,
                                 const Vec3f& data, const Vec3f& err) noexcept {
  // Every gap frame holds a prediction. c_j: the prediction corrected by the error at the
  // reappearance (growing linearly over the gap). h_j: the cubic Hermite curve between the
  // two measured ends, with the measured velocity at the start and the corrected prediction's
  // last step as the velocity at the end. The output is c + a (h - c), a = |err|^2 / (|err|^2
  // + k^2 + s^2): a prediction that met the reappearance closely (a rigid or neighbour fit)
  // keeps its shape; one that drifted (own history on a curved path) gives way to the curve.
  // s: the prediction's first gap frame against the measured start extrapolated one frame.
  // After a jump inside the gap (ramp_frames < gap) the correction grows from the jump.
  const float span = static_cast<float>(gap + 1);
  const auto corrected = [&](std::size_t j) {
    return Vec3f(held_mm(m, late + j) + ramp_from(ramp_frames, j) * err);
  };
  const Vec3f v0 = (before - before2) * span;  // per gap span (the curve's unit of time)
  // The end velocity over the corrected prediction's last three steps: one step carries the
  // noise of a fit, or a drift that began one frame before the reappearance (the kneel's RHEE,
  // seed 28: two steps of 7 and 10 mm of a heel at rest).
  const std::size_t steps = std::min<std::size_t>(gap, 3);
  Vec3f v1 = (data - corrected(steps)) * (span / static_cast<float>(steps));
  const float e2 = err.squaredNorm();
  // Where the measured start disagrees with the prediction's start, the curve is not trusted
  // either (a start that is not where the marker was: before close_gaps required two measured
  // samples, the serve's RTOE, seed 1, started from the engine's real-time blend).
  float s2 = (corrected(gap) - (before + (before - before2))).squaredNorm();
  // But where the measured samples agree with each other (the reappearance near the start's
  // extrapolation at constant velocity) better than the prediction does, the prediction jumped.
  const float q2 = (data - (before + (before - before2) * span)).squaredNorm();
  if (q2 < s2) {
    s2 = q2;
    v1 = 2.0F * (data - before) - v0;  // the parabola's: the prediction's last step is not trusted
  }
  const float a = e2 / (e2 + kHermiteBlendMm * kHermiteBlendMm + s2);
  for (std::size_t j = 1; j <= gap; ++j) {
    MarkerSample& gs = ring_[slot_back(late + j)].markers[m];
    const float t = ramp(gap, j);  // the curve's time, 0 at the start, 1 at the reappearance
    const float t2 = t * t;
    const float t3 = t2 * t;
    const Vec3f h = (2.0F * t3 - 3.0F * t2 + 1.0F) * before + (t3 - 2.0F * t2 + t) * v0 +
                    (3.0F * t2 - 2.0F * t3) * data + (t3 - t2) * v1;
    const Vec3f c = corrected(j);
    gs.pos_mm = c + a * (h - c);
    gs.state = MarkerState::kInterpolated;
  }
}

Vec3f LaggedEngine::reappearance_error(std::size_t m, std::size_t late, const Vec3f& data,
                                       const Vec3f& err) const noexcept {
  // The engine's prediction at the reappearance may have jumped from the held ones (a
  // neighbour set that changed in that frame: the sprint's LELB, 54 mm off the held
  // predictions' course, which had stayed within 5 mm of the truth). Then the held
  // predictions extrapolated one frame are the other estimate, and the one nearer the
  // measurement wins (the jump may also be a correction towards it).
  if (count_ < late + 3) {
    return err;
  }
  const MarkerSample& h1 = ring_[slot_back(late + 1)].markers[m];
  const MarkerSample& h2 = ring_[slot_back(late + 2)].markers[m];
  if (!has_position(h1.state) || !has_position(h2.state)) {
    return err;
  }
  const Vec3f ex = data - (h1.pos_mm + (h1.pos_mm - h2.pos_mm));
  return (ex - err).norm() > kJumpMm && ex.squaredNorm() < err.squaredNorm() ? ex : err;
}

LaggedEngine::Jump LaggedEngine::remove_jumps(std::size_t m, std::size_t late, std::size_t gap,
                                              const Vec3f& before, const Vec3f& pred,
                                              const Vec3f& data, Vec3f* err) noexcept {
  // Inside the gap the held predictions may jump too (the arm's UA: 22 mm in one frame at
  // 200 Hz, from a neighbour fit, after 14 frames within 4.4 mm of the truth). Each step
  // further than kJumpMm from the extrapolation of the two samples before it is taken out
  // (every later prediction, and the engine's at the reappearance, shifted back by it); the
  // reappearance is checked the same way. The result replaces the held predictions when its
  // error at the reappearance is the smaller. Else a single jump inside the gap (larger than
  // kBigJumpMm, none at the reappearance) went towards the data: the frames before it are
  // moved by it, ramped from the measured start (the arm's UA, seed 12: 25 mm of drift, then
  // the fit's source changed and met the truth again one frame before the reappearance).
  std::array<Vec3f, kSlots> q{};
  q[gap] = held_mm(m, late + gap);
  Vec3f p2 = before;
  Vec3f p1 = q[gap];
  Vec3f shift = Vec3f::Zero();
  bool jumped = false;
  Jump first;
  int jumps = 0;
  Vec3f first_step = Vec3f::Zero();
  for (std::size_t j = gap - 1; j >= 1; --j) {
    Vec3f c = held_mm(m, late + j) + shift;
    const Vec3f ex = p1 + (p1 - p2);
    const float step = (c - ex).norm();
    if (step > kJumpMm) {
      ++jumps;
      if (first.at == 0) {
        first.at = j;
        first.mm = step;
        first_step = c - ex;
      }
      shift += ex - c;
      c = ex;
      jumped = true;
    }
    q[j] = c;
    p2 = p1;
    p1 = c;
  }
  Vec3f at_data = pred + shift;
  const Vec3f ex = p1 + (p1 - p2);
  const bool jump_at_data = (at_data - ex).norm() > kJumpMm;
  if (jump_at_data) {
    at_data = ex;
    jumped = true;
  }
  const Vec3f e = data - at_data;
  if (!jumped || e.squaredNorm() >= err->squaredNorm()) {
    if (jumps == 1 && !jump_at_data && first.mm > kBigJumpMm) {
      for (std::size_t j = first.at + 1; j <= gap; ++j) {
        held_mm(m, late + j) += ramp(gap - first.at, j - first.at) * first_step;
      }
    }
    return Jump{};
  }
  for (std::size_t j = 1; j <= gap; ++j) {
    held_mm(m, late + j) = q[j];
  }
  *err = e;
  return first;
}

void LaggedEngine::remove_spikes(std::size_t m, std::size_t late, std::size_t from, std::size_t to,
                                 const Vec3f& at_data) noexcept {
  // A held prediction further than kBigJumpMm from the midpoint of the predictions on either
  // side is a one-frame glitch of its source, replaced by the midpoint, where it doubles back
  // (further from the midpoint than they are from it: the serve's RUPA, seed 13: 102 mm off in
  // the third of four frames, the others within 20 mm) or where its deviation means an
  // acceleration above kSpikeAccelMps2 and it is off the course of the two samples before it by
  // more than kBigJumpMm (the sprint's RLEPI, seed 30, at 7 m/s: 27 and 26 mm off the midpoints,
  // which does not double back at 28 mm a frame; a step, after which the predictions go on from
  // where it went, is no spike, and the frame before it is on its course). Frames j = from down
  // to to (j frames back from the reappearance); the newer side of j = 1 is `at_data`.
  const float dt = 1.0F / engine_.config().rate_hz;
  const float accel_dev_mm = 0.5F * kSpikeAccelMps2 * 1000.0F * dt * dt;
  for (std::size_t j = from; j >= std::max<std::size_t>(to, 1); --j) {
    const Vec3f older = held_mm(m, late + j + 1);
    const Vec3f newer = j > 1 ? held_mm(m, late + j - 1) : at_data;
    Vec3f& q = held_mm(m, late + j);
    const Vec3f mid = 0.5F * (older + newer);
    const float dev = (q - mid).norm();
    if (dev <= kBigJumpMm) {
      continue;
    }
    const bool off_course = late + j + 2 < written_ &&
                            (q - (2.0F * older - held_mm(m, late + j + 2))).norm() > kBigJumpMm;
    if (dev > 0.5F * (newer - older).norm() || (dev > accel_dev_mm && off_course)) {
      q = mid;
    }
  }
}

void LaggedEngine::smooth_predictions(std::size_t m, std::size_t late, std::size_t gap,
                                      const Vec3f& pred) noexcept {
  // The held predictions of a rigid or neighbour fit carry the noise of the points they are
  // fitted to, amplified by the fit's lever (the kneel's RHEE, seed 4, hidden 14 frames: 0.3 to
  // 8 mm off, changing by up to 5 mm from one frame to the next). A quadratic Savitzky-Golay
  // smoother over 7 frames (5 where an end of the gap is nearer) takes that out without bending a
  // path up to the second order; the oldest and the newest held prediction keep their own (the
  // engine's prediction at the reappearance is the window's newer end). Not across a jump: none
  // where a step is further than kBigJumpMm from the extrapolation of the two before it (kJumpMm at
  // the reappearance, as remove_jumps checks); close_gaps does not call it after a jump
  // remove_jumps found either. Smoothed, a jump spreads into the frames around it.
  // First a median of 3 (per axis, over every held prediction but the oldest; the newest's
  // newer neighbour is the engine's prediction at the reappearance): a fit's noise has one-frame
  // outliers that the step test would take for a jump and the smoother would spread (the arm's E,
  // seed 47, hidden 17 frames at 200 Hz, its fit 1-9 mm off with second differences of up to 19
  // mm); a step, and a path monotone in an axis, pass it.
  std::array<Vec3f, kSlots> raw{};
  raw[0] = pred;
  for (std::size_t j = 1; j <= gap; ++j) {
    raw[j] = held_mm(m, late + j);
  }
  std::array<Vec3f, kSlots> q = raw;
  for (std::size_t j = 1; j < gap; ++j) {
    for (int d = 0; d < 3; ++d) {
      const float a = raw[j - 1][d];
      const float b = raw[j][d];
      const float c = raw[j + 1][d];
      q[j][d] = std::max(std::min(a, b), std::min(std::max(a, b), c));
    }
  }
  for (std::size_t j = 0; j + 2 <= gap; ++j) {
    if ((q[j] - (2.0F * q[j + 1] - q[j + 2])).norm() > (j == 0 ? kJumpMm : kBigJumpMm)) {
      return;
    }
  }
  for (std::size_t j = 1; j < gap; ++j) {
    held_mm(m, late + j) = q[j];
  }
  for (std::size_t j = 2; j + 2 <= gap; ++j) {
    Vec3f v;
    if (j >= 3 && j + 3 <= gap) {
      v = (-2.0F * (q[j - 3] + q[j + 3]) + 3.0F * (q[j - 2] + q[j + 2]) +
           6.0F * (q[j - 1] + q[j + 1]) + 7.0F * q[j]) /
          21.0F;
    } else {
      v = (-3.0F * (q[j - 2] + q[j + 2]) + 12.0F * (q[j - 1] + q[j + 1]) + 17.0F * q[j]) / 35.0F;
    }
    held_mm(m, late + j) = v;
  }
}

bool LaggedEngine::two_sided_fit(std::size_t m, std::size_t late, std::size_t gap,
                                 const Vec3f& data) noexcept {
  // With both ends of the gap measured, the marker's constraint partners measured at both ends
  // and in a gap frame carry it there twice: a rigid fit of their positions at the measured
  // start onto theirs in that frame moves the marker's start position, one from the
  // reappearance moves its measured position there. The two are blended by the time from
  // either end (each exact at its own end), and the result by kTwoSidedShare into the held
  // predictions once close_gaps has taken their spikes and jumps out and smoothed them; the
  // error at the reappearance shrinks by the same share before the correction. The real-time fits
  // carry the start only (the engine has no later frame), so their error grows over the gap
  // wherever the partners do not move rigidly with the marker (skin, a joint between them).
  // The partners: up to kTwoSidedPartners of the engine's constraint neighbours with the
  // smallest distance std, weighted as the engine's neighbour fit weights them; every gap frame
  // needs three of them measured and a fit, or the held predictions stay as they are (as they do
  // when the step's budget of kTwoSidedFitsPerStep fits cannot cover the gap).
  const std::size_t kb = late + gap + 1;  // the measured sample before the gap
  const auto measured = [&](std::size_t u, std::size_t k) {
    return ring_[slot_back(k)].markers[u].state == MarkerState::kMeasured;
  };
  std::array<std::size_t, kTwoSidedPartners> partner{};
  std::array<float, kTwoSidedPartners> std_mm{};
  std::size_t np = 0;
  for (const Engine::Neighbor& nb : engine_.neighbours(m)) {
    const std::size_t u = nb.other;
    if (!measured(u, kb) || !measured(u, late)) {
      continue;
    }
    // Insertion into the partners sorted by std (the steadiest kTwoSidedPartners kept).
    std::size_t at = np;
    while (at > 0 && std_mm[at - 1] > nb.std_mm) {
      --at;
    }
    if (at >= kTwoSidedPartners) {
      continue;
    }
    for (std::size_t i = std::min(np, kTwoSidedPartners - 1); i > at; --i) {
      partner[i] = partner[i - 1];
      std_mm[i] = std_mm[i - 1];
    }
    partner[at] = u;
    std_mm[at] = nb.std_mm;
    np = std::min(np + 1, kTwoSidedPartners);
  }
  if (np < 3 || 2 * gap > fits_left_) {
    return false;
  }
  fits_left_ -= 2 * gap;
  std::array<Vec3f, kTwoSidedPartners> at_start{};
  std::array<Vec3f, kTwoSidedPartners> at_end{};
  std::array<Vec3f, kTwoSidedPartners> now{};
  std::array<float, kTwoSidedPartners> weight{};
  for (std::size_t i = 0; i < np; ++i) {
    at_start[i] = held_mm(partner[i], kb);
    at_end[i] = held_mm(partner[i], late);
    weight[i] = engine_.neighbour_weight(std_mm[i]);
  }
  const Vec3f start = held_mm(m, kb);
  std::array<Vec3f, kSlots> fit{};
  for (std::size_t j = 1; j <= gap; ++j) {
    std::uint32_t mask = 0;
    for (std::size_t i = 0; i < np; ++i) {
      if (measured(partner[i], late + j)) {
        mask |= 1U << i;
        now[i] = held_mm(partner[i], late + j);
      }
    }
    const dsp::RigidFitResult from_start =
        dsp::fit_rigid_weighted(at_start.data(), now.data(), weight.data(), np, mask);
    const dsp::RigidFitResult from_end =
        dsp::fit_rigid_weighted(at_end.data(), now.data(), weight.data(), np, mask);
    if (from_start.status != dsp::RigidFitStatus::kOk ||
        from_end.status != dsp::RigidFitStatus::kOk) {
      return false;
    }
    const float r = ramp(gap, j);  // 1 at the reappearance
    fit[j] = (1.0F - r) * from_start.transform.apply(start) + r * from_end.transform.apply(data);
  }
  for (std::size_t j = 1; j <= gap; ++j) {
    Vec3f& q = held_mm(m, late + j);
    q += kTwoSidedShare * (fit[j] - q);
  }
  ++two_sided_fills_;
  return true;
}

void LaggedEngine::close_gaps(std::size_t slot) noexcept {
  fits_left_ = kTwoSidedFitsPerStep;
  MarkerFrame& cur = ring_[slot];
  const std::size_t n = engine_.marker_count();
  for (std::size_t m = 0; m < n; ++m) {
    MarkerSample& s = cur.markers[m];
    const std::size_t late = late_back_[m];
    late_back_[m] = 0;
    if (engine_.assigned_point(m) < 0) {
      skip_blend_[m] = 0;
      continue;
    }
    const int g = engine_.gap_before(m);
    if (g == 0 && late == 0) {
      if (skip_blend_[m] != 0 && s.state == MarkerState::kBlended) {
        s.pos_mm = engine_.config().smooth_output ? s.pos_mm : engine_.measured_mm(m);
        s.state = MarkerState::kMeasured;
      } else {
        skip_blend_[m] = 0;
      }
      continue;
    }
    skip_blend_[m] = 0;
    // The reappearance is `late` frames back when the marker was labeled back (late
    // identification): its gap is the g - late frames before that.
    const auto gu = static_cast<std::size_t>(std::max(g, 0));
    const std::size_t gap = gu > late ? gu - late : 0;
    // The sample at the reappearance and the prediction there.
    const Vec3f data = late > 0 ? held_mm(m, late) : engine_.measured_mm(m);
    bool have_pred = engine_.has_prediction(m);
    Vec3f pred = engine_.predicted_mm(m);
    if (late > 0) {
      have_pred = late_replaced_[m].state == MarkerState::kPredicted;
      pred = late_replaced_[m].pos_mm;
    }
    Vec3f err = have_pred ? reappearance_error(m, late, data, data - pred) : Vec3f::Zero();
    // Frames of the gap still held (not emitted) and consecutive.
    const std::size_t held = count_ - 1;
    const std::size_t last = std::min(late + gap, held);  // oldest gap frame held
    bool consecutive = true;
    for (std::size_t k = late + 1; k <= last; ++k) {
      consecutive = consecutive &&
                    ring_[slot_back(k)].frame_number + 1 == ring_[slot_back(k - 1)].frame_number;
    }
    const bool whole = gap > 0 && g <= lag_ && late + gap <= held && consecutive;
    if (whole) {
      // Anchor before the gap: a measured sample still in the ring (held or already emitted:
      // at lag N a gap of N - 1 frames starts just after the oldest held frame), if any.
      const auto in_ring = [&](std::size_t k) {
        return k < written_ &&
               ring_[slot_back(k)].frame_number + 1 == ring_[slot_back(k - 1)].frame_number;
      };
      const bool before_in_ring = in_ring(late + gap + 1);
      const MarkerSample& b = ring_[slot_back(before_in_ring ? late + gap + 1 : 0)].markers[m];
      const bool have_before =
          before_in_ring && has_position(b.state) && b.state != MarkerState::kPredicted;
      const Vec3f before = have_before ? b.pos_mm : data;
      // The measured sample before that one gives the velocity at the gap's start.
      const bool before2_in_ring = before_in_ring && in_ring(late + gap + 2);
      const MarkerSample& b2 = ring_[slot_back(before2_in_ring ? late + gap + 2 : 0)].markers[m];
      // The curve needs two measured samples: a real-time blend after an earlier reappearance
      // is no measurement (the serve's RTOE, seed 1, reappeared after 37 frames, hidden again
      // 2 frames later: its blended samples 100-130 mm off gave the curve 27 mm of error).
      const bool have_before2 = have_before && before2_in_ring &&
                                b.state == MarkerState::kMeasured &&
                                b2.state == MarkerState::kMeasured;
      bool all_predicted = have_pred;
      for (std::size_t j = 1; j <= gap && all_predicted; ++j) {
        all_predicted = ring_[slot_back(late + j)].markers[m].state == MarkerState::kPredicted;
      }
      if (all_predicted && gap >= 2) {
        // The glitches inside the gap first: the error at the reappearance may be taken from
        // the newest two held predictions (reappearance_error), and the newest is checked
        // against the estimate there.
        remove_spikes(m, late, gap - 1, 2, pred);
        err = reappearance_error(m, late, data, data - pred);
        remove_spikes(m, late, 1, 1, data - err);
      }
      Jump jump;
      if (all_predicted && have_before) {
        jump = remove_jumps(m, late, gap, before, pred, data, &err);
      }
      if (all_predicted && jump.at == 0) {
        smooth_predictions(m, late, gap, pred);
      }
      if (all_predicted && have_before && b.state == MarkerState::kMeasured &&
          two_sided_fit(m, late, gap, data)) {
        // The blend's own error at the reappearance (the fit's is 0).
        err *= 1.0F - kTwoSidedShare;
        if (jump.at == 0) {
          smooth_predictions(m, late, gap, data - err);
        }
      }
      // After a jump inside the gap the correction grows from the jump (kBigJumpMm).
      const std::size_t ramp_frames = jump.at > 0 ? jump.at : gap;
      const bool curve_span =
          static_cast<float>(gap + 1) <= kHermiteMaxS * engine_.config().rate_hz + 1.0e-3F;
      if (all_predicted && have_before2 && curve_span && !(jump.at > 0 && jump.mm > kBigJumpMm)) {
        hermite_blend(m, late, gap, ramp_frames, b2.pos_mm, before, data, err);
      } else {
        for (std::size_t j = 1; j <= gap; ++j) {
          // j frames back from the reappearance; weight of the correction there.
          MarkerSample& gs = ring_[slot_back(late + j)].markers[m];
          if (gs.state == MarkerState::kPredicted && have_pred) {
            gs.pos_mm += ramp_from(ramp_frames, j) * err;
          } else if (have_before) {
            gs.pos_mm = before + ramp(gap, j) * (data - before);
          } else {
            continue;
          }
          gs.state = MarkerState::kInterpolated;
        }
      }
    } else if (late > 0 && have_pred && consecutive && last > late) {
      // Labeled back but the gap began before the held frames: the held predictions are
      // pulled towards the reappearance (zero correction at the oldest held frame), so the
      // output meets the labeled samples without a jump.
      const std::size_t span = last - late;
      for (std::size_t j = 1; j <= span; ++j) {
        MarkerSample& gs = ring_[slot_back(late + j)].markers[m];
        if (gs.state == MarkerState::kPredicted) {
          gs.pos_mm += ramp(span, j) * err;
        }
      }
    } else if (late == 0) {
      continue;  // the engine's own reappearance blend stays
    }
    if (s.state == MarkerState::kBlended) {
      s.pos_mm = engine_.config().smooth_output ? s.pos_mm : engine_.measured_mm(m);
      s.state = MarkerState::kMeasured;
    }
    skip_blend_[m] = 1;
  }
}

}  // namespace core::engine
