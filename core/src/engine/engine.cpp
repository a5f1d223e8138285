#include "core/engine/engine.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <bit>
#include <cmath>
#include <utility>

#include "core/dsp/distance_constraints.hpp"
#include "core/dsp/rigid_fit.hpp"

namespace core::engine {

const char* to_string(TrackState s) noexcept {
  switch (s) {
    case TrackState::kUnseen:
      return "unseen";
    case TrackState::kAvailable:
      return "available";
    case TrackState::kMissing:
      return "missing";
    case TrackState::kBlending:
      return "blending";
    case TrackState::kLost:
      return "lost";
  }
  return "unknown";
}

const char* to_string(PredictionSource s) noexcept {
  switch (s) {
    case PredictionSource::kNone:
      return "none";
    case PredictionSource::kOwnHistory:
      return "own";
    case PredictionSource::kConstraints:
      return "constraints";
    case PredictionSource::kRigid:
      return "rigid";
    case PredictionSource::kNeighbours:
      return "neighbours";
  }
  return "unknown";
}

namespace {

constexpr int kMaxAdvance = 50;    // frames bridged after dropped input frames
constexpr int kLongGapReset = 20;  // the Kalman filter restarts after a longer gap
// EWMA weight of the innovation mean square at 200 Hz (a time constant of ~0.1 s); other
// rates use the weight with the same time constant (configure). A weight per frame made the
// 50 Hz serve's gates follow a sudden acceleration four times slower than at 200 Hz: serve
// fault seeds 1-128, 96 better, 17 worse, mean 99.54 -> 99.64 % (docs/ENGINE.md).
constexpr float kInnovAlpha200Hz = 0.05F;
constexpr std::size_t kMaxSwapChecks = 8;
// Evidence for a pair with fewer than three other measured constraints (repair_swaps (c)),
// summed CUSUM-style over the frames: each frame adds the misfit gained by the exchange less
// this drift, and the pair is exchanged at a total of config swap_evidence (1). Only while one of
// the two is provisional (re-acquired within provisional_frames), where a wrong re-acquisition
// starts a swap. Tennis seed 3 (RWRB took RFIN's point at its reappearance, RFRM hidden: one other
// distance each, misfit 0.2-0.6 against 0.0 exchanged for 10 frames, swapped for 86 frames):
// 99.05 -> 99.74 % (99.71 % with a total of 2, 99.73 % with 1.5; 0.5 exchanged a pair of
// seed 13 wrongly, 99.90 -> 99.73 %). Without the provisional condition seed 14's LWRA / LWRB,
// correctly labeled, were exchanged back and forth (one distance each favoured the exchange,
// 1.9 against 0.3) and seed 1's RELB / RFRM once (99.87 -> 98.05 %).
constexpr float kSwapEvidenceDrift = 0.05F;
// A candidate identified by the distance structure must also lie within this many gates of
// the hidden marker's prediction (a ghost near a mate fits the distances elsewhere). Measured
// over fault seeds 1-8 and 9-16 (docs/ENGINE.md): 2 -> 4 raised the tennis means from 96.0 /
// 98.8 % to 99.1 / 99.4 % and the others by up to 0.04 points; 6 and no bound were worse.
constexpr float kCandidatePredGates = 4.0F;
// Frames measured in a row after which a track's velocity is known (before: the young reach).
constexpr int kKnownVelocityRun = 3;
// The gate of a marker measured in the previous frame that lost its point in pass 1, in
// pass 2 and the candidate rules (best_prediction): this many times its gate, at most
// gate_max_mm. Measured on seeds 1-128 with 1.5, 2, 3, 4, 6 and gate_max_mm: 4 and 6 made no
// seed of the kneel, the sprint and the walk worse; on the serve 4 made 8 seeds worse, 6
// made 12; gate_max_mm made a kneel seed 0.28 points worse.
constexpr float kLostReachFactor = 4.0F;
// Distances measured for a point inside that reach to count as the marker continuing its track
// in check_consistency's established-marker rule.
constexpr int kReachMinChecked = 3;
// ambiguous_take: the marker's prediction must be nearer than this share of the other's;
// "no prediction" counts as infinitely far. Over fault seeds 1-16 (docs/ENGINE.md, step 9):
// the serve's seed 11 99.50 -> 99.85 %, seeds 9 and 12 -0.02 and -0.01 points (a wrist
// bar's two markers, both hidden, deferred for 2-4 frames); 0.8 left seed 11 as it was.
constexpr float kAmbiguousNearer = 0.5F;
constexpr float kNoPrediction = 1.0e9F;
// better_evidence_owner: another hidden marker takes the search's candidate when it fits with
// no distance broken and at least this many times m's measured distances, and this many more.
// The serve's fault seeds 1-64 (docs/ENGINE.md, step 9): 2 and 2 also gave LTOE's point to
// LHEE on 3 against 1 distances (seeds 7, 29, 60, wrongly: seed 60 99.86 -> 99.62 %); 3 and 3
// leave those and keep the 4 seeds mended.
constexpr int kEvidenceFactor = 3;
constexpr int kEvidenceMargin = 3;
// ambiguous_take: a prediction of m farther than this many gates from the candidate counts as
// none (the serve's seed 5: RTIB, its prediction 369 mm off with a 100 mm gate, took RTOE's
// point against the heel alone, which both fit, and held it for 25 frames; 99.76 -> 99.83 %).
// 2 gates: seed 11 99.85 -> 99.81 % (RASI, 193 mm off with a 100 mm gate, left for LASI).
constexpr float kAmbiguousFarGates = 3.0F;
// far_from_hidden_mates. Over fault seeds 1-16 (docs/ENGINE.md, step 9): the serve's seed 4
// 98.94 -> 99.55 %, no other seed of the four recordings or the arm changed. The predictions
// of mates hidden longer are too far off to rule anything out (a foot hidden 1.1 s, 1.5 m
// off): with 1 s seed 10 was unchanged and seed 4 99.51 %, with 0.5 s seed 4 unchanged; a
// gate without the floor dropped a wrist whose hand, measured the frame before, was
// predicted 49 mm off at 50 Hz (seed 10 99.83 -> 98.33 %); for markers with a prediction of
// their own the rule dropped seed 6 to 97.54 %.
constexpr float kMatePredMaxAgeS = 0.75F;
constexpr float kMatePredGates = 2.0F;
constexpr float kMatePredFloorMm = 50.0F;
// ... and for a marker with a prediction of its own (session 12), only mates hidden at most
// kMateRecentS, with a floor of kMateRecentFloorMm on their gate. The serve's seeds 1-96: 4
// better (seed 29 98.97 -> 99.44 %, RWRB's point 860-920 mm off RFIN's distance to RFIN's
// prediction, RFIN hidden 1-3 frames; seed 7, the hidden LTOE on a reflection 480 mm off on its
// one loose distance, LHEE hidden for that frame only, 99.75 -> 99.80 %), none worse; seeds
// 97-128 unchanged; kneel and walk unchanged, the sprint's seed 56 -0.01 points (at 250 Hz
// the 80 ms are 20 frames; counted in frames, 4, it was unchanged). A 70 mm floor: 9 better,
// 2 worse; 50 mm: seed 6 99.89 -> 99.10 % (LHEE's point turned down by a foot mate's 4-frame
// prediction at 50 Hz).
constexpr float kMateRecentS = 0.08F;
constexpr float kMateRecentFloorMm = 100.0F;
// A chirality sees the mirror image (or the right one) beyond this share of its learned
// minimum magnitude: noise and skin motion of a few millimetres stay inside.
constexpr float kChiralityMargin = 0.5F;
// Constraint tolerance below which a constraint counts for the mean-residual test (mm).
constexpr float kTightTolMm = 20.0F;
// A distance broken by the established-marker rule of check_consistency: a tight one beyond
// its tolerance, a loose one (across a joint) beyond twice (e in tolerances).
bool breaks_wide(float e, float tol_mm) noexcept {
  return std::fabs(e) > (tol_mm <= kTightTolMm ? 1.0F : 2.0F);
}
// Growth of a neighbour fit's expected error with the time the marker has been hidden (mm/s),
// for a fit whose neighbours move against the marker by kNeighbourDriftRefStdMm or more (the
// weighted RMS of their distance stds); tighter neighbours drift less, down to a quarter.
// The neighbours are weighted by 1 / (std^2 + 2 noise^2) (the spread of the distance). Against
// the unweighted fit with the full drift, fault seeds 1-16 pooled (docs/ENGINE.md): walk
// 100-200 ms 22.8 -> 12.3 mm, sprint 200-500 ms 31.2 -> 23.9 mm, kneel 200-500 ms 7.6 ->
// 6.7 mm; the weights alone let kneel seed 9's LTHDP (hidden 0.36 s, gate 100 mm) take a
// mate's point 76 mm away for 46 frames, the drift scaling keeps its gate where its error is.
// Its cost: the synthetic arm's seed 2 UA, 128 mm off after 115 ms with a 26 mm gate, stays
// unlabeled for 8 frames after it reappears. The even RMS of the residuals instead of the
// drift scaling kept the arm, but leaked ghosts on the walk (seed 8: 0.145 % of the output)
// and left 8 of the sprint's 16 seeds below 99.9 % (3 with the scaling).
constexpr float kNeighbourDriftMmPerS = 100.0F;
constexpr float kNeighbourDriftRefStdMm = 3.0F;
// Keeps a neighbour's weight finite for a noiseless model (mm^2; negligible otherwise).
constexpr float kMinWeightStd2Mm2 = 1.0e-6F;
// The neighbour fit is corrected by the distance constraints to measured neighbours: those
// with std at most this (mm) while the marker has been hidden less than the time below (s),
// all of them after. Pooled over fault seeds 1-8 (docs/ENGINE.md), against no correction:
// walk 100-200 ms 16.5 -> 12.9 mm, 200-500 ms 40.8 -> 15.4 mm; sprint 200-500 ms 61.9 ->
// 34.1 mm; kneel 0.5-1 s 16.4 -> 10.3 mm. Tight only: short gaps as good, long gaps worse;
// all from the start: kneel and tennis 100-200 ms worse (7.0 and 25.4 mm vs 6.6 and 22.2).
constexpr float kNeighbourTightStdMm = 3.0F;
constexpr float kNeighbourAllAfterS = 0.1F;
constexpr float kNoStdLimit = 1.0e30F;  // measured_constraints: every constraint
// Recent-distance test (check_consistency): a reference older than this tells nothing (s);
// distances drift against it at this rate while the marker is hidden (mm/s); no second chance
// for a point whose mean residual on the tight constraints exceeds this many times the limit.
constexpr float kRecentMaxAgeS = 1.0F;
constexpr float kRecentDriftMmPerS = 100.0F;
constexpr float kRecentMaxR2Factor = 2.0F;
// ... nor for one that misses a tight distance by more than this many tolerances (the mean
// needs two tight ones measured). Session 12: the walk's seed 32, the hidden L.Midfoot.Sup
// kept a reflection 114 mm off (L.Heel e = 2.4, 4 of 6 distances broken) for 10 frames,
// output leakage 0.162 -> 0.000 %; the serve's seeds 1-96 3 better by up to 0.01 points, none
// worse; kneel and sprint unchanged (3 gave the same on the serve but left the walk's case).
constexpr float kRecentMaxTightE = 2.0F;
// Hand-over from a provisional marker followed since its re-acquisition (see
// hand_to_hidden_neighbour): the neighbour's mean residual must be this many times lower
// (the serve over fault seeds 1-16: 99.681 % with 4 or 2, 99.676 % with 1 and two distances).
constexpr float kFollowedHandOverMargin = 4.0F;
// A marker trades its point for a free one (take_fitting_free_point) within this many gates
// of its prediction whose residual is this many times lower (the serve over fault seeds 1-16:
// 2 gates 99.710 %, 1.5 the same, 4 99.710 % with seed 14 leaking; margin 4 against 2 and 8:
// 99.707 and 99.706 %).
constexpr float kFreePointGates = 2.0F;
constexpr float kFreePointMargin = 4.0F;
// The trade is also open to a provisional marker whose point breaks no distance, when at least
// this many are measured (the serve over fault seeds 1-16: seed 7's output leakage 0.134 ->
// 0.117 %, seed 3's 0.061 -> 0.049 %, nothing lower; 2 gave the same), with this margin
// (3 against 4: seed 4 99.58 -> 99.70 %, STRN on a reflection 31 mm beside it, misfit 1.13
// against 0.32 over 8 distances, for 5 frames and then unlabeled for 35; 2.5 let seed 10
// leak 0.003 points more).
constexpr int kFreePointMinChecked = 3;
constexpr float kFreePointNoBreakMargin = 3.0F;
// ... and not when its own point's mean squared residual per distance is below this (RMS
// e ~ 0.3): the reflections taken in the cases above had 0.14 (seed 4, STRN) and 0.25
// (seed 7, RUPA). Serve seeds 1-128: 4 better, none worse; as sums of 0.4 and 0.6 over the
// distances 4 better and 1 worse; 0.15 and 0.2 per distance 1 and 2 better, 2 and 5 worse.
constexpr float kFreePointNoBreakMinMisfit = 0.1F;
// ... and for a provisional marker whose point breaks a distance, the free point may lie this
// far from the prediction whatever the gate (a reflection follows a marker at up to 60 mm in
// the default fault profile). Session 12, seeds 1-128: the walk's seed 110 98.92 -> 99.98 %
// (R.Wrist.Med on a reflection 39 mm beside it for 30 frames), the serve 5 seeds better by
// up to 0.09 points, none worse; kneel and sprint unchanged. For every provisional marker
// (broken distance or not): the serve 7 better, 5 worse.
constexpr float kFreePointReachFloorMm = 80.0F;
// check_consistency: a provisional marker whose point breaks a loose distance by more than this
// many tolerances, to a neighbour that vouches for its own point, drops it (breaks_grossly).
// The serve over fault seeds 1-16: seed 7's output leakage 0.117 -> 0.092 %, nothing else
// changed; 3.5 misses seed 7's case (e = -3.2); with tight distances too, seed 13 99.90 ->
// 99.88 % (a wrist bar's RWRA dropped against RWRB).
constexpr float kGrossBreakTol = 3.0F;
// check_consistency's limit on a provisional marker's mean squared residual is this many
// times provisional_max_r2 when only two tight distances are measured.
constexpr float kTwoTightR2Factor = 2.0F;
// Near-prediction identification of a candidate the structured search left (one constraint
// broken by skin stretch at speed): only for a marker hidden at most kNearMaxGapS (the reach
// of a longer gap's gate lets near ghosts in: without the bound tennis seed 1 leaked 3.04 %
// instead of 1.36 %, with a 2-gate reach), with at least kNearMinChecked constraints checked,
// at most one broken, and a mean squared residual on the tight ones of at most kNearMaxR2.
constexpr float kNearMaxGapS = 0.1F;
constexpr int kNearMinChecked = 3;
constexpr float kNearMaxR2 = 1.0F;
// The same rule for a never-seen marker (no prediction): one distance more.
constexpr int kUnseenMinChecked = kNearMinChecked + 1;
// reidentify_region: frames a marker's point must break a distance before its group is
// labeled again (in an earlier form of the rule, 3 and 5 gave the same on the serve's fault
// seeds 1-16 and 17-40, 7 and 10 fewer repairs on 17-40), broken distances the old labeling
// must have, and how much better (mean e^2 per pair) the new one must fit.
constexpr int kRegionBreakFrames = 5;
constexpr int kRegionMinBroken = 2;
constexpr float kRegionGain = 2.0F;
// With one broken distance only, the new labeling must fit this much better (session 12, the
// serve's fault seeds 1-64: 2x mended 19 seeds and spoilt 17, 4x 16 and 11, 8x 15 and 2, 12x
// 15 and none, 16x 14 and none).
constexpr float kRegionGainOneBroken = 12.0F;
// A candidate track that lived this many frames unidentified starts the search that completes
// its group (at most kRegionMaxSearches a frame); the group's new labeling may not fit worse
// on average than kRegionCompleteR2 x the old one. A group or a candidate is searched again
// every kRegionRetryFrames frames while it lasts: a group the search cannot mend (a skin
// marker stretched for a while) costs one search in four frames (in the callgrind benchmark,
// 64 markers + 16 ghosts, an earlier form of the rule that searched every frame cost 0.25k
// instructions per frame more).
constexpr int kRegionCandidateAge = 5;
constexpr int kRegionMaxSearches = 2;
constexpr int kRegionRetryFrames = 4;
constexpr float kRegionCompleteR2 = 1.0F;
// A rigid cluster's layout rejects a mirror image from this many members on (three points fit
// a triangle's mirror image too).
constexpr std::size_t kMinChiralMembers = 4;

}  // namespace

Status Engine::configure(const MarkerModel& model, const EngineConfig& config) noexcept {
  configured_ = false;
  if (model.validate() != Status::kOk || !(config.rate_hz > 0.0F) || config.blend_frames < 1 ||
      config.blend_frames > dsp::kMaxBlendFrames || config.avg_velocity_n < 1 ||
      config.avg_velocity_n >= dsp::kMaxPredictorHistory || !(config.gate_min_mm > 0.0F) ||
      config.gate_max_mm < config.gate_min_mm || config.confirm_frames < 1 ||
      config.candidate_max_age < config.confirm_frames || !(config.gate_sigma > 0.0F) ||
      !(config.max_speed_mm_per_s > 0.0F) || config.scratch_budget == 0 ||
      config.candidate_budget == 0) {
    return Status::kInvalidArgument;
  }
  model_ = model;
  config_ = config;
  kalman_ = dsp::default_kalman_params(dsp::KalmanOrder::kAcceleration, config.rate_hz);
  kalman_.measurement_noise_mm = std::max(model.noise_mm, 0.05F);
  avp_params_ = dsp::AverageVelocityParams{};
  avp_params_.n_diffs = config.avg_velocity_n;
  {
    dsp::Kalman3 probe;
    dsp::AverageVelocityPredictor avp;
    dsp::ReappearanceBlend blend;
    if (probe.configure(kalman_) != Status::kOk || avp.configure(avp_params_) != Status::kOk ||
        blend.configure(config.blend_frames) != Status::kOk) {
      return Status::kInvalidArgument;
    }
  }
  innov_alpha_ = 1.0F - std::pow(1.0F - kInnovAlpha200Hz, 200.0F / config.rate_hz);
  sid_reach_mm_ = config.max_speed_mm_per_s / config.rate_hz + config.gate_min_mm;
  near_max_gap_frames_ = std::max(1, static_cast<int>(std::lround(kNearMaxGapS * config.rate_hz)));
  max_predict_frames_ = config.max_predict_frames > 0
                            ? config.max_predict_frames
                            : static_cast<int>(std::lround(2.0F * config.rate_hz));
  if (config.far_ghost_mm > 0.0F) {
    far_ghost_mm_ = config.far_ghost_mm;
  } else if (model.extent_mm > 0.0F) {
    far_ghost_mm_ = 1.25F * model.extent_mm + 100.0F;
  } else {
    far_ghost_mm_ = 3000.0F;
  }
  for (auto& a : adj_) {
    a.clear();
  }
  for (std::size_t m = 0; m < model.marker_count; ++m) {
    auto& list = adj_[m];
    for (const DistanceConstraint& c : model.constraints) {
      if (c.a != m && c.b != m) {
        continue;
      }
      Neighbor nb;
      nb.other = c.a == m ? c.b : c.a;
      nb.mean_mm = c.mean_mm;
      nb.std_mm = c.std_mm;
      nb.tol_mm = config.constraint_margin_std *
                      std::sqrt(c.std_mm * c.std_mm + 2.0F * model.noise_mm * model.noise_mm) +
                  config.constraint_tol_mm;
      nb.tol_lo_mm = c.tol_below_mm(nb.tol_mm);
      nb.tol_hi_mm = c.tol_above_mm(nb.tol_mm);
      if (!list.full()) {
        (void)list.push_back(nb);
        continue;
      }
      std::size_t worst = 0;
      for (std::size_t k = 1; k < list.size(); ++k) {
        if (list[k].std_mm > list[worst].std_mm) {
          worst = k;
        }
      }
      if (nb.std_mm < list[worst].std_mm) {
        list[worst] = nb;
      }
    }
  }
  cluster_of_.fill(-1);
  member_index_.fill(-1);
  for (std::size_t c = 0; c < model.clusters.size(); ++c) {
    for (std::size_t i = 0; i < model.clusters[c].members.size(); ++i) {
      cluster_of_[model.clusters[c].members[i]] = static_cast<std::int8_t>(c);
      member_index_[model.clusters[c].members[i]] = static_cast<std::int8_t>(i);
    }
  }
  ScratchParams sp;
  sp.margin_std = config.constraint_margin_std;
  sp.tol_mm = config.constraint_tol_mm;
  sp.rigid_tol_mm = std::max(10.0F, 6.0F * model.noise_mm);
  if (scratch_.configure(&model_, sp) != Status::kOk) {
    return Status::kInvalidArgument;
  }
  configured_ = true;
  reset();
  return Status::kOk;
}

void Engine::reset() noexcept {
  for (std::size_t m = 0; m < kMaxMarkers; ++m) {
    Track& t = tracks_[m];
    t.state = TrackState::kUnseen;
    if (configured_ && m < model_.marker_count) {
      (void)t.kf.configure(kalman_);
      (void)t.avp.configure(avp_params_);
      (void)t.blend.configure(config_.blend_frames);
    }
    t.point = -1;
    t.src = PredictionSource::kNone;
    t.source_id = 0;
    t.since_meas = 0;
    t.gap_before = 0;
    t.had_output = false;
    t.snap_mask = 0;
    t.nsnap_mask = 0;
    t.tsnap_mask = 0;
    t.last_established = false;
    t.fit_once = false;
    t.weak = false;
    t.innov_ms_mm2 = 0.0F;
    t.since_acquired = 0;
    t.run = 0;
    t.swap_evidence = 0.0F;
    t.swap_partner = -1;
  }
  for (Candidate& c : cands_) {
    c.alive = false;
  }
  frames_ = 0;
  last_frame_number_ = 0;
  scratch_runs_ = 0;
  scratch_frame_ = ~std::uint64_t{0};
  scratch_job_ = false;
  job_n_ = 0;
}

int Engine::tracked_count() const noexcept {
  int n = 0;
  for (std::size_t m = 0; m < model_.marker_count; ++m) {
    n += tracks_[m].point >= 0 ? 1 : 0;
  }
  return n;
}

void Engine::step(const PointFrame& in, MarkerFrame& out) noexcept {
  out.frame_number = in.frame_number;
  out.stamp_us = in.stamp_us;
  if (!configured_) {
    out.markers.clear();
    out.counters = FrameCounters{};
    out.health = Health::kLost;
    return;
  }
  counters_ = FrameCounters{};
  corrections_.clear();
  advance_ = 1;
  if (frames_ > 0 && in.frame_number > last_frame_number_) {
    const std::uint64_t d = in.frame_number - last_frame_number_;
    advance_ = static_cast<int>(std::min<std::uint64_t>(d, kMaxAdvance));
  }
  last_frame_number_ = in.frame_number;
  ++frames_;

  npts_ = std::min(in.points.size(), kMaxPoints);
  for (std::size_t p = 0; p < npts_; ++p) {
    pts_[p] = in.points[p].pos_mm;
    sids_[p] = in.points[p].source_id;
    owner_[p] = -1;
    fate_[p] = PointFate::kGhost;
    point_cand_[p] = -1;
    if (!pts_[p].allFinite()) {
      owner_[p] = -2;  // unusable: a ghost by definition
      ++counters_.ghosts_rejected;
    }
  }

  time_update(advance_);
  nlive_cands_ = 0;
  for (std::size_t k = 0; k < kMaxPoints; ++k) {
    if (cands_[k].alive) {
      live_cands_[nlive_cands_++] = static_cast<std::int16_t>(k);
    }
  }
  match_live_candidates();
  std::size_t nrows = 0;
  for (std::size_t m = 0; m < model_.marker_count; ++m) {
    const TrackState s = tracks_[m].state;
    if ((s == TrackState::kAvailable || s == TrackState::kBlending) &&
        tracks_[m].since_meas == advance_) {
      rows_[nrows++] = static_cast<std::int16_t>(m);
    }
  }
  associate(rows_.data(), nrows, true);
  return_reached_points();
  if (nrows == 0 && model_.has_structure()) {
    // Total loss (nothing was measured in the previous frame): the model's structure labels
    // the cloud; predictions that drifted for a while would only guess.
    identify_from_scratch();
  }
  nrows = 0;
  // The points the markers hold when the hidden ones are predicted (see the recomputation
  // below).
  std::array<std::int16_t, kMaxMarkers> point_at_prediction;
  for (std::size_t m = 0; m < model_.marker_count; ++m) {
    Track& t = tracks_[m];
    point_at_prediction[m] = static_cast<std::int16_t>(t.point);
    if (t.point >= 0 || t.state == TrackState::kUnseen) {
      continue;
    }
    best_prediction(m);
    if (t.src != PredictionSource::kNone) {
      rows_[nrows++] = static_cast<std::int16_t>(m);
    }
  }
  associate(rows_.data(), nrows, true);
  hand_to_hidden_neighbour();
  repair_swaps();
  repair_mirrors();
  reidentify_region();
  check_consistency();
  handle_leftovers();
  // Hidden markers whose prediction came before pass 2 may now have better sources (members
  // identified late); recompute for the output. A prediction depends on the marker's own
  // track and on which points its cluster members and constraint neighbours hold: when none
  // of those changed since, recomputing gives the same result (a rigid fit each: the cost of
  // frames with many hidden markers).
  const auto inputs_unchanged = [&](std::size_t m) {
    if (point_at_prediction[m] >= 0) {
      return false;  // measured then (dropped since): not predicted yet
    }
    const int c = cluster_of_[m];
    if (c >= 0) {
      for (const MarkerIndex o : model_.clusters[static_cast<std::size_t>(c)].members) {
        if (tracks_[o].point != point_at_prediction[o]) {
          return false;
        }
      }
    }
    for (const Neighbor& nb : adj_[m]) {
      if (tracks_[nb.other].point != point_at_prediction[nb.other]) {
        return false;
      }
    }
    return true;
  };
  for (std::size_t m = 0; m < model_.marker_count; ++m) {
    Track& t = tracks_[m];
    if (t.point < 0 && t.state != TrackState::kUnseen && t.state != TrackState::kLost &&
        !inputs_unchanged(m)) {
      best_prediction(m);
    }
  }
  if (scratch_job_ && scratch_frame_ != frames_) {
    scratch_job_ = false;  // markers came back another way: the search is moot
  }
  update_tracks();
  write_output(in, out);
}

void Engine::time_update(int advance) noexcept {
  for (std::size_t m = 0; m < model_.marker_count; ++m) {
    Track& t = tracks_[m];
    t.point = -1;
    t.clean = false;
    t.unfit = false;
    t.gap_before = 0;
    t.src = PredictionSource::kNone;
    if (t.state == TrackState::kUnseen) {
      continue;
    }
    t.since_meas += advance;
    if (t.state == TrackState::kLost) {
      continue;
    }
    for (int k = 0; k < advance; ++k) {
      t.kf.predict();
    }
    own_prediction(t, advance);
    t.pred_mm = t.own_mm;
    t.pred_err_mm = t.own_err_mm;
    t.src = PredictionSource::kOwnHistory;
    const float noise = model_.noise_mm;
    const float sigma = std::sqrt(noise * noise + t.own_err_mm * t.own_err_mm);
    t.gate_mm = std::clamp(config_.gate_sigma * sigma, config_.gate_min_mm, config_.gate_max_mm);
    t.error_gate_mm = t.gate_mm;
    if (t.run < kKnownVelocityRun && t.since_meas == advance) {
      // Velocity not known yet: the marker may have moved as far as the fastest motion allows.
      const float reach =
          config_.max_speed_mm_per_s * static_cast<float>(advance) / config_.rate_hz;
      t.gate_mm = std::max(t.gate_mm, std::min(reach, 2.0F * config_.gate_max_mm));
    }
  }
}

void Engine::own_prediction(Track& t, int advance) noexcept {
  const float dt = 1.0F / config_.rate_hz;
  if (t.since_meas <= advance) {
    // Measured in the previous step: the filter's one-step prediction, its error from the
    // recent innovations (how predictable this marker has been).
    t.own_mm = t.kf.position_mm();
    const float s = t.kf.position_std_mm();
    t.own_err_mm = std::sqrt(s * s + t.innov_ms_mm2);
    return;
  }
  const float tk = static_cast<float>(t.since_meas) * dt;
  const float growth = 0.5F * config_.own_accel_mm_per_s2 * tk * tk;
  t.own_err_mm =
      std::min(std::sqrt(t.innov_ms_mm2) + model_.noise_mm + growth, config_.gate_max_mm);
  if (config_.own_predictor == OwnPredictor::kKalman || !t.avp.frozen()) {
    t.own_mm = t.kf.position_mm();
    return;
  }
  t.own_mm = t.avp.predict(t.since_meas);
}

void Engine::best_prediction(std::size_t m) noexcept {
  Track& t = tracks_[m];
  // The rigid and neighbour snapshots (members and neighbours at the marker's last measured
  // frame) are kept by update_tracks every frame the marker is measured.
  if (!t.avp.frozen() && t.avp.size() > 0) {
    (void)t.avp.freeze();
  }
  if (t.state != TrackState::kLost) {
    // In the frame a marker is lost, its own prediction is the filter's one-step prediction
    // that pass 1 used; the average velocity takes over from the next frame (own_prediction).
    // The average over 12 frames lags a sudden acceleration: the serve's pooled lag-0 fill
    // error at <= 25 ms was 29.0 mm with it for that frame, 16.5 mm without.
    own_prediction(t, advance_);
  }
  Vec3f pos = Vec3f::Zero();
  float err = 0.0F;
  if (config_.use_rigid && rigid_prediction(m, &pos, &err)) {
    t.src = PredictionSource::kRigid;
  } else if (t.state != TrackState::kLost && t.since_meas <= max_predict_frames_ &&
             config_.use_neighbour_fit && neighbour_prediction(m, &pos, &err)) {
    t.src = PredictionSource::kNeighbours;
  } else if (t.state != TrackState::kLost && t.since_meas <= max_predict_frames_ &&
             config_.use_constraints && constraint_prediction(m, &pos, &err)) {
    t.src = PredictionSource::kConstraints;
  } else if (t.state != TrackState::kLost && t.since_meas <= max_predict_frames_) {
    pos = t.own_mm;
    err = t.own_err_mm;
    t.src = PredictionSource::kOwnHistory;
  } else {
    t.src = PredictionSource::kNone;
    return;
  }
  t.pred_mm = pos;
  t.pred_err_mm = err;
  const float noise = model_.noise_mm;
  const float sigma = std::sqrt(noise * noise + err * err);
  t.gate_mm = std::clamp(config_.gate_sigma * sigma, config_.gate_min_mm, config_.gate_max_mm);
  if (followed_last_frame(m)) {
    // Measured in the previous frame, its point not found in pass 1: it moved past its gate
    // (a sudden acceleration, a jitter of the reconstruction) or it is hidden now. Its
    // one-frame-old track is better evidence than the prediction of a marker hidden for
    // longer, so in pass 2 and in the candidate rules its reach is kLostReachFactor gates.
    // Case: the kneel's seed 60, RFTF at rest (gate 4.0 mm) with its point 4.2 mm off; RFTM,
    // hidden 13 frames, took it at 0.96 of its 54 mm gate and held it for 13 frames. Not for
    // a young track: its gate is already the reach of the fastest motion.
    t.gate_mm = std::min(kLostReachFactor * t.gate_mm, config_.gate_max_mm);
  }
}

namespace {

// Rigid fit that survives one bad member (a ghost taken by a cluster mate): when the residual
// is high and a member can be spared, the fit leaving out the worst member is used.
dsp::RigidFitResult robust_fit(const Vec3f* ref, const Vec3f* obs, std::size_t count,
                               std::uint32_t mask, float ok_rms_mm,
                               const float* weights = nullptr) noexcept {
  dsp::RigidFitResult best = dsp::fit_rigid_weighted(ref, obs, weights, count, mask);
  if (best.status != dsp::RigidFitStatus::kOk || best.rms_residual_mm <= ok_rms_mm ||
      std::popcount(mask) < 4) {
    return best;
  }
  for (std::size_t i = 0; i < count; ++i) {
    if ((mask & (1U << i)) == 0U) {
      continue;
    }
    const dsp::RigidFitResult f =
        dsp::fit_rigid_weighted(ref, obs, weights, count, mask & ~(1U << i));
    if (f.status == dsp::RigidFitStatus::kOk && f.rms_residual_mm < best.rms_residual_mm) {
      best = f;
    }
  }
  return best;
}

}  // namespace

float Engine::neighbour_weight(float std_mm) const noexcept {
  return 1.0F / (std_mm * std_mm + 2.0F * model_.noise_mm * model_.noise_mm + kMinWeightStd2Mm2);
}

bool Engine::rigid_prediction(std::size_t m, Vec3f* pos, float* err) const noexcept {
  const int c = cluster_of_[m];
  if (c < 0) {
    return false;
  }
  const Cluster& cl = model_.clusters[static_cast<std::size_t>(c)];
  const auto self = static_cast<std::size_t>(member_index_[m]);
  std::array<Vec3f, kMaxClusterMembers> obs{};
  std::uint32_t visible = 0;
  for (std::size_t i = 0; i < cl.members.size(); ++i) {
    const int p = tracks_[cl.members[i]].point;
    if (i != self && p >= 0) {
      obs[i] = pts_[static_cast<std::size_t>(p)];
      visible |= 1U << i;
    }
  }
  const Track& t = tracks_[m];
  const float ok_rms = 2.0F * model_.noise_mm + 2.0F;
  const std::uint32_t common = visible & t.snap_mask & ~(1U << self);
  if (std::popcount(common) >= 3 && t.state != TrackState::kLost) {
    // The layout as it was when this marker was last seen (follows skin and subject).
    const dsp::RigidFitResult fit =
        robust_fit(t.snap_mm.data(), obs.data(), cl.members.size(), common, ok_rms);
    if (fit.status == dsp::RigidFitStatus::kOk) {
      *pos = fit.transform.apply(t.snap_mm[self]);
      *err = model_.noise_mm + 2.0F * fit.rms_residual_mm;
      return true;
    }
  }
  if (std::popcount(visible) >= 3) {
    const dsp::RigidFitResult fit =
        robust_fit(cl.layout_mm.data(), obs.data(), cl.members.size(), visible, ok_rms);
    if (fit.status == dsp::RigidFitStatus::kOk) {
      *pos = fit.transform.apply(cl.layout_mm[self]);
      *err = 2.0F * model_.noise_mm + 2.0F * fit.rms_residual_mm;
      return true;
    }
  }
  return false;
}

bool Engine::neighbour_prediction(std::size_t m, Vec3f* pos, float* err) const noexcept {
  const Track& t = tracks_[m];
  std::array<Vec3f, kMaxNeighbors> ref{};
  std::array<Vec3f, kMaxNeighbors> obs{};
  // Weighted by how rigidly each neighbour moves with the marker: the model includes loose
  // pairs across the body (they connect the constraint graph for identification), and a walk's
  // shank fitted evenly to its own rear marker and four upper-body markers a metre away
  // followed the trunk (L.Shank.Front, 38 mm off within 0.1 s).
  std::array<float, kMaxNeighbors> w{};
  float wsum = 0.0F;
  std::size_t n = 0;
  for (std::size_t k = 0; k < adj_[m].size(); ++k) {
    const int p = reference_point(adj_[m][k].other);
    if (p >= 0 && (t.nsnap_mask & (1U << k)) != 0U) {
      ref[n] = t.nsnap_mm[k];
      obs[n] = pts_[static_cast<std::size_t>(p)];
      w[n] = neighbour_weight(adj_[m][k].std_mm);
      wsum += w[n];
      ++n;
    }
  }
  if (n < 3) {
    return false;
  }
  const auto mask = static_cast<std::uint32_t>((1UL << n) - 1UL);
  const float ok_rms = 2.0F * model_.noise_mm + 2.0F;
  const dsp::RigidFitResult fit = robust_fit(ref.data(), obs.data(), n, mask, ok_rms, w.data());
  if (fit.status != dsp::RigidFitStatus::kOk) {
    return false;
  }
  *pos = fit.transform.apply(t.last_meas_mm);
  // The fit carries the marker with neighbours that may sit on other segments (a joint bends
  // while it is hidden): the study's distance correction then pulls it back to the distances
  // it must keep. Early in a gap only the tight (same-segment) constraints; later all of them.
  const bool all = static_cast<float>(t.since_meas) / config_.rate_hz >= kNeighbourAllAfterS;
  dsp::NeighbourList list;
  (void)measured_constraints(m, all ? kNoStdLimit : kNeighbourTightStdMm, &list);
  if (!list.empty()) {
    *pos = dsp::correct_distances(*pos, list).pos_mm;
  }
  // Skin markers drift against their neighbours while hidden: the error grows with the gap
  // (slower for neighbours that move rigidly with the marker).
  const float wstd = std::sqrt(static_cast<float>(n) / wsum);
  const float drift =
      kNeighbourDriftMmPerS * std::clamp(wstd / kNeighbourDriftRefStdMm, 0.25F, 1.0F);
  *err = model_.noise_mm + 2.0F * fit.rms_residual_mm +
         drift * static_cast<float>(t.since_meas) / config_.rate_hz;
  return true;
}

float Engine::measured_constraints(std::size_t m, float max_std_mm,
                                   dsp::NeighbourList* list) const noexcept {
  float max_std = 0.0F;
  for (const Neighbor& nb : adj_[m]) {
    const int p = reference_point(nb.other);
    if (p < 0 || nb.std_mm > max_std_mm) {
      continue;
    }
    dsp::DistanceConstraint c;
    c.neighbour_mm = pts_[static_cast<std::size_t>(p)];
    c.mean_mm = nb.mean_mm;
    c.std_mm = nb.std_mm;
    if (list->push_back(c) != Status::kOk) {
      break;
    }
    max_std = std::max(max_std, nb.std_mm);
  }
  return max_std;
}

bool Engine::constraint_prediction(std::size_t m, Vec3f* pos, float* err) const noexcept {
  const Track& t = tracks_[m];
  dsp::NeighbourList list;
  const float max_std = measured_constraints(m, kNoStdLimit, &list);
  if (list.empty()) {
    return false;
  }
  const dsp::DistanceCorrectionResult r = dsp::correct_distances(t.own_mm, list);
  *pos = r.pos_mm;
  *err = t.own_err_mm;
  if (list.size() >= 3) {
    *err = std::min(t.own_err_mm, 2.0F * model_.noise_mm + 3.0F * max_std + 5.0F);
  }
  return true;
}

void Engine::associate(const std::int16_t* rows, std::size_t nrows, bool /*use_pred*/) noexcept {
  std::size_t ncols = 0;
  for (std::size_t p = 0; p < npts_; ++p) {
    if (owner_[p] == -1) {
      free_cols_[ncols++] = static_cast<std::int16_t>(p);
    }
  }
  if (nrows == 0 || ncols == 0) {
    return;
  }
  // Gating into a dense normalised cost matrix and a union-find over rows + columns.
  const std::size_t nodes = nrows + ncols;
  for (std::size_t k = 0; k < nodes; ++k) {
    uf_[k] = static_cast<std::int16_t>(k);
  }
  auto find = [this](std::size_t x) {
    while (static_cast<std::size_t>(uf_[x]) != x) {
      uf_[x] = uf_[static_cast<std::size_t>(uf_[x])];
      x = static_cast<std::size_t>(uf_[x]);
    }
    return x;
  };
  // Candidate points per marker from a sweep over the points sorted by x (only the slab
  // [x - gate, x + gate] is examined), plus the point that keeps its source id (a hash table
  // from id to the first free column with it): O(M log P + P log P + edges) instead of O(M P).
  struct XKey {
    float x;
    std::int16_t col;
  };
  std::array<XKey, kMaxPoints> by_x;
  for (std::size_t c = 0; c < ncols; ++c) {
    by_x[c] = XKey{pts_[static_cast<std::size_t>(free_cols_[c])].x(), static_cast<std::int16_t>(c)};
  }
  std::sort(by_x.begin(), by_x.begin() + static_cast<std::ptrdiff_t>(ncols),
            [](const XKey& l, const XKey& r) { return l.x < r.x; });
  // Open addressing, twice the columns: with ids repeated among the free points the lowest
  // column wins.
  constexpr std::size_t kSidSlots = 2 * kMaxPoints;
  constexpr int kSidShift = 32 - std::countr_zero(kSidSlots);
  std::array<std::int16_t, kSidSlots> sid_col;
  sid_col.fill(-1);
  const auto sid_slot = [](std::uint32_t sid) {
    return static_cast<std::size_t>((sid * 2654435761U) >> kSidShift);
  };
  for (std::size_t c = 0; c < ncols; ++c) {
    const std::uint32_t sid = sids_[static_cast<std::size_t>(free_cols_[c])];
    if (sid == 0) {
      continue;  // never looked up
    }
    std::size_t h = sid_slot(sid);
    while (sid_col[h] >= 0 &&
           sids_[static_cast<std::size_t>(free_cols_[static_cast<std::size_t>(sid_col[h])])] !=
               sid) {
      h = (h + 1) & (kSidSlots - 1);
    }
    if (sid_col[h] < 0) {
      sid_col[h] = static_cast<std::int16_t>(c);
    }
  }
  // The gated edges row by row (row r: [row_edge_[r], row_edge_[r + 1]), column edge_col_,
  // cost dist_): a dense rows x columns matrix would be mostly kNoEdge, filled every frame.
  std::size_t nedges = 0;
  const auto add_edge = [&](std::size_t r, std::size_t c, float cost) {
    edge_col_[nedges] = static_cast<std::int16_t>(c);
    dist_[nedges] = cost;
    ++nedges;
    const std::size_t ra = find(r);
    const std::size_t rb = find(nrows + c);
    if (ra != rb) {
      uf_[ra] = static_cast<std::int16_t>(rb);
    }
  };
  for (std::size_t r = 0; r < nrows; ++r) {
    row_edge_[r] = static_cast<std::int32_t>(nedges);
    const Track& t = tracks_[static_cast<std::size_t>(rows[r])];
    const float g = t.gate_mm;
    const float g2 = g * g;
    const float x0 = t.pred_mm.x() - g;
    const float x1 = t.pred_mm.x() + g;
    // First key >= x0 (std::lower_bound, without its unpredictable branches).
    const XKey* base = by_x.data();
    for (std::size_t len = ncols; len > 1;) {
      const std::size_t half = len / 2;
      base = base[half].x < x0 ? base + half : base;
      len -= half;
    }
    std::size_t k = static_cast<std::size_t>(base - by_x.data()) + (base->x < x0 ? 1U : 0U);
    for (; k < ncols && by_x[k].x <= x1; ++k) {
      const auto c = static_cast<std::size_t>(by_x[k].col);
      const auto p = static_cast<std::size_t>(free_cols_[c]);
      const float d2 = (pts_[p] - t.pred_mm).squaredNorm();
      if (d2 < g2 && !ghost_beside(static_cast<std::size_t>(rows[r]), p, d2)) {
        const bool same_id = sids_[p] != 0 && sids_[p] == t.source_id;
        add_edge(r, c, d2 / g2 - (same_id ? config_.source_id_bonus : 0.0F));
      }
    }
    if (t.source_id == 0) {
      continue;
    }
    // A point that keeps the marker's source id may lie outside the gate (a sudden
    // acceleration the prediction missed) as long as the motion is physically possible.
    std::size_t h = sid_slot(t.source_id);
    while (sid_col[h] >= 0 &&
           sids_[static_cast<std::size_t>(free_cols_[static_cast<std::size_t>(sid_col[h])])] !=
               t.source_id) {
      h = (h + 1) & (kSidSlots - 1);
    }
    if (sid_col[h] < 0) {
      continue;
    }
    const auto c = static_cast<std::size_t>(sid_col[h]);
    bool in_gate = false;
    for (std::size_t e = static_cast<std::size_t>(row_edge_[r]); e < nedges; ++e) {
      in_gate = in_gate || static_cast<std::size_t>(edge_col_[e]) == c;
    }
    if (in_gate) {
      continue;  // inside the gate: done above
    }
    const auto p = static_cast<std::size_t>(free_cols_[c]);
    const float d2 = (pts_[p] - t.pred_mm).squaredNorm();
    const float reach = sid_reach_mm_ * static_cast<float>(t.since_meas);
    if (d2 < reach * reach && !ghost_beside(static_cast<std::size_t>(rows[r]), p, d2)) {
      add_edge(r, c, 0.99F - config_.source_id_bonus);
    }
  }
  row_edge_[nrows] = static_cast<std::int32_t>(nedges);
  // Components as linked lists of their rows and columns (one pass over the nodes), solved
  // separately; most are one marker and its point, taken directly.
  for (std::size_t k = 0; k < nodes; ++k) {
    comp_head_row_[k] = -1;
    comp_head_col_[k] = -1;
  }
  for (std::size_t r = nrows; r-- > 0;) {
    const std::size_t root = find(r);
    comp_next_[r] = comp_head_row_[root];
    comp_head_row_[root] = static_cast<std::int16_t>(r);
  }
  for (std::size_t c = ncols; c-- > 0;) {
    const std::size_t root = find(nrows + c);
    comp_next_[nrows + c] = comp_head_col_[root];
    comp_head_col_[root] = static_cast<std::int16_t>(c);
  }
  for (std::size_t root = 0; root < nodes; ++root) {
    if (comp_head_row_[root] < 0 || comp_head_col_[root] < 0) {
      continue;
    }
    std::size_t cr = 0;
    std::size_t cc = 0;
    for (std::int16_t r = comp_head_row_[root]; r >= 0;
         r = comp_next_[static_cast<std::size_t>(r)]) {
      comp_rows_[cr++] = r;
    }
    for (std::int16_t c = comp_head_col_[root]; c >= 0;
         c = comp_next_[nrows + static_cast<std::size_t>(c)]) {
      col_local_[static_cast<std::size_t>(c)] = static_cast<std::int16_t>(cc);
      comp_cols_[cc++] = c;
    }
    if (cr == 1 && cc == 1) {
      const auto r = static_cast<std::size_t>(comp_rows_[0]);
      const auto c = static_cast<std::size_t>(comp_cols_[0]);
      // Every edge of the row goes to this one column (and there is one, or no component).
      if (dist_[static_cast<std::size_t>(row_edge_[r])] < 1.0F) {
        assign(static_cast<std::size_t>(rows[r]), free_cols_[c],
               sids_[static_cast<std::size_t>(free_cols_[c])]);
      }
      continue;
    }
    std::fill(cost_.begin(), cost_.begin() + static_cast<std::ptrdiff_t>(cr * cc), kNoEdge);
    for (std::size_t i = 0; i < cr; ++i) {
      const auto r = static_cast<std::size_t>(comp_rows_[i]);
      for (auto e = static_cast<std::size_t>(row_edge_[r]);
           e < static_cast<std::size_t>(row_edge_[r + 1]); ++e) {
        const auto j = static_cast<std::size_t>(col_local_[static_cast<std::size_t>(edge_col_[e])]);
        cost_[i * cc + j] = dist_[e];
      }
    }
    (void)solver_.solve(cost_.data(), cr, cc, 1.0F, row_to_col_.data());
    for (std::size_t i = 0; i < cr; ++i) {
      if (row_to_col_[i] < 0) {
        continue;
      }
      const auto m = static_cast<std::size_t>(rows[static_cast<std::size_t>(comp_rows_[i])]);
      const auto c = static_cast<std::size_t>(comp_cols_[static_cast<std::size_t>(row_to_col_[i])]);
      assign(m, free_cols_[c], sids_[static_cast<std::size_t>(free_cols_[c])]);
    }
  }
}

void Engine::return_reached_points() noexcept {
  // The serve's seed 6: RWRB, re-acquired the frame before and hidden again, reached RFIN's
  // point 120 mm from its last position with its 200 mm young-track reach; RFIN, 115 mm off
  // its prediction at 50 Hz, had no edge to it and lost its point for 200 frames.
  const std::size_t n = model_.marker_count;
  for (std::size_t m = 0; m < n; ++m) {
    Track& t = tracks_[m];
    if (t.point < 0 || t.run >= kKnownVelocityRun || t.since_meas != advance_) {
      continue;
    }
    const auto p = static_cast<std::size_t>(t.point);
    const float d = (pts_[p] - t.pred_mm).norm();
    if (d <= t.error_gate_mm) {
      continue;
    }
    std::size_t owner = n;
    float best = d;
    for (std::size_t o = 0; o < n; ++o) {
      const Track& u = tracks_[o];
      if (o == m || u.point >= 0 || u.since_meas != advance_ ||
          (u.state != TrackState::kAvailable && u.state != TrackState::kBlending)) {
        continue;
      }
      const float du = (pts_[p] - u.pred_mm).norm();
      if (du < best) {
        best = du;
        owner = o;
      }
    }
    if (owner < n) {
      t.point = -1;
      tracks_[owner].point = static_cast<int>(p);
      owner_[p] = static_cast<std::int16_t>(owner);
    }
  }
}

void Engine::hand_to_hidden_neighbour() noexcept {
  // Pass 2 gives a point in a hidden marker's (wide) gate to it; a constraint neighbour not
  // measured now, lost or never seen (no prediction, so not in pass 2), may be the marker
  // there. The serve's seed 3: LWRA reappeared after 10 s and LWRB, hidden, took its point
  // 93 mm from its own position (breaking 1 of its 3 loose distances: the consistency rule
  // kept it) for the next 135 frames. Judged without each other (their bar distance would
  // speak for the holder): the neighbour must break none of at least two distances, the
  // holder at least one, and the neighbour's mean squared normalised residual be lower.
  // A provisional marker followed since its re-acquisition is checked too, with stronger
  // evidence: at least three distances, a residual a quarter of the holder's, and the point
  // inside the neighbour's gate (seed 3 again: LWRB took LWRA's point in the frame LWRA took
  // LFIN's, and held it for over 100 frames, breaking 1 of 3 distances, while it fitted the
  // hidden LWRA with none broken; judged without that gate, the walk's L.Midfoot.Sup took
  // L.Heel's point 235 mm from its prediction).
  if (!model_.has_structure()) {
    return;
  }
  const std::size_t n = model_.marker_count;
  for (std::size_t m = 0; m < n; ++m) {
    Track& t = tracks_[m];
    // Followed: measured in the previous frame (a track labeled from scratch this frame,
    // since_meas 0, is neither).
    const bool followed = t.since_meas == advance_;
    if (t.point < 0 || t.since_meas < advance_ ||
        (followed && t.since_acquired >= config_.provisional_frames)) {
      continue;  // neither re-acquired this frame nor provisional
    }
    const auto p = static_cast<std::size_t>(t.point);
    // m's measured neighbours only: the hidden ones below are not among them.
    int cm = 0;
    int bm = 0;
    const float rm = pair_misfit(m, pts_[p], n, &cm, &bm);
    if (bm == 0) {
      continue;  // m's own distances fit (or none is measured): keep it
    }
    for (const Neighbor& nb : adj_[m]) {
      const std::size_t u = nb.other;
      if (tracks_[u].point >= 0) {
        continue;
      }
      const Track& tu = tracks_[u];
      if (followed && (tu.src == PredictionSource::kNone ||
                       (pts_[p] - tu.pred_mm).squaredNorm() > tu.gate_mm * tu.gate_mm)) {
        continue;
      }
      int cu = 0;
      int bu = 0;
      const float ru = pair_misfit(u, pts_[p], m, &cu, &bu);
      const int min_checked = followed ? 3 : 2;
      const float margin = followed ? kFollowedHandOverMargin : 1.0F;
      if (cu >= min_checked && bu == 0 &&
          margin * ru * static_cast<float>(cm) < rm * static_cast<float>(cu)) {
        t.point = -1;
        tracks_[u].point = static_cast<int>(p);
        owner_[p] = static_cast<std::int16_t>(u);
        break;
      }
    }
  }
}

bool Engine::take_fitting_free_point(std::size_t m, float margin, float reach_floor_mm,
                                     float min_misfit) noexcept {
  // A marker followed from the previous frame may take a reflection that follows it, when the
  // reflection lies nearer its prediction than its own point (the serve's seed 5: RPSI's
  // point 14.7 mm from the prediction, just outside its 14.6 mm gate, a reflection 18 mm
  // beside it at 10 mm; RPSI followed the reflection for 30 frames, breaking only its 5 mm
  // distance to LPSI, e = -2.2, not the majority the consistency rule needs). When its point
  // breaks one of at least two measured distances and a point no marker took, within
  // kFreePointGates of the prediction, breaks none with 1 / margin of the residual, the marker
  // takes that one; its point goes to the leftovers (a candidate or a ghost). Called by
  // check_consistency for a marker it found breaking a distance (the count is the same), and
  // for a provisional one with at least kFreePointMinChecked distances measured, broken or
  // not: a reflection that follows a marker re-acquired on it can break none of its loose
  // distances (the serve's seed 7: RUPA, hidden 2 frames, took a reflection 38 mm beside its
  // own point, which came back the next frame; misfit 0.76 against 0.17 over its three
  // distances to RSHO, RELB and RBAK, tolerances 36-63 mm; followed for 15 frames). The
  // reach is at least reach_floor_mm: a provisional marker re-acquired on a reflection that
  // follows it is followed within a tight gate, and its own point comes back at the
  // reflection's offset (the walk's seed 110: R.Wrist.Med, 39 mm, gate 8.8 mm). A point whose
  // mean squared residual is below min_misfit is kept: it fits as well as the model can tell
  // (the serve's seed 48: LFIN re-acquired, its point 1.2 mm from the prediction with a
  // misfit of 0.025 per distance, traded for a reflection 26 mm off at 0.006, which it then
  // followed for 5 frames and lost, 30 frames unlabeled).
  const std::size_t n = model_.marker_count;
  Track& t = tracks_[m];
  const auto p = static_cast<std::size_t>(t.point);
  int cm = 0;
  const float rm = pair_misfit(m, pts_[p], n, &cm);
  if (cm > 0 && rm < min_misfit * static_cast<float>(cm)) {
    return false;
  }
  const float reach = std::max(kFreePointGates * t.gate_mm, reach_floor_mm);
  const float reach2 = reach * reach;
  int best = -1;
  float best_r = 0.0F;
  for (std::size_t q = 0; q < npts_; ++q) {
    if (owner_[q] != -1 || (pts_[q] - t.pred_mm).squaredNorm() > reach2) {
      continue;
    }
    int bq = 0;
    const float rq = pair_misfit(m, pts_[q], n, nullptr, &bq);
    if (bq == 0 && (best < 0 || rq < best_r)) {
      best = static_cast<int>(q);
      best_r = rq;
    }
  }
  if (best < 0 || margin * best_r >= rm) {
    return false;
  }
  owner_[p] = -1;
  fate_[p] = PointFate::kGhost;
  assign(m, best, sids_[static_cast<std::size_t>(best)]);
  return true;
}

void Engine::assign(std::size_t m, int point, std::uint32_t /*sid*/) noexcept {
  tracks_[m].point = point;
  owner_[static_cast<std::size_t>(point)] = static_cast<std::int16_t>(m);
  fate_[static_cast<std::size_t>(point)] = PointFate::kAssigned;
}

float Engine::constraint_score(std::size_t m, const Vec3f& pos, int* checked, float* mean_r2,
                               bool recent, float* wide_bad, int* tight_checked) const noexcept {
  // Number of measured neighbours whose distance is outside the tolerance; optionally the
  // mean squared normalised residual ((d - mean) / tol)^2 over them.
  float bad = 0.0F;
  float wbad = 0.0F;
  float r2 = 0.0F;
  int n = 0;
  int tight = 0;
  const Track& t = tracks_[m];
  // The reference of the recent-distance test: the last measurement when it was established,
  // else the trusted snapshot (the last established sight before the gap).
  const Vec3f* ref = t.nsnap_mm.data();
  Vec3f self = t.last_meas_mm;
  std::uint32_t ref_mask = 0;
  std::uint64_t age = 0;
  if (recent && t.last_established) {
    ref_mask = t.nsnap_mask;
    age = static_cast<std::uint64_t>(std::max(t.since_meas, 0));
  } else if (recent && t.tsnap_mask != 0U && last_frame_number_ >= t.tsnap_frame) {
    ref = t.tsnap_mm.data();
    self = t.tsnap_self_mm;
    ref_mask = t.tsnap_mask;
    age = last_frame_number_ - t.tsnap_frame;
  }
  if (static_cast<float>(age) > kRecentMaxAgeS * config_.rate_hz) {
    ref_mask = 0;  // too old to tell anything
  }
  // Skin markers drift against each other while one is hidden (as in the neighbour fit); the
  // recent tolerance never exceeds twice the model's.
  const float drift_mm = kRecentDriftMmPerS * static_cast<float>(age) / config_.rate_hz;
  // Against a recent distance only the noise of the four points counts, not the spread of
  // the distance over the model's poses.
  const float recent_tol_mm =
      config_.constraint_margin_std * 2.0F * model_.noise_mm + config_.constraint_tol_mm;
  for (std::size_t k = 0; k < adj_[m].size(); ++k) {
    const Neighbor& nb = adj_[m][k];
    const int p = tracks_[nb.other].point;
    if (p < 0) {
      continue;
    }
    ++n;
    const float d = (pts_[static_cast<std::size_t>(p)] - pos).norm();
    float e = nb.misfit(d);
    if ((ref_mask & (1U << k)) != 0U) {
      // The distance as it was at the marker's last trusted sight: a pose held near the end
      // of the model's range (a distance that varies with the gait) is not a broken
      // constraint.
      const float d_last = (ref[k] - self).norm();
      e = (d - d_last) / std::min(recent_tol_mm + drift_mm, 2.0F * nb.tol_mm);
    }
    if (nb.tol_mm <= kTightTolMm) {
      // Only constraints tighter than a reflection's offset can tell it from the marker;
      // loose ones also drift together when a joint bends.
      r2 += e * e;
      ++tight;
    }
    if (std::fabs(e) > 1.0F) {
      bad += 1.0F;
    }
    if (wide_bad != nullptr && breaks_wide(e, nb.tol_mm)) {
      wbad += 1.0F;
    }
  }
  if (checked != nullptr) {
    *checked = n;
  }
  if (wide_bad != nullptr) {
    *wide_bad = wbad;
  }
  if (mean_r2 != nullptr) {
    *mean_r2 = tight >= 2 ? r2 / static_cast<float>(tight) : 0.0F;
  }
  if (tight_checked != nullptr) {
    *tight_checked = tight;
  }
  return bad;
}

float Engine::constraint_misfit(const MarkerFrame& frame, std::size_t m, const Vec3f& pos,
                                int skip_a, int skip_b) const noexcept {
  float r2 = 0.0F;
  for (const Neighbor& nb : adj_[m]) {
    const int o = static_cast<int>(nb.other);
    if (o == skip_a || o == skip_b || nb.other >= frame.markers.size()) {
      continue;
    }
    const MarkerSample& s = frame.markers[nb.other];
    if (s.state != MarkerState::kMeasured && s.state != MarkerState::kBlended) {
      continue;
    }
    const float e = nb.misfit((s.pos_mm - pos).norm());
    r2 += e * e;
  }
  return r2;
}

void Engine::check_consistency() noexcept {
  // A provisional marker (re-acquired lately, through a wide gate) that breaks its distance
  // constraints took a ghost or another marker's point: drop the assignment. Established
  // tracks need a majority of broken constraints (skin motion, loose model).
  if (model_.constraints.empty()) {
    return;
  }
  for (std::size_t m = 0; m < model_.marker_count; ++m) {
    Track& t = tracks_[m];
    if (t.point < 0) {
      t.break_run = 0;
      continue;
    }
    auto p = static_cast<std::size_t>(t.point);
    const bool provisional =
        t.state != TrackState::kAvailable || t.since_acquired < config_.provisional_frames;
    // A provisional marker must also fit its constraints well on average: a reflection that
    // follows the hidden marker at a few centimetres breaks few constraints but fits all of
    // them worse than the marker itself.
    const auto breaks_half = [](float bad, int checked) {
      return bad >= 1.0F && 2.0F * bad >= static_cast<float>(checked);
    };
    // The mean over only two tight distances is the noisier statistic: its limit is
    // kTwoTightR2Factor times the configured one (the serve's seed 25: RBAK re-acquired on its
    // own point, CLAV's distance at e = -1.0 and STRN's at -0.24 at the serve's impact, mean
    // 0.55, dropped for 50 frames; fault seeds 1-128: 22 better, 2 worse; 3 and 4 times made
    // 55 sprint seeds worse).
    int tight_checked = 0;
    const auto strict_fails = [this, &breaks_half, &tight_checked](float bad, int checked,
                                                                   float r2) {
      const float max_r2 =
          config_.provisional_max_r2 * (tight_checked == 2 ? kTwoTightR2Factor : 1.0F);
      return breaks_half(bad, checked) || r2 > max_r2;
    };
    int checked = 0;
    float r2 = 0.0F;
    float bad = constraint_score(m, pts_[p], &checked, &r2, false, nullptr, &tight_checked);
    // Frames in a row its point broke a distance (reidentify_region, next frame).
    t.break_run =
        bad >= 1.0F ? static_cast<std::uint8_t>(std::min(t.break_run + 1, 255)) : std::uint8_t{0};
    // The trade of a point that breaks a distance, or of a provisional marker's point that
    // breaks none of at least three (take_fitting_free_point).
    const bool breaks = bad >= 1.0F && checked >= 2;
    if ((breaks || (provisional && checked >= kFreePointMinChecked)) && t.since_meas == advance_ &&
        take_fitting_free_point(m, breaks ? kFreePointMargin : kFreePointNoBreakMargin,
                                breaks && provisional ? kFreePointReachFloorMm : 0.0F,
                                breaks ? 0.0F : kFreePointNoBreakMinMisfit)) {
      p = static_cast<std::size_t>(t.point);
      bad = constraint_score(m, pts_[p], &checked, &r2, false, nullptr, &tight_checked);
    }
    const bool strict_fail = strict_fails(bad, checked, r2);
    // Only a sight that fits the model by the strict rule may later serve as the reference of
    // the recent-distance test (a swap the lenient rule let through must not vouch for itself).
    t.clean = !strict_fail;
    t.unfit = strict_fail;
    // A provisional marker that continues its own track (measured the frame before, the point
    // inside the gate of its prediction's error alone) is not a re-acquisition through a wide
    // gate: a reflection, 10 mm or more off, lies outside that gate. Its mean residual is the
    // pose's, not a reflection's offset (the serve's CLAV and RHEE: every tight distance
    // stretched by the trunk's bend or the push-off, dropped for 3 to 27 frames), so only
    // its broken distances count. A swap onto a neighbour's point still breaks half of them.
    const bool continuing = t.since_meas == advance_ && (pts_[p] - t.pred_mm).squaredNorm() <=
                                                            t.error_gate_mm * t.error_gate_mm;
    const bool gross = provisional && breaks_grossly(m, p, checked);
    const bool provisional_fail = (continuing ? breaks_half(bad, checked) : strict_fail) || gross;
    // An established marker continuing its own track breaks a loose constraint (across a
    // joint, tolerance > 20 mm) only beyond twice its tolerance: such distances are not
    // Gaussian over the trial (the serve's LUPA at full elbow flexion, 3 of 4 broken at
    // e = -1.1 to -1.9, was dropped though its point lay 1 mm from the prediction). A tight
    // one (same segment) breaks as before: a toe that slid onto the tibia's point was dropped
    // by its two foot distances at e = -1.3.
    // Nor does it fail on the distances to neighbours re-acquired only in this frame: those
    // are judged on their own (the serve's seed 11: the hidden RWRA took a head marker's
    // point in pass 2, RFIN, 12 mm from its prediction, was dropped with it, and RWRA then
    // took RFIN's point as a leftover).
    // A marker that lost its point in pass 1 and took one within its wider reach (inside
    // kLostReachFactor of its pass-1 gate, best_prediction) continues its track too, when at
    // least kReachMinChecked distances are measured: the sprint's feet at 250 Hz, their points
    // just past the gate with loose distances stretched (fault seeds 1-128: 100 better, none
    // worse). With two, the serve's RFRM at the impact kept RUPA's point (seed 52 99.87 ->
    // 95.01 %).
    const bool reached =
        followed_last_frame(m) && checked >= kReachMinChecked &&
        (pts_[p] - t.pred_mm).squaredNorm() <=
            kLostReachFactor * kLostReachFactor * t.error_gate_mm * t.error_gate_mm;
    float established_bad = bad;
    int established_checked = checked;
    if (!provisional && (continuing || reached) && bad >= 2.0F) {
      (void)constraint_score(m, pts_[p], nullptr, nullptr, false, &established_bad);
      for (const Neighbor& nb : adj_[m]) {
        const Track& tn = tracks_[nb.other];
        if (tn.point < 0 || tn.since_meas <= advance_) {
          continue;
        }
        --established_checked;
        const float d = (pts_[static_cast<std::size_t>(tn.point)] - pts_[p]).norm();
        if (breaks_wide(nb.misfit(d), nb.tol_mm)) {
          established_bad -= 1.0F;
        }
      }
    }
    const bool model_fail =
        provisional ? provisional_fail
                    : established_bad >= 2.0F &&
                          2.0F * established_bad > static_cast<float>(established_checked);
    bool drop = model_fail;
    if (model_fail) {
      // Second chance: the distances of the marker's last trusted sight (a pose near the end
      // of a distance's range, held while the marker was hidden), judged by the strict rule.
      // Only for a point where the marker's motion put it (inside the gate of the
      // prediction's error: not one reached through its source id alone, which a
      // capture-system swap hands over, nor through a young track's reach), and not for one
      // that fits the tight constraints far worse than the limit (a reflection a centimetre
      // or two off that follows the hidden marker) or misses one of them by far.
      const float noise = model_.noise_mm;
      const float gate =
          std::clamp(config_.gate_sigma * std::sqrt(noise * noise + t.pred_err_mm * t.pred_err_mm),
                     config_.gate_min_mm, config_.gate_max_mm);
      if ((pts_[p] - t.pred_mm).squaredNorm() <= gate * gate &&
          r2 <= kRecentMaxR2Factor * config_.provisional_max_r2 &&
          max_tight_e(m, pts_[p]) <= kRecentMaxTightE) {
        int rchecked = 0;
        float rr2 = 0.0F;
        const float rbad = constraint_score(m, pts_[p], &rchecked, &rr2, true);
        drop = strict_fails(rbad, rchecked, rr2) || gross;
      }
    }
    if (provisional) {
      const std::size_t u = better_hidden_owner(m, p);
      if (u < model_.marker_count) {
        t.point = -1;
        assign(u, static_cast<int>(p), sids_[p]);
        continue;
      }
    }
    if (drop) {
      owner_[p] = -1;
      fate_[p] = PointFate::kGhost;
      t.point = -1;
    }
  }
}

float Engine::max_tight_e(std::size_t m, const Vec3f& pos) const noexcept {
  // Asked only for a point the model rejects (check_consistency's second chance): computing
  // it in every constraint_score call cost 2.6k instructions per frame (64 markers + 16
  // ghosts). In tolerances from std, not from the learned range: the walk's seed 32, the
  // hidden L.Midfoot.Sup on a reflection 114 mm off, misses L.Heel's distance by 2.4 of them
  // but by 1.3 of its range's tail (which reaches 30 mm above the mean), and the reflection
  // was kept for 10 frames (output leakage 0.162 %; nothing else changed on seeds 1-128).
  float worst = 0.0F;
  for (const Neighbor& nb : adj_[m]) {
    const int q = tracks_[nb.other].point;
    if (q >= 0 && nb.tol_mm <= kTightTolMm) {
      const float d = (pts_[static_cast<std::size_t>(q)] - pos).norm();
      worst = std::max(worst, std::fabs(d - nb.mean_mm) / nb.tol_mm);
    }
  }
  return worst;
}

bool Engine::breaks_grossly(std::size_t m, std::size_t p, int checked) const noexcept {
  // A loose distance (tolerance > kTightTolMm: across a joint, or one a marker's skin moves
  // along) broken by more than kGrossBreakTol tolerances, to a neighbour that can vouch for
  // its own point: established, or fitting its other distances (none broken, at least two,
  // and at least as many as m's others). Then m's point is the wrong one, whatever the other
  // distances say. Tight distances are left to the mean-residual test and to the swap and
  // mirror repairs (a wrist bar broken this far is a flipped bar, and either end may be the
  // wrong one). The serve's seed 7: LSHO, lost for 2.4 s, took a reflection on three loose
  // distances; when CLAV was seen again, 4 frames later, the point was 107 mm from it (mean
  // 190 mm, tolerance 26 mm, e = -3.2), one of four distances broken, and LSHO kept it for
  // 17 more frames.
  for (const Neighbor& nb : adj_[m]) {
    const Track& tn = tracks_[nb.other];
    if (tn.point < 0 || nb.tol_mm <= kTightTolMm) {
      continue;
    }
    const auto qp = static_cast<std::size_t>(tn.point);
    const float e = nb.misfit((pts_[qp] - pts_[p]).norm());
    if (std::fabs(e) <= kGrossBreakTol) {
      continue;
    }
    bool vouches =
        tn.state == TrackState::kAvailable && tn.since_acquired >= config_.provisional_frames;
    if (!vouches) {
      int cn = 0;
      int bn = 0;
      (void)pair_misfit(nb.other, pts_[qp], m, &cn, &bn);
      vouches = bn == 0 && cn >= 2 && cn >= checked - 1;
    }
    if (vouches) {
      return true;
    }
  }
  return false;
}

std::size_t Engine::better_hidden_owner(std::size_t m, std::size_t p) const noexcept {
  // A provisional marker's point may belong to a hidden marker that is not m's constraint
  // neighbour but shares a measured one with it (hand_to_hidden_neighbour has m's own
  // neighbours): two markers at similar distances from the same neighbours, e.g. a tibia and a
  // toe marker from the ankle and the heel. That marker takes the point when its distances to
  // the measured markers (judged without m) are at least as many, none broken, and fit with
  // a mean squared residual a quarter of m's or less, and m's break one or are fewer. A hidden
  // marker with a prediction must have the point inside its gate. The serve's seed 16: the
  // hidden RTOE took the lost RTIB's point (ankle 141 mm: RTOE's 158 mm, e = -1.2; RTIB's
  // 140 mm) and held it for 40 frames; seed 6: RTOE again, against the heel alone, while
  // RTIB's heel and knee distances fitted.
  const std::size_t n = model_.marker_count;
  int cm = 0;
  int bm = 0;
  const float rm = pair_misfit(m, pts_[p], n, &cm, &bm);
  if (cm == 0) {
    return n;
  }
  std::array<std::uint8_t, kMaxMarkers> seen{};  // m, its neighbours, the markers judged
  seen[m] = 1;
  for (const Neighbor& nb : adj_[m]) {
    seen[nb.other] = 1;
  }
  for (const Neighbor& nb : adj_[m]) {
    if (tracks_[nb.other].point < 0) {
      continue;
    }
    for (const Neighbor& nu : adj_[nb.other]) {
      const std::size_t u = nu.other;
      const Track& tu = tracks_[u];
      if (seen[u] != 0 || tu.point >= 0 || tu.state == TrackState::kUnseen) {
        continue;
      }
      seen[u] = 1;
      if (tu.src != PredictionSource::kNone &&
          (pts_[p] - tu.pred_mm).squaredNorm() > tu.gate_mm * tu.gate_mm) {
        continue;
      }
      int cu = 0;
      int bu = 0;
      const float ru = pair_misfit(u, pts_[p], n, &cu, &bu);
      if (cu >= cm && bu == 0 && (bm > 0 || cu > cm) &&
          kFollowedHandOverMargin * ru * static_cast<float>(cm) < rm * static_cast<float>(cu)) {
        return u;
      }
    }
  }
  return n;
}

void Engine::repair_swaps() noexcept {
  const std::size_t n = model_.marker_count;
  // (a) The capture system exchanged two source ids while geometry kept the markers apart.
  for (std::size_t a = 0; a < n; ++a) {
    const Track& ta = tracks_[a];
    if (ta.point < 0 || ta.source_id == 0) {
      continue;
    }
    const std::uint32_t sa = sids_[static_cast<std::size_t>(ta.point)];
    if (sa == 0 || sa == ta.source_id) {
      continue;
    }
    for (std::size_t b = a + 1; b < n; ++b) {
      const Track& tb = tracks_[b];
      if (tb.point >= 0 && tb.source_id == sa &&
          sids_[static_cast<std::size_t>(tb.point)] == ta.source_id) {
        ++counters_.swaps_repaired;
        break;
      }
    }
  }
  // (b) The engine itself followed a swap: a marker breaks its distance constraints and the
  // exchange with a nearby marker repairs both.
  if (model_.constraints.empty()) {
    return;
  }
  std::size_t checks = 0;
  // The bounded number of checks starts at a different marker every frame, so that markers
  // whose (loose) constraints are broken for a while cannot starve the others.
  const std::size_t first = n > 0 ? static_cast<std::size_t>(frames_ % n) : 0;
  for (std::size_t k = 0; k < n && checks < kMaxSwapChecks; ++k) {
    const std::size_t a = (first + k) % n;
    Track& ta = tracks_[a];
    if (ta.point < 0) {
      continue;
    }
    const Vec3f pa = pts_[static_cast<std::size_t>(ta.point)];
    const float bad_a = constraint_score(a, pa);
    if (bad_a < 2.0F) {
      continue;
    }
    ++checks;
    std::size_t best = n;
    float best_gain = 1.5F;
    for (std::size_t b = 0; b < n; ++b) {
      Track& tb = tracks_[b];
      if (b == a || tb.point < 0) {
        continue;
      }
      const Vec3f pb = pts_[static_cast<std::size_t>(tb.point)];
      if ((pb - pa).norm() > config_.gate_max_mm) {
        continue;
      }
      const float now = bad_a + constraint_score(b, pb);
      const float swapped_a = constraint_score(a, pb);
      if (swapped_a > 0.0F) {
        continue;
      }
      const float swapped = swapped_a + constraint_score(b, pa);
      if (now - swapped > best_gain) {
        best_gain = now - swapped;
        best = b;
      }
    }
    if (best < n) {
      exchange_points(a, best);
    }
  }
  // (c) Two constraint neighbours close together (a wrist bar, a pair of markers on one
  // segment) swapped in association: their loose constraints may each stay within tolerance,
  // but the exchanged points fit all of them clearly better.
  if (config_.pair_swap_gain <= 0.0F) {
    return;
  }
  std::size_t pair_checks = 0;
  for (std::size_t k = 0; k < n && pair_checks < kMaxSwapChecks; ++k) {
    const std::size_t a = (first + k) % n;
    Track& ta = tracks_[a];
    if (ta.point < 0) {
      ta.swap_evidence = 0.0F;
      continue;
    }
    for (const Neighbor& nb : adj_[a]) {
      const std::size_t b = nb.other;
      Track& tb = tracks_[b];
      if (b < a || tb.point < 0) {
        continue;  // each pair once
      }
      const Vec3f pa = pts_[static_cast<std::size_t>(ta.point)];
      const Vec3f pb = pts_[static_cast<std::size_t>(tb.point)];
      if ((pa - pb).squaredNorm() > config_.gate_max_mm * config_.gate_max_mm * 2.25F) {
        continue;
      }
      ++pair_checks;
      int ca = 0;
      int cb = 0;
      int broken = 0;
      const float now = pair_misfit(a, pa, b) + pair_misfit(b, pb, a);
      const float swapped =
          pair_misfit(a, pb, b, &ca, &broken) + pair_misfit(b, pa, a, &cb, &broken);
      // At least three constraints to other measured markers, none broken when exchanged
      // (their mutual distance is the same either way).
      if (ca + cb >= 3 && broken == 0 && now - swapped >= config_.pair_swap_gain) {
        exchange_points(a, b);
        break;
      }
      // Fewer: the evidence of the frames adds up (kSwapEvidenceDrift).
      const auto partner = static_cast<std::int16_t>(b);
      const bool young =
          std::min(ta.since_acquired, tb.since_acquired) < config_.provisional_frames;
      if (config_.swap_evidence <= 0.0F || ca + cb >= 3 || ca < 1 || cb < 1 || broken > 0 ||
          !young) {
        if (ta.swap_partner == partner) {
          ta.swap_evidence = 0.0F;
        }
        continue;
      }
      if (ta.swap_partner != partner) {
        ta.swap_partner = partner;
        ta.swap_evidence = 0.0F;
      }
      ta.swap_evidence = std::max(0.0F, ta.swap_evidence + (now - swapped) - kSwapEvidenceDrift);
      if (ta.swap_evidence >= config_.swap_evidence && now > swapped) {
        ta.swap_evidence = 0.0F;
        exchange_points(a, b);
        break;
      }
    }
  }
}

namespace {

// Normalised signed volume times the learned sign: min_abs or more (in all but 1 % of the
// trial's frames) when the four points are labeled as in the trial, <= -min_abs when a and b
// are exchanged; 0 when one of the four has no position (`pos` returns nullptr).
template <typename Pos>
float chirality_value(const Chirality& q, const Pos& pos) noexcept {
  const Vec3f* a = pos(q.a);
  const Vec3f* b = pos(q.b);
  const Vec3f* c = pos(q.c);
  const Vec3f* d = pos(q.d);
  if (a == nullptr || b == nullptr || c == nullptr || d == nullptr) {
    return 0.0F;
  }
  const Vec3f u = *b - *a;
  const Vec3f v = *c - *a;
  const Vec3f w = *d - *a;
  const float len = u.norm() * v.norm() * w.norm();
  return len > 0.0F ? static_cast<float>(q.sign) * u.cross(v).dot(w) / len : 0.0F;
}

// Chiralities of the pair (a, b) that see the mirror image (a and b exchanged) minus those
// that see the right one, beyond kChiralityMargin x min_abs.
template <typename Pos>
int mirror_balance(const FixedVector<Chirality, kMaxChiralities>& qs, std::size_t a, std::size_t b,
                   const Pos& pos) noexcept {
  int balance = 0;
  for (const Chirality& o : qs) {
    const bool same = o.a == a && o.b == b;
    if (!same && !(o.a == b && o.b == a)) {
      continue;
    }
    const float x = same ? chirality_value(o, pos) : -chirality_value(o, pos);
    balance += x < -kChiralityMargin * o.min_abs ? 1 : 0;
    balance -= x > kChiralityMargin * o.min_abs ? 1 : 0;
  }
  return balance;
}

}  // namespace

int Engine::mirror_balance(const MarkerFrame& frame, std::size_t a, std::size_t b) const noexcept {
  return engine::mirror_balance(model_.chiralities, a, b, [&frame](std::size_t m) -> const Vec3f* {
    if (m >= frame.markers.size()) {
      return nullptr;
    }
    const MarkerSample& s = frame.markers[m];
    return s.state == MarkerState::kMeasured || s.state == MarkerState::kBlended ? &s.pos_mm
                                                                                 : nullptr;
  });
}

void Engine::repair_mirrors() noexcept {
  // (d) Handedness: a pair that distances alone cannot tell apart (a wrist bar with the hand
  // marker hidden) is exchanged when more of its chiralities see the mirror image than the
  // right one, and the exchange breaks no distance constraint of the two and fits them no
  // worse (a reference marker on a ghost flips a weak chirality while the distances still
  // fit the labeling as it is).
  const auto pos = [this](std::size_t m) -> const Vec3f* {
    const int p = tracks_[m].point;
    return p >= 0 ? &pts_[static_cast<std::size_t>(p)] : nullptr;
  };
  for (const Chirality& q : model_.chiralities) {
    if (chirality_value(q, pos) > -kChiralityMargin * q.min_abs ||
        engine::mirror_balance(model_.chiralities, q.a, q.b, pos) <= 0) {
      continue;
    }
    const std::size_t a = q.a;
    const std::size_t b = q.b;
    const Vec3f pa = *pos(a);
    const Vec3f pb = *pos(b);
    int broken = 0;
    const float swapped =
        pair_misfit(a, pb, b, nullptr, &broken) + pair_misfit(b, pa, a, nullptr, &broken);
    const float now = pair_misfit(a, pa, b) + pair_misfit(b, pb, a);
    if (broken == 0 && swapped <= now) {
      exchange_points(a, b);
    }
  }
}

void Engine::region_fit(const std::uint8_t* region, const std::int16_t* point_of, int* pairs,
                        int* broken, float* r2) const noexcept {
  *pairs = 0;
  *broken = 0;
  *r2 = 0.0F;
  for (std::size_t a = 0; a < model_.marker_count; ++a) {
    if (region[a] == 0 || point_of[a] < 0) {
      continue;
    }
    const Vec3f& pa = pts_[static_cast<std::size_t>(point_of[a])];
    for (const Neighbor& nb : adj_[a]) {
      const std::size_t b = nb.other;
      if (point_of[b] < 0 || (region[b] != 0 && b < a)) {
        continue;  // each pair with a region marker once (from its region end)
      }
      const float e = nb.misfit((pts_[static_cast<std::size_t>(point_of[b])] - pa).norm());
      ++*pairs;
      *r2 += e * e;
      *broken += std::fabs(e) > 1.0F ? 1 : 0;
    }
  }
}

void Engine::reidentify_region() noexcept {
  // Measured markers whose points break distances among themselves frame after frame, though
  // each keeps its own track: the engine followed a shift along a chain of markers (the serve's
  // right arm at the racket swing, seed 27: RSHO on RUPA's point, RUPA on RELB's, RELB on
  // RFRM's, each distance across a joint off by 1.2 to 2.2 tolerances, not the majority the
  // consistency rule needs, for 200 frames). Exchanges of two points cannot undo a shift. The
  // markers joined by broken pairs and their hidden constraint neighbours, one group at a
  // time, are labeled again by the structure search (relabel_region).
  const std::size_t n = model_.marker_count;
  if (!config_.region_relabel || !model_.has_structure() || scratch_job_) {
    return;
  }
  // d outside [mean - tol_lo, mean + tol_hi] (on squared distances).
  const auto breaks = [this](std::size_t a, const Neighbor& nb) {
    const int pa = tracks_[a].point;
    const int pb = tracks_[nb.other].point;
    if (pa < 0 || pb < 0) {
      return false;
    }
    const float d2 =
        (pts_[static_cast<std::size_t>(pb)] - pts_[static_cast<std::size_t>(pa)]).squaredNorm();
    const float hi = nb.mean_mm + nb.tol_hi_mm;
    const float lo = std::max(nb.mean_mm - nb.tol_lo_mm, 0.0F);
    return d2 > hi * hi || d2 < lo * lo;
  };
  // A group: the measured markers joined by distances broken now to one that has broken
  // for kRegionBreakFrames, and their hidden neighbours (which may take a point the
  // relabeling frees, or a free one).
  std::array<std::uint8_t, kMaxMarkers> seen{};
  std::array<std::uint8_t, kMaxMarkers> group{};
  std::array<std::uint8_t, kMaxMarkers> queue{};
  for (std::size_t root = 0; root < n; ++root) {
    if (seen[root] != 0 || tracks_[root].point < 0 ||
        tracks_[root].break_run < kRegionBreakFrames) {
      continue;
    }
    group.fill(0);
    std::size_t size = 0;
    std::size_t head = 0;
    queue[size++] = static_cast<std::uint8_t>(root);
    seen[root] = 1;
    group[root] = 1;
    while (head < size) {
      const std::size_t m = queue[head++];
      for (const Neighbor& nb : adj_[m]) {
        if (seen[nb.other] == 0 && breaks(m, nb)) {
          seen[nb.other] = 1;
          group[nb.other] = 1;
          queue[size++] = nb.other;
        }
      }
    }
    for (std::size_t k = 0; k < size; ++k) {
      for (const Neighbor& nb : adj_[queue[k]]) {
        const Track& tb = tracks_[nb.other];
        if (tb.point < 0 && tb.state != TrackState::kUnseen) {
          group[nb.other] = 1;
        }
      }
    }
    // Searched when the first marker reaches kRegionBreakFrames, then every
    // kRegionRetryFrames while it keeps breaking (a group the search cannot mend, such as a
    // skin marker stretched for a while, costs one search in four frames).
    bool due = false;
    for (std::size_t m = 0; m < n && !due; ++m) {
      due = group[m] != 0 && tracks_[m].break_run >= kRegionBreakFrames &&
            (tracks_[m].break_run - kRegionBreakFrames) % kRegionRetryFrames == 0;
    }
    if (due) {
      relabel_region(group.data(), kMaxPoints);
    }
  }
  // A candidate track that lives on unidentified where a hidden marker could be (one of the
  // hidden marker's distances to a measured neighbour fits it): the neighbours may hold each
  // other's points, so that the hidden marker cannot take its own (the serve's seed 27: LHEE
  // and LTOE exchanged, LANK's point left over for 100 frames). The hidden markers and their
  // measured neighbours are labeled again; the new labeling must label more of them.
  int searches = 0;
  for (std::size_t i = 0; i < nlive_cands_ && searches < kRegionMaxSearches; ++i) {
    const Candidate& c = cands_[static_cast<std::size_t>(live_cands_[i])];
    if (!c.alive || c.age < kRegionCandidateAge ||
        (c.age - kRegionCandidateAge) % kRegionRetryFrames != 0) {
      continue;
    }
    group.fill(0);
    bool hidden = false;
    for (std::size_t h = 0; h < n; ++h) {
      const Track& th = tracks_[h];
      if (th.point >= 0 || th.state == TrackState::kUnseen) {
        continue;
      }
      for (const Neighbor& nb : adj_[h]) {
        const int pb = tracks_[nb.other].point;
        if (pb >= 0 &&
            std::fabs(nb.misfit((pts_[static_cast<std::size_t>(pb)] - c.pos_mm).norm())) <= 1.0F) {
          group[h] = 1;
          hidden = true;
          break;
        }
      }
    }
    if (!hidden) {
      continue;
    }
    for (std::size_t h = 0; h < n; ++h) {
      if (group[h] == 0 || tracks_[h].point >= 0) {
        continue;
      }
      for (const Neighbor& nb : adj_[h]) {
        if (tracks_[nb.other].point >= 0) {
          group[nb.other] = 1;
        }
      }
    }
    ++searches;
    relabel_region(group.data(), static_cast<std::size_t>(live_cands_[i]));
  }
}

bool Engine::chiral_part(const std::uint8_t* open, std::uint8_t* part) const noexcept {
  // The components of `open` (joined through constraints among open markers) that no measured
  // marker outside it constrains, and that hold a whole rigid cluster of kMinChiralMembers or
  // more.
  const std::size_t n = model_.marker_count;
  std::array<std::uint8_t, kMaxMarkers> seen{};
  std::array<std::uint8_t, kMaxMarkers> queue{};
  bool any = false;
  for (std::size_t m = 0; m < n; ++m) {
    part[m] = 0;
  }
  for (std::size_t root = 0; root < n; ++root) {
    if (open[root] == 0 || seen[root] != 0) {
      continue;
    }
    std::size_t size = 0;
    queue[size++] = static_cast<std::uint8_t>(root);
    seen[root] = 1;
    bool anchored = false;
    for (std::size_t head = 0; head < size; ++head) {
      for (const Neighbor& nb : adj_[queue[head]]) {
        if (open[nb.other] == 0) {
          anchored = anchored || tracks_[nb.other].point >= 0;
        } else if (seen[nb.other] == 0) {
          seen[nb.other] = 1;
          queue[size++] = nb.other;
        }
      }
    }
    if (anchored) {
      continue;
    }
    std::array<std::uint8_t, kMaxMarkers> in{};
    for (std::size_t k = 0; k < size; ++k) {
      in[queue[k]] = 1;
    }
    bool chiral = false;
    for (const Cluster& cl : model_.clusters) {
      bool all = cl.members.size() >= kMinChiralMembers;
      for (const MarkerIndex mm : cl.members) {
        all = all && in[mm] != 0;
      }
      chiral = chiral || all;
    }
    for (std::size_t k = 0; k < size && chiral; ++k) {
      part[queue[k]] = 1;
      any = true;
    }
  }
  return any;
}

void Engine::relabel_region(const std::uint8_t* open, std::size_t candidate) noexcept {
  if (relabel_group(open, candidate, false)) {
    return;
  }
  // A point the group held was left unlabeled: a part of the group the anchors do not reach
  // (its markers' distances lead only to each other: a forearm and its hand) gets nothing
  // from the anchored search. Such a part that holds a whole rigid cluster of
  // kMinChiralMembers or more (whose layout rejects a mirror image) is searched from scratch,
  // seeded; the rest stays as it is.
  std::array<std::uint8_t, kMaxMarkers> part{};
  if (chiral_part(open, part.data())) {
    (void)relabel_group(part.data(), candidate, true);
  }
}

bool Engine::relabel_group(const std::uint8_t* open, std::size_t candidate, bool fresh) noexcept {
  // The group is labeled again by the structure search, anchored on every other measured
  // marker, over its points and the free ones within 2 x gate_max_mm of it. The new labeling
  // must break no distance, keep every point the group held labeled (points move between the
  // markers, free ones may be added), move at least one, and label at least as many of the
  // group's markers. It replaces the old one when the old one has broken distances for
  // kRegionBreakFrames frames and the new one fits kRegionGain times better (mean e^2 per
  // pair) when kRegionMinBroken or more are broken now, kRegionGainOneBroken times when one
  // is; or, for a search a candidate track started
  // (`candidate` < kMaxPoints), when it labels more markers, fits no worse, and the
  // candidate's point goes to a hidden marker the candidate was not seen beside and that
  // breaks a distance to the old labels (the relabel is what makes it fit). Corrections
  // for the lag buffer: a series of exchanges along each chain of markers that took a point
  // another one held.
  const std::size_t n = model_.marker_count;
  std::array<Vec3f, kMaxMarkers> anchor;
  anchor.fill(Vec3f::Zero());
  std::array<std::uint8_t, kMaxMarkers> anchored{};
  std::array<std::int16_t, kMaxMarkers> now{};
  std::array<Vec3f, kMaxPoints> rpts;
  rpts.fill(Vec3f::Zero());
  std::array<std::int16_t, kMaxPoints> rsrc{};
  std::size_t nr = 0;
  const float reach2 = 4.0F * config_.gate_max_mm * config_.gate_max_mm;
  for (std::size_t m = 0; m < n; ++m) {
    const Track& t = tracks_[m];
    now[m] = static_cast<std::int16_t>(t.point);
    if (t.point >= 0 && open[m] == 0) {
      anchor[m] = pts_[static_cast<std::size_t>(t.point)];
      anchored[m] = 1;
    } else if (t.point >= 0 && nr < kMaxPoints) {
      rpts[nr] = pts_[static_cast<std::size_t>(t.point)];
      rsrc[nr++] = static_cast<std::int16_t>(t.point);
    }
  }
  for (std::size_t q = 0; q < npts_ && nr < kMaxPoints; ++q) {
    if (owner_[q] != -1) {
      continue;
    }
    bool near = false;
    for (std::size_t m = 0; m < n && !near; ++m) {
      const Track& t = tracks_[m];
      if (open[m] == 0 || (t.point < 0 && t.src == PredictionSource::kNone)) {
        continue;
      }
      const Vec3f& ref = t.point >= 0 ? pts_[static_cast<std::size_t>(t.point)] : t.pred_mm;
      near = (pts_[q] - ref).squaredNorm() <= reach2;
    }
    if (near) {
      rpts[nr] = pts_[q];
      rsrc[nr++] = static_cast<std::int16_t>(q);
    }
  }
  std::array<std::int16_t, kMaxMarkers> pom{};
  (void)scratch_.identify(anchor.data(), anchored.data(), rpts.data(), nr, fresh,
                          config_.candidate_budget, pom.data(), open);
  // The group's labelings both ways: next[m] / now[m] per marker, and per point the group
  // marker that held it (old_of) and the one that takes it (new_of); -1 = none.
  std::array<std::int16_t, kMaxMarkers> next = now;
  std::array<std::int16_t, kMaxPoints> old_of;
  std::array<std::int16_t, kMaxPoints> new_of;
  old_of.fill(-1);
  new_of.fill(-1);
  int labeled_now = 0;
  int labeled_next = 0;
  for (std::size_t m = 0; m < n; ++m) {
    if (open[m] == 0) {
      continue;
    }
    next[m] = pom[m] >= 0 ? rsrc[static_cast<std::size_t>(pom[m])] : std::int16_t{-1};
    if (now[m] >= 0) {
      old_of[static_cast<std::size_t>(now[m])] = static_cast<std::int16_t>(m);
      ++labeled_now;
    }
    if (next[m] >= 0) {
      new_of[static_cast<std::size_t>(next[m])] = static_cast<std::int16_t>(m);
      ++labeled_next;
    }
  }
  // Every point the group held stays held: a relabeling moves points between the markers
  // (and gives free ones), it does not trade one marker's point for a free one.
  bool moved = false;
  for (std::size_t m = 0; m < n; ++m) {
    if (open[m] == 0 || now[m] < 0) {
      continue;
    }
    moved = moved || next[m] != now[m];
    if (new_of[static_cast<std::size_t>(now[m])] < 0) {
      return false;
    }
  }
  if (!moved) {
    return true;  // only new labels: identify_candidates' rules decide those
  }
  int pairs_now = 0;
  int broken_now = 0;
  float r2_now = 0.0F;
  int pairs_next = 0;
  int broken_next = 0;
  float r2_next = 0.0F;
  region_fit(open, now.data(), &pairs_now, &broken_now, &r2_now);
  region_fit(open, next.data(), &pairs_next, &broken_next, &r2_next);
  if (broken_next > 0 || pairs_next == 0 || labeled_next < labeled_now) {
    return true;
  }
  const float mean_now = r2_now / static_cast<float>(std::max(pairs_now, 1));
  const float mean_next = r2_next / static_cast<float>(std::max(pairs_next, 1));
  bool persistent = false;
  for (std::size_t m = 0; m < n && !persistent; ++m) {
    persistent = open[m] != 0 && tracks_[m].break_run >= kRegionBreakFrames;
  }
  const float gain = broken_now >= kRegionMinBroken ? kRegionGain : kRegionGainOneBroken;
  bool accept = persistent && broken_now >= 1 && gain * mean_next < mean_now;
  if (!accept && candidate < kMaxPoints && labeled_next > labeled_now &&
      mean_next <= kRegionCompleteR2 * mean_now) {
    // The candidate's point: the free one nearest where the candidate is expected.
    const Vec3f expect = candidate_expect(cands_[candidate]);
    int qc = -1;
    float best = config_.gate_max_mm * config_.gate_max_mm;
    for (std::size_t i = 0; i < nr; ++i) {
      const auto q = static_cast<std::size_t>(rsrc[i]);
      const float d2 = (pts_[q] - expect).squaredNorm();
      if (owner_[q] == -1 && d2 < best) {
        best = d2;
        qc = rsrc[i];
      }
    }
    const int m = qc >= 0 ? new_of[static_cast<std::size_t>(qc)] : -1;
    if (m >= 0) {
      // ... and that marker could not take it beside the old labels: it breaks a distance
      // to them (else the relabel is not what makes it fit).
      const auto mm = static_cast<std::size_t>(m);
      int broken = 0;
      (void)pair_misfit(mm, pts_[static_cast<std::size_t>(qc)], n, nullptr, &broken);
      accept = now[mm] < 0 && broken > 0 && !coexisted(mm, candidate);
    }
  }
  if (!accept) {
    return true;
  }
  for (std::size_t m = 0; m < n; ++m) {
    if (open[m] != 0 && now[m] >= 0) {
      owner_[static_cast<std::size_t>(now[m])] = -1;
      fate_[static_cast<std::size_t>(now[m])] = PointFate::kGhost;
      tracks_[m].point = -1;
    }
  }
  for (std::size_t m = 0; m < n; ++m) {
    if (open[m] != 0 && next[m] >= 0) {
      assign(m, next[m], sids_[static_cast<std::size_t>(next[m])]);
      tracks_[m].break_run = 0;
    }
  }
  // Chains and cycles of "took the point the next one held": a hidden marker at a chain's
  // head, a free point at its tail.
  // The marker that took m's old point, and the one whose old point m took (-1: none).
  const auto taker = [&](std::size_t m) {
    return now[m] >= 0 ? static_cast<int>(new_of[static_cast<std::size_t>(now[m])]) : -1;
  };
  const auto giver = [&](std::size_t m) {
    return next[m] >= 0 ? static_cast<int>(old_of[static_cast<std::size_t>(next[m])]) : -1;
  };
  std::array<std::uint8_t, kMaxMarkers> done{};
  for (std::size_t m = 0; m < n; ++m) {
    if (open[m] == 0 || done[m] != 0 || next[m] < 0 || next[m] == now[m]) {
      continue;
    }
    // Start where the chain starts: a marker whose old point no one took over (in a cycle,
    // the marker before m).
    std::size_t head = m;
    for (std::size_t guard = 0; guard < n; ++guard) {
      const int prev = taker(head);
      if (prev < 0 || static_cast<std::size_t>(prev) == m) {
        break;
      }
      head = static_cast<std::size_t>(prev);
    }
    std::size_t a = head;
    done[a] = 1;
    for (int b = giver(a); b >= 0 && done[static_cast<std::size_t>(b)] == 0; b = giver(a)) {
      report_exchange(a, static_cast<std::size_t>(b));
      done[static_cast<std::size_t>(b)] = 1;
      a = static_cast<std::size_t>(b);
    }
  }
  return true;
}

void Engine::exchange_points(std::size_t a, std::size_t b) noexcept {
  // A relabel: a and b swap this frame's points; reported for the lag buffer's look-back.
  Track& ta = tracks_[a];
  Track& tb = tracks_[b];
  std::swap(ta.point, tb.point);
  owner_[static_cast<std::size_t>(ta.point)] = static_cast<std::int16_t>(a);
  owner_[static_cast<std::size_t>(tb.point)] = static_cast<std::int16_t>(b);
  report_exchange(a, b);
}

void Engine::report_exchange(std::size_t a, std::size_t b) noexcept {
  ++counters_.relabels;
  LabelCorrection c;
  c.kind = LabelCorrection::Kind::kExchange;
  c.a = static_cast<std::uint16_t>(a);
  c.b = static_cast<std::uint16_t>(b);
  (void)corrections_.push_back(c);
}

float Engine::pair_misfit(std::size_t m, const Vec3f& pos, std::size_t skip, int* checked,
                          int* broken) const noexcept {
  // Sum of ((d - mean) / tol)^2 over m's measured constraint neighbours except `skip`.
  float r2 = 0.0F;
  int c = 0;
  for (const Neighbor& nb : adj_[m]) {
    const int p = tracks_[nb.other].point;
    if (p < 0 || nb.other == skip) {
      continue;
    }
    const float e = nb.misfit((pts_[static_cast<std::size_t>(p)] - pos).norm());
    r2 += e * e;
    ++c;
    if (broken != nullptr && std::fabs(e) > 1.0F) {
      ++*broken;
    }
  }
  if (checked != nullptr) {
    *checked = c;
  }
  return r2;
}

void Engine::handle_leftovers() noexcept {
  const std::size_t n = model_.marker_count;
  if (tracked_count() == 0) {
    identify_from_scratch();
  }
  int measured = tracked_count();
  const int missing = static_cast<int>(n) - measured;
  int alive = 0;
  // The candidates alive at the start of the frame (the ones a point can continue).
  std::array<std::int16_t, kMaxPoints> live{};
  std::size_t nlive = 0;
  for (std::size_t k = 0; k < kMaxPoints; ++k) {
    Candidate& c = cands_[k];
    c.point = -1;
    if (c.alive) {
      ++alive;
      live[nlive++] = static_cast<std::int16_t>(k);
    }
  }
  // Match free points to the live candidates: same source id first, then nearest.
  for (std::size_t p = 0; p < npts_; ++p) {
    if (owner_[p] != -1) {
      continue;
    }
    if (missing == 0) {
      owner_[p] = -2;  // every marker is measured: an extra point is a ghost
      ++counters_.ghosts_rejected;
      continue;
    }
    if (measured > 0) {
      bool near_any = false;
      const float far2 = far_ghost_mm_ * far_ghost_mm_;
      for (std::size_t m = 0; m < n && !near_any; ++m) {
        near_any =
            tracks_[m].point >= 0 &&
            (pts_[static_cast<std::size_t>(tracks_[m].point)] - pts_[p]).squaredNorm() <= far2;
      }
      if (!near_any) {
        owner_[p] = -2;  // far from every marker
        ++counters_.ghosts_rejected;
        continue;
      }
    }
    std::size_t best = kMaxPoints;
    float best_d = 0.5F * config_.gate_max_mm;
    for (std::size_t i = 0; i < nlive; ++i) {
      const auto k = static_cast<std::size_t>(live[i]);
      Candidate& c = cands_[k];
      if (!c.alive || c.point >= 0) {
        continue;
      }
      const float d = continuation_mm(p, c);
      if (d < best_d) {
        best_d = d;
        best = k;
      }
    }
    if (best == kMaxPoints) {
      if (alive >= missing + 2) {
        owner_[p] = -2;  // more points than the model has markers to give them to
        ++counters_.ghosts_rejected;
        continue;
      }
      for (std::size_t k = 0; k < kMaxPoints; ++k) {
        if (!cands_[k].alive) {
          best = k;
          cands_[k] = Candidate{};
          cands_[k].alive = true;
          cands_[k].pos_mm = pts_[p];
          cands_[k].source_id = sids_[p];
          ++alive;
          break;
        }
      }
      if (best == kMaxPoints) {
        owner_[p] = -2;
        ++counters_.ghosts_rejected;
        continue;
      }
    } else {
      Candidate& c = cands_[best];
      // Another source id: the capture system saw a new trajectory (a marker reappearing where
      // a ghost ended); what the candidate coexisted with no longer speaks against it.
      const bool new_segment = sids_[p] != 0 && c.source_id != 0 && sids_[p] != c.source_id;
      c.span = new_segment ? 0 : c.span + advance_;
      c.vel_mm_per_frame = (pts_[p] - c.pos_mm) / static_cast<float>(advance_);
      c.pos_mm = pts_[p];
      c.source_id = sids_[p];
    }
    cands_[best].point = static_cast<int>(p);
    ++cands_[best].age;
    point_cand_[p] = static_cast<std::int16_t>(best);
    owner_[p] = -3;
    fate_[p] = PointFate::kCandidate;
  }
  for (std::size_t i = 0; i < nlive; ++i) {
    const auto k = static_cast<std::size_t>(live[i]);
    Candidate& c = cands_[k];
    if (c.alive && c.point < 0) {
      c.alive = false;  // a real marker that reappeared stays visible; flicker is ghosting
      note_continued_candidate(k);
    }
  }
  identify_candidates();
  for (std::size_t p = 0; p < npts_; ++p) {
    if (fate_[p] == PointFate::kCandidate) {
      ++counters_.unassigned_points;
    }
  }
}

std::size_t Engine::just_lost_owner(std::size_t m, std::size_t k, const Vec3f& cp,
                                    const std::int16_t* pom) const noexcept {
  // The structured search gave the candidate at cp to m, hidden for a while (longer than the
  // near-prediction bound) with a prediction. A marker measured in the previous frame that
  // lost its point (it moved past its gate: a foot at 50 Hz) and that the search left out,
  // with cp nearer its prediction in gates than m's and its constraints fitting but one,
  // is the owner (the tennis serve's seed 6: a lost LTOE took the point LHEE had one frame
  // before, for 7 s). Not for a marker without a prediction: the structure alone places it.
  const Track& t = tracks_[m];
  if (t.src == PredictionSource::kNone || t.since_meas <= near_max_gap_frames_) {
    return m;
  }
  std::size_t owner = m;
  float best = (cp - t.pred_mm).norm() / t.gate_mm;
  for (std::size_t o = 0; o < model_.marker_count; ++o) {
    const Track& u = tracks_[o];
    if (o == m || u.point >= 0 || pom[o] >= 0 || u.since_meas > advance_ ||
        u.src == PredictionSource::kNone || coexisted(o, k)) {
      continue;
    }
    const float gates = (cp - u.pred_mm).norm() / u.gate_mm;
    if (gates > kCandidatePredGates || gates >= best) {
      continue;
    }
    int checked = 0;
    float r2 = 0.0F;
    if (constraint_score(o, cp, &checked, &r2) <= 1.0F && r2 <= kNearMaxR2) {
      best = gates;
      owner = o;
    }
  }
  return owner;
}

void Engine::note_continued_candidate(std::size_t k) noexcept {
  // A candidate without a point this frame may have been continued by a hidden marker that
  // took its point in pass 2: then the candidate's earlier frames were that marker's (the lag
  // buffer labels them back). The same continuation test as for a candidate's own point.
  const Candidate& c = cands_[k];
  for (std::size_t m = 0; m < model_.marker_count; ++m) {
    const Track& t = tracks_[m];
    const bool reacquired =
        t.point >= 0 &&
        (t.since_meas > advance_ || t.state == TrackState::kUnseen || t.state == TrackState::kLost);
    if (!reacquired) {
      continue;
    }
    if (continuation_mm(static_cast<std::size_t>(t.point), c) < 0.5F * config_.gate_max_mm) {
      push_late(m, k, c.age);
      return;
    }
  }
}

bool Engine::coexisted(std::size_t m, std::size_t k, int pending) const noexcept {
  // A sight that failed the model does not count: a marker that followed a swapped source id
  // onto another's point may have left its own point to the candidate.
  const Track& t = tracks_[m];
  return t.state != TrackState::kUnseen && t.point < 0 && t.fit_once &&
         last_frame_number_ - t.fit_frame <= static_cast<std::uint64_t>(cands_[k].span + pending);
}

Vec3f Engine::candidate_expect(const Candidate& c) const noexcept {
  return c.pos_mm + c.vel_mm_per_frame * static_cast<float>(advance_);
}

float Engine::continuation_mm(std::size_t q, const Candidate& c) const noexcept {
  const float d = (pts_[q] - candidate_expect(c)).norm();
  return sids_[q] != 0 && sids_[q] == c.source_id ? 0.25F * d : d;
}

void Engine::match_live_candidates() noexcept {
  // Point p continues live candidate k when each is the other's nearest (continuation_mm, as
  // in handle_leftovers) within half the largest gate: the real marker beside a ghost is
  // often as near the ghost's expected position as the ghost's own point. O(C P + C^2).
  for (std::size_t p = 0; p < npts_; ++p) {
    continues_[p] = -1;
  }
  std::array<float, kMaxPoints> best{};
  for (std::size_t i = 0; i < nlive_cands_; ++i) {
    const Candidate& c = cands_[static_cast<std::size_t>(live_cands_[i])];
    cand_nearest_[i] = -1;
    // A candidate born in the previous frame (span 0) counts too: ghost_beside may count that
    // frame (its pending frames).
    float nd = 0.5F * config_.gate_max_mm;
    for (std::size_t q = 0; q < npts_; ++q) {
      const float d = owner_[q] != -2 ? continuation_mm(q, c) : 1.0e30F;
      if (d < nd) {
        nd = d;
        cand_nearest_[i] = static_cast<std::int16_t>(q);
      }
    }
    best[i] = nd;
  }
  for (std::size_t i = 0; i < nlive_cands_; ++i) {
    const int q = cand_nearest_[i];
    if (q < 0) {
      continue;
    }
    bool mutual = true;
    for (std::size_t j = 0; j < nlive_cands_ && mutual; ++j) {
      mutual =
          j == i || continuation_mm(static_cast<std::size_t>(q),
                                    cands_[static_cast<std::size_t>(live_cands_[j])]) >= best[i];
    }
    if (mutual) {
      continues_[static_cast<std::size_t>(q)] = live_cands_[i];
    }
  }
}

bool Engine::ghost_beside(std::size_t m, std::size_t p, float d2) const noexcept {
  // Association runs before handle_leftovers brings the candidates' spans up to this frame,
  // so a candidate's span does not yet count the previous frame, in which it was seen beside a
  // marker measured then. For a point the marker reaches only through the wider reach of a
  // lost point (outside its pass-1 gate) that frame counts (pending): the walk's seed 50,
  // L.Midfoot.Lat took a ghost born beside it the frame before, 46 mm off (gate 15.7 mm,
  // reach 63 mm), and followed it for 10 frames (0.178 % of the output). For every point:
  // the serve 0.012 points worse.
  const int k = continues_[p];
  const Track& t = tracks_[m];
  const bool wide = followed_last_frame(m) && d2 > t.error_gate_mm * t.error_gate_mm;
  if (k < 0 || !coexisted(m, static_cast<std::size_t>(k), wide ? advance_ : 0)) {
    return false;
  }
  const Candidate& c = cands_[static_cast<std::size_t>(k)];
  if (sids_[p] != 0 && sids_[p] == c.source_id) {
    return true;
  }
  return 4.0F * (pts_[p] - candidate_expect(c)).squaredNorm() < d2;
}

void Engine::push_late(std::size_t m, std::size_t candidate, int frames_back) noexcept {
  LabelCorrection lc;
  lc.kind = LabelCorrection::Kind::kLate;
  lc.a = static_cast<std::uint16_t>(m);
  lc.candidate = static_cast<std::uint16_t>(candidate);
  lc.frames_back = static_cast<std::uint16_t>(frames_back);
  (void)corrections_.push_back(lc);
}

bool Engine::far_from_hidden_mates(std::size_t m, const Vec3f& cp, const std::int16_t* pom,
                                   bool predicted) const noexcept {
  // A lost marker (no prediction of its own) placed by the structure: its tight neighbours
  // that are hidden but still predicted (hidden at most kMatePredMaxAgeS) say where it can be.
  // The candidate is out when its distance to such a prediction misses the constraint by more
  // than the tolerance plus kMatePredGates x the neighbour's gate (at least kMatePredFloorMm).
  // Case: the serve's seed 4, RASI (lost 118 frames, only T10 measured of its neighbours) took
  // RFRM's point, 367 mm further from LASI's prediction (hidden 34 frames) than the pelvis
  // allows, and the arm's markers shifted along for 60 frames.
  // For a marker with a prediction of its own (predicted): only mates hidden at most
  // kMateRecentS, their gate at least kMateRecentFloorMm (the serve's seed 7: the hidden LTOE
  // took a reflection 480 mm off on its one loose distance, LHEE hidden for that frame).
  const auto max_age =
      static_cast<int>((predicted ? kMateRecentS : kMatePredMaxAgeS) * config_.rate_hz);
  const float floor_mm = predicted ? kMateRecentFloorMm : kMatePredFloorMm;
  for (const Neighbor& nb : adj_[m]) {
    const Track& o = tracks_[nb.other];
    if (o.point >= 0 || pom[nb.other] >= 0 || o.src == PredictionSource::kNone ||
        nb.tol_mm > kTightTolMm || o.since_meas > max_age) {
      continue;
    }
    const float miss = std::fabs((cp - o.pred_mm).norm() - nb.mean_mm);
    if (miss > nb.tol_mm + kMatePredGates * std::max(o.gate_mm, floor_mm)) {
      return true;
    }
  }
  return false;
}

bool Engine::could_be_candidate(std::size_t o, std::size_t k, const Vec3f& cp,
                                const std::int16_t* pom) const noexcept {
  const Track& to = tracks_[o];
  if (to.point >= 0 || pom[o] >= 0 || to.state == TrackState::kUnseen || coexisted(o, k)) {
    return false;
  }
  return to.src == PredictionSource::kNone ||
         !((cp - to.pred_mm).norm() > kCandidatePredGates * to.gate_mm);
}

bool Engine::ambiguous_take(std::size_t m, std::size_t k, const Vec3f& cp,
                            const std::int16_t* pom) const noexcept {
  // A take on loose distances only (no tight neighbour measured) is left for a later frame
  // when another hidden marker, seen before and not placed by this search, fits the candidate
  // with as many measured distances and no more broken, and could be there (no prediction, or
  // one within the candidate reach), unless m's prediction is nearer than half of the other's.
  // The left and right markers of a pair placed symmetrically to the measured ones (the
  // pelvis against the sternum and T10) fit either way. Case: the serve's seed 11, RASI
  // (hidden 99 frames) took LASI's point 193 mm from its prediction (LASI's 290 mm).
  const Track& t = tracks_[m];
  for (const Neighbor& nb : adj_[m]) {
    if (tracks_[nb.other].point >= 0 && nb.tol_mm <= kTightTolMm) {
      return false;
    }
  }
  int checked = 0;
  const float bad = constraint_score(m, cp, &checked);
  float dm = t.src != PredictionSource::kNone ? (cp - t.pred_mm).norm() : kNoPrediction;
  if (dm > kAmbiguousFarGates * t.gate_mm) {
    dm = kNoPrediction;  // too far off to speak for m
  }
  for (std::size_t o = 0; o < model_.marker_count; ++o) {
    if (o == m || !could_be_candidate(o, k, cp, pom)) {
      continue;
    }
    const Track& to = tracks_[o];
    const float d = to.src != PredictionSource::kNone ? (cp - to.pred_mm).norm() : kNoPrediction;
    int oc = 0;
    const float ob = constraint_score(o, cp, &oc);
    if (oc == checked && ob <= bad && !(dm < kAmbiguousNearer * d)) {
      return true;
    }
  }
  return false;
}

std::size_t Engine::better_evidence_owner(std::size_t m, std::size_t k, const Vec3f& cp,
                                          const std::int16_t* pom) const noexcept {
  // The search ranks labelings of as many markers by their summed squared residuals, so a
  // marker with one measured distance beats one with seven that each fit a little less. A
  // hidden marker the search left out (not seen beside the candidate, the point within its
  // candidate reach, or for a lost one not far from its hidden mates) that fits the point
  // with kEvidenceFactor times m's measured distances and kEvidenceMargin more, none broken,
  // is the owner; the one with the most distances wins. Case: the
  // serve's seed 42, the hidden RUPA took the lost RBAK's point on its one distance to RSHO
  // (e = -0.82) while RBAK's seven fitted, and held it for 190 frames (98.85 -> 99.75 %).
  int checked = 0;
  (void)constraint_score(m, cp, &checked);
  std::size_t owner = m;
  int most = std::max(kEvidenceFactor * checked, checked + kEvidenceMargin) - 1;
  for (std::size_t o = 0; o < model_.marker_count; ++o) {
    if (o == m || !could_be_candidate(o, k, cp, pom) ||
        (tracks_[o].src == PredictionSource::kNone && far_from_hidden_mates(o, cp, pom))) {
      continue;
    }
    int oc = 0;
    const float ob = constraint_score(o, cp, &oc);
    if (oc > most && ob <= 0.0F) {
      most = oc;
      owner = o;
    }
  }
  return owner;
}

void Engine::identify_candidates() noexcept {
  if (scratch_job_) {
    return;  // the points belong to the search from scratch under way
  }
  const std::size_t n = model_.marker_count;
  std::array<Vec3f, kMaxPoints> cpos{};
  std::array<std::int16_t, kMaxPoints> cidx{};
  std::size_t nc = 0;
  for (std::size_t k = 0; k < kMaxPoints; ++k) {
    const Candidate& c = cands_[k];
    if (c.alive && c.point >= 0 && c.age >= config_.confirm_frames) {
      cpos[nc] = c.pos_mm;
      cidx[nc] = static_cast<std::int16_t>(k);
      ++nc;
    }
  }
  if (nc == 0) {
    return;
  }
  auto take = [&](std::size_t m, std::size_t ci) {
    Candidate& c = cands_[static_cast<std::size_t>(cidx[ci])];
    const auto p = static_cast<std::size_t>(c.point);
    owner_[p] = -1;
    assign(m, c.point, sids_[p]);
    c.alive = false;
    ++counters_.new_tracks;
    if (c.age > 1) {
      push_late(m, static_cast<std::size_t>(cidx[ci]), c.age - 1);
    }
  };
  std::array<std::uint8_t, kMaxPoints> taken{};
  if (model_.has_structure()) {
    std::array<Vec3f, kMaxMarkers> anchor{};
    std::array<std::uint8_t, kMaxMarkers> anchored{};
    bool any = false;
    for (std::size_t m = 0; m < n; ++m) {
      if (tracks_[m].point >= 0) {
        anchor[m] = pts_[static_cast<std::size_t>(tracks_[m].point)];
        anchored[m] = 1;
        any = true;
      }
    }
    if (any) {
      std::array<std::int16_t, kMaxMarkers> pom{};
      (void)scratch_.identify(anchor.data(), anchored.data(), cpos.data(), nc, false,
                              config_.candidate_budget, pom.data());
      for (std::size_t m = 0; m < n; ++m) {
        if (pom[m] < 0) {
          continue;
        }
        const Track& t = tracks_[m];
        const auto ci = static_cast<std::size_t>(pom[m]);
        const auto k = static_cast<std::size_t>(cidx[ci]);
        const Vec3f& cp = cpos[ci];
        if (coexisted(m, k)) {
          continue;  // seen beside the marker: a ghost (tennis serve seed 5, RSHO)
        }
        if (t.src != PredictionSource::kNone &&
            (cp - t.pred_mm).norm() > kCandidatePredGates * t.gate_mm) {
          continue;  // fits the distances but not where the marker can be: a ghost near a mate
        }
        if (far_from_hidden_mates(m, cp, pom.data(), t.src != PredictionSource::kNone)) {
          continue;  // a point its hidden mates cannot be beside
        }
        if (ambiguous_take(m, k, cp, pom.data())) {
          continue;  // another hidden marker fits as well (the serve's RASI on LASI's point)
        }
        taken[ci] = 1;
        take(just_lost_owner(better_evidence_owner(m, k, cp, pom.data()), k, cp, pom.data()), ci);
      }
    }
  }
  if (model_.has_structure()) {
    // A candidate the structured search left, in reach of exactly one hidden marker's
    // prediction (and that marker in reach of no other candidate), that fits the marker's
    // constraints but one: at sprint speed a skin marker stretches one distance past the
    // model's range for a few frames after it reappears. A ghost near the hidden marker fits
    // the tight constraints worse (the mean-residual bound) or breaks more of them.
    std::array<std::int16_t, kMaxPoints> near_m{};
    for (std::size_t ci = 0; ci < nc; ++ci) {
      near_m[ci] = -1;
      if (taken[ci] != 0) {
        continue;
      }
      int hits = 0;
      for (std::size_t m = 0; m < n; ++m) {
        const Track& t = tracks_[m];
        if (t.point >= 0 || t.src == PredictionSource::kNone ||
            coexisted(m, static_cast<std::size_t>(cidx[ci]))) {
          continue;
        }
        if ((cpos[ci] - t.pred_mm).norm() <= kCandidatePredGates * t.gate_mm) {
          ++hits;
          near_m[ci] = static_cast<std::int16_t>(m);
        }
      }
      if (hits != 1 ||
          tracks_[static_cast<std::size_t>(near_m[ci])].since_meas > near_max_gap_frames_) {
        near_m[ci] = -1;
      }
    }
    for (std::size_t ci = 0; ci < nc; ++ci) {
      if (near_m[ci] < 0) {
        continue;
      }
      const auto m = static_cast<std::size_t>(near_m[ci]);
      bool alone = true;
      for (std::size_t cj = 0; cj < nc && alone; ++cj) {
        alone = cj == ci || taken[cj] != 0 || coexisted(m, static_cast<std::size_t>(cidx[cj])) ||
                (cpos[cj] - tracks_[m].pred_mm).norm() > kCandidatePredGates * tracks_[m].gate_mm;
      }
      if (!alone) {
        continue;
      }
      const auto cpt = static_cast<std::size_t>(cands_[static_cast<std::size_t>(cidx[ci])].point);
      if (fits_but_one(m, cpos[ci], cpt, kNearMinChecked)) {
        taken[ci] = 1;
        take(m, ci);
      }
    }
    // A candidate the search left that fits one never-seen marker's constraints but one, and
    // that marker no other candidate. The search needs every distance, and the sprint's first
    // frames (the recording's edge) stretch one past the model's range: LTHLP's to LTHLD in
    // frame 0 (e = -1.5), RTIAP's to RTIAD in frame 1 (e = 1.1); both were unlabeled until
    // frame 3. Without a prediction to bound where the marker can be, one more distance is
    // needed than near a prediction (kUnseenMinChecked).
    // The never-seen markers with enough measured neighbours (the pairs below cost one
    // constraint_score each).
    std::array<std::int16_t, kMaxMarkers> eligible{};
    std::size_t ne = 0;
    for (std::size_t m = 0; m < n; ++m) {
      if (tracks_[m].state != TrackState::kUnseen || tracks_[m].point >= 0) {
        continue;
      }
      int measured_nb = 0;
      for (const Neighbor& nb : adj_[m]) {
        measured_nb += tracks_[nb.other].point >= 0 ? 1 : 0;
      }
      if (measured_nb >= kUnseenMinChecked) {
        eligible[ne++] = static_cast<std::int16_t>(m);
      }
    }
    std::array<std::int16_t, kMaxPoints> unseen_m{};
    std::array<std::uint8_t, kMaxMarkers> fitted{};
    for (std::size_t ci = 0; ci < nc; ++ci) {
      unseen_m[ci] = -1;
      if (taken[ci] != 0 || ne == 0) {
        continue;
      }
      int hits = 0;
      const auto cpt = static_cast<std::size_t>(cands_[static_cast<std::size_t>(cidx[ci])].point);
      for (std::size_t e = 0; e < ne; ++e) {
        const auto m = static_cast<std::size_t>(eligible[e]);
        if (!fits_but_one(m, cpos[ci], cpt, kUnseenMinChecked)) {
          continue;
        }
        ++hits;
        unseen_m[ci] = static_cast<std::int16_t>(m);
        fitted[m] = static_cast<std::uint8_t>(std::min(fitted[m] + 1, 2));
      }
      if (hits != 1) {
        unseen_m[ci] = -1;
      }
    }
    for (std::size_t ci = 0; ci < nc; ++ci) {
      if (unseen_m[ci] >= 0 && fitted[static_cast<std::size_t>(unseen_m[ci])] == 1) {
        taken[ci] = 1;
        take(static_cast<std::size_t>(unseen_m[ci]), ci);
      }
    }
  }
  // Markers the structure cannot place (no model, or no constraints to a measured marker):
  // an unseen slot first (new marker, the study's behaviour), else the nearest prediction.
  for (std::size_t ci = 0; ci < nc; ++ci) {
    if (taken[ci] != 0) {
      continue;
    }
    std::size_t target = n;
    float best = 1.0e30F;
    for (std::size_t m = 0; m < n; ++m) {
      const Track& t = tracks_[m];
      if (t.point >= 0 || coexisted(m, static_cast<std::size_t>(cidx[ci]))) {
        continue;
      }
      bool constrained = false;
      if (model_.has_structure()) {
        for (const Neighbor& nb : adj_[m]) {
          if (tracks_[nb.other].point >= 0) {
            constrained = true;  // had its chance in the structured search
            break;
          }
        }
      }
      if (constrained) {
        continue;
      }
      float d = 1.0e30F;
      const std::uint32_t sid = cands_[static_cast<std::size_t>(cidx[ci])].source_id;
      if (t.state == TrackState::kUnseen && sid == m + 1) {
        d = 1.0e19F;  // the slot its source id names
      } else if (t.state == TrackState::kUnseen) {
        d = 1.0e20F + static_cast<float>(m);  // after every predicted marker, in slot order
      } else if (t.src != PredictionSource::kNone) {
        d = (cpos[ci] - t.pred_mm).norm();
        if (d > 2.0F * config_.gate_max_mm) {
          continue;
        }
      } else {
        d = 1.0e10F + (cpos[ci] - t.last_meas_mm).norm();
      }
      if (d < best) {
        best = d;
        target = m;
      }
    }
    if (target < n) {
      take(target, ci);
      taken[ci] = 1;
      // No constraint neighbour vouches for it: until one is measured beside it, it is not a
      // reference for its neighbours' predictions (a lost marker that took a far ghost would
      // drag them along: tennis serve LTOE, 2.1 m).
      tracks_[target].weak = model_.has_structure() && !adj_[target].empty();
    }
  }
  for (std::size_t ci = 0; ci < nc; ++ci) {
    Candidate& c = cands_[static_cast<std::size_t>(cidx[ci])];
    if (taken[ci] == 0 && c.age >= config_.candidate_max_age) {
      const auto p = static_cast<std::size_t>(c.point);
      owner_[p] = -2;
      fate_[p] = PointFate::kGhost;
      ++counters_.ghosts_rejected;
      c.alive = false;
    }
  }
}

bool Engine::followed_last_frame(std::size_t m) const noexcept {
  const Track& t = tracks_[m];
  return t.since_meas == advance_ && t.state != TrackState::kLost && t.run >= kKnownVelocityRun;
}

bool Engine::fits_but_one(std::size_t m, const Vec3f& cp, std::size_t cpt,
                          int min_checked) const noexcept {
  int checked = 0;
  float r2 = 0.0F;
  const float bad = constraint_score(m, cp, &checked, &r2);
  return checked >= min_checked && bad <= 1.0F && r2 <= kNearMaxR2 &&
         !breaks_grossly(m, cpt, checked);
}

void Engine::identify_from_scratch() noexcept {
  if (scratch_frame_ == frames_) {
    return;  // at most one search per frame (bounded cost)
  }
  scratch_frame_ = frames_;
  const std::size_t n = model_.marker_count;
  std::array<Vec3f, kMaxPoints> fp{};
  std::array<std::int16_t, kMaxPoints> fi{};
  std::size_t nf = 0;
  for (std::size_t p = 0; p < npts_; ++p) {
    if (owner_[p] == -1) {
      fp[nf] = pts_[p];
      fi[nf] = static_cast<std::int16_t>(p);
      ++nf;
    }
  }
  if (nf == 0) {
    return;
  }
  if (!model_.has_structure()) {
    // Nothing to identify with: the points become the markers in slot order (start-up only).
    bool all_unseen = true;
    for (std::size_t m = 0; m < n; ++m) {
      all_unseen = all_unseen && tracks_[m].state == TrackState::kUnseen;
    }
    if (!all_unseen) {
      return;
    }
    // A source id s in 1..n names slot s-1 (files: column index + 1); the others fill the
    // remaining slots in order.
    std::array<std::uint8_t, kMaxPoints> done{};
    for (std::size_t k = 0; k < nf; ++k) {
      const std::uint32_t sid = sids_[static_cast<std::size_t>(fi[k])];
      if (sid >= 1 && sid <= n && tracks_[sid - 1].point < 0) {
        assign(sid - 1, fi[k], sid);
        ++counters_.new_tracks;
        done[k] = 1;
      }
    }
    std::size_t slot = 0;
    for (std::size_t k = 0; k < nf; ++k) {
      if (done[k] != 0) {
        continue;
      }
      while (slot < n && tracks_[slot].point >= 0) {
        ++slot;
      }
      if (slot == n) {
        break;
      }
      assign(slot, fi[k], sids_[static_cast<std::size_t>(fi[k])]);
      ++counters_.new_tracks;
    }
    return;
  }
  if (scratch_job_) {
    follow_scratch_points();
    int alive = 0;
    for (std::size_t k = 0; k < job_n_; ++k) {
      alive += job_point_[k] >= 0 ? 1 : 0;
    }
    if (alive >= std::min(3, static_cast<int>(n))) {
      if (scratch_.run(scratch_quantum())) {
        scratch_job_ = false;
        apply_scratch();
      }
      return;
    }
    scratch_job_ = false;  // lost the points it started with: start again on this frame's
  }
  if (nf < 3 && n >= 3) {
    return;
  }
  ++scratch_runs_;
  scratch_.begin(nullptr, nullptr, fp.data(), nf, true, config_.scratch_budget);
  job_n_ = nf;
  job_frame_ = frames_;
  for (std::size_t k = 0; k < nf; ++k) {
    job_point_[k] = fi[k];
    job_pos_[k] = fp[k];
    job_vel_[k] = Vec3f::Zero();
  }
  job_followed_ = false;
  if (!scratch_.run(scratch_quantum())) {
    scratch_job_ = true;  // goes on in the next frames
    return;
  }
  apply_scratch();
}

void Engine::apply_scratch() noexcept {
  const std::size_t n = model_.marker_count;
  std::array<std::int16_t, kMaxMarkers> pom{};
  const ScratchResult r = scratch_.result(pom.data());
  if (r.labeled < std::min(3, static_cast<int>(n))) {
    return;
  }
  for (std::size_t m = 0; m < n; ++m) {
    if (pom[m] < 0) {
      continue;
    }
    const std::int16_t p = job_point_[static_cast<std::size_t>(pom[m])];
    if (p >= 0 && owner_[static_cast<std::size_t>(p)] == -1 && tracks_[m].point < 0) {
      assign(m, p, sids_[static_cast<std::size_t>(p)]);
      ++counters_.new_tracks;
    }
  }
  if (job_frame_ == frames_) {
    return;  // labeled in the frame it was searched on
  }
  // The earlier frames of the search: each point was a candidate track meanwhile (created
  // from the point in the previous frame, so at exactly its position then). That track
  // becomes the marker, and the lag buffer labels its held frames back (a late
  // identification).
  for (std::size_t m = 0; m < n; ++m) {
    if (tracks_[m].point < 0 || pom[m] < 0) {
      continue;
    }
    const Vec3f prev = job_prev_pos_[static_cast<std::size_t>(pom[m])];
    for (std::size_t c = 0; c < kMaxPoints; ++c) {
      Candidate& cd = cands_[c];
      if (!cd.alive || cd.pos_mm != prev) {
        continue;
      }
      cd.alive = false;
      if (cd.age > 0) {
        push_late(m, c, cd.age);
      }
      break;
    }
  }
}

void Engine::follow_scratch_points() noexcept {
  // Each point of the search's frame moves on to the free point of this frame nearest to where
  // its velocity takes it, when that point's nearest is it in turn (mutual nearest neighbours)
  // and it lies within the reach: the fastest expected motion for a point without a velocity
  // yet, else a few millimetres plus half the distance it moved in the last frame. Otherwise
  // it is lost to the search (it may have stood for a marker hidden meanwhile).
  const auto adv = static_cast<float>(advance_);
  const float fastest = config_.max_speed_mm_per_s * adv / config_.rate_hz;
  std::array<std::int16_t, kMaxPoints> nearest_job{};
  std::array<float, kMaxPoints> nearest_d2{};
  for (std::size_t p = 0; p < npts_; ++p) {
    nearest_job[p] = -1;
    nearest_d2[p] = 1.0e30F;
  }
  std::array<std::int16_t, kMaxPoints> cand{};
  for (std::size_t k = 0; k < job_n_; ++k) {
    cand[k] = -1;
    if (job_point_[k] < 0) {
      continue;
    }
    const Vec3f expect = job_pos_[k] + job_vel_[k] * adv;
    const float reach =
        job_followed_ ? std::min(fastest, config_.gate_min_mm + 0.5F * job_vel_[k].norm() * adv)
                      : std::max(config_.gate_min_mm, fastest);
    float best = reach * reach;
    for (std::size_t p = 0; p < npts_; ++p) {
      if (owner_[p] != -1) {
        continue;
      }
      const float d2 = (pts_[p] - expect).squaredNorm();
      if (d2 < nearest_d2[p]) {
        nearest_d2[p] = d2;
        nearest_job[p] = static_cast<std::int16_t>(k);
      }
      if (d2 < best) {
        best = d2;
        cand[k] = static_cast<std::int16_t>(p);
      }
    }
  }
  for (std::size_t k = 0; k < job_n_; ++k) {
    if (job_point_[k] < 0) {
      continue;
    }
    const std::int16_t p = cand[k];
    if (p >= 0 && nearest_job[static_cast<std::size_t>(p)] == static_cast<std::int16_t>(k)) {
      const Vec3f now = pts_[static_cast<std::size_t>(p)];
      job_prev_pos_[k] = job_pos_[k];
      job_vel_[k] = (now - job_pos_[k]) / adv;
      job_point_[k] = p;
      job_pos_[k] = now;
    } else {
      job_point_[k] = -1;
    }
  }
  job_followed_ = true;  // every point still followed has a velocity now
}

void Engine::update_tracks() noexcept {
  const std::size_t n = model_.marker_count;
  for (std::size_t m = 0; m < n; ++m) {
    Track& t = tracks_[m];
    if (t.point >= 0) {
      const auto p = static_cast<std::size_t>(t.point);
      const Vec3f z = pts_[p];
      const Vec3f prev_meas_mm = t.last_meas_mm;
      t.meas_mm = z;
      const TrackState prev = t.state;
      const bool fresh = prev == TrackState::kUnseen || prev == TrackState::kLost;
      t.gap_before = fresh ? 0 : std::max(0, t.since_meas - 1);
      if (fresh || t.gap_before > kLongGapReset) {
        t.kf.reset(z);
        t.avp.reset();
        t.innov_ms_mm2 = 0.0F;
      } else {
        t.kf.update(z);
        const Vec3f inn = t.kf.last_innovation_mm();
        if (t.gap_before == 0) {
          t.innov_ms_mm2 += innov_alpha_ * (inn.squaredNorm() / 3.0F - t.innov_ms_mm2);
        }
        // Keep the average-velocity history consecutive across a short gap.
        for (int k = 1; k <= t.gap_before && t.avp.size() > 0; ++k) {
          const float a = static_cast<float>(k) / static_cast<float>(t.gap_before + 1);
          t.avp.push(t.last_meas_mm + a * (z - t.last_meas_mm));
        }
      }
      t.avp.push(z);
      const bool reappeared = !fresh && t.gap_before > 0 && t.had_output;
      if (reappeared && config_.blend_frames > 1) {
        t.blend.start(t.out_mm);
        t.state = TrackState::kBlending;
      } else if (t.state == TrackState::kBlending && t.blend.active()) {
        t.state = TrackState::kBlending;
      } else {
        t.state = TrackState::kAvailable;
      }
      if (sids_[p] != 0) {
        t.source_id = sids_[p];  // continued elsewhere when it changed
      }
      t.last_meas_mm = z;
      if (t.weak) {
        for (const Neighbor& nb : adj_[m]) {
          if (tracks_[nb.other].point >= 0 && !tracks_[nb.other].weak) {
            t.weak = false;  // a constraint neighbour is measured beside it: a reference again
            break;
          }
        }
      }
      t.since_meas = 0;
      t.since_acquired = (fresh || t.gap_before > 0) ? 0 : t.since_acquired + 1;
      t.run = (fresh || t.gap_before > 0) ? 1 : t.run + 1;
      const bool established = t.clean && t.state == TrackState::kAvailable &&
                               t.since_acquired >= config_.provisional_frames;
      if (t.last_established && !established) {
        // No longer trusted (fits the model worse, or re-acquired): the last trusted sight
        // becomes the reference.
        t.tsnap_mm = t.nsnap_mm;
        t.tsnap_self_mm = prev_meas_mm;
        t.tsnap_mask = t.nsnap_mask;
      }
      t.last_established = established;
      if (t.last_established) {
        t.tsnap_frame = last_frame_number_;
      }
      if (!t.unfit) {
        t.fit_frame = last_frame_number_;
        t.fit_once = true;
      }
      t.nsnap_mask = 0;
      for (std::size_t k = 0; k < adj_[m].size(); ++k) {
        const int q = tracks_[adj_[m][k].other].point;
        if (q >= 0) {
          t.nsnap_mm[k] = pts_[static_cast<std::size_t>(q)];
          t.nsnap_mask |= 1U << k;
        }
      }
      const int c = cluster_of_[m];
      if (c >= 0) {
        const Cluster& cl = model_.clusters[static_cast<std::size_t>(c)];
        t.snap_mask = 0;
        for (std::size_t i = 0; i < cl.members.size(); ++i) {
          const int q = tracks_[cl.members[i]].point;
          if (q >= 0) {
            t.snap_mm[i] = pts_[static_cast<std::size_t>(q)];
            t.snap_mask |= 1U << i;
          }
        }
      }
      continue;
    }
    if (t.state == TrackState::kUnseen) {
      continue;
    }
    if (t.last_established) {
      // Hidden (or dropped) after an established sight: that sight becomes the trusted
      // reference until the marker is established again.
      t.tsnap_mm = t.nsnap_mm;
      t.tsnap_self_mm = t.last_meas_mm;
      t.tsnap_mask = t.nsnap_mask;
      t.last_established = false;
    }
    if (t.state != TrackState::kLost) {
      t.kf.update_missing();
    }
    t.blend.cancel();
    t.state = t.src == PredictionSource::kNone ? TrackState::kLost : TrackState::kMissing;
  }
}

void Engine::write_output(const PointFrame& in, MarkerFrame& out) noexcept {
  (void)in;
  const std::size_t n = model_.marker_count;
  (void)out.markers.resize(n);
  for (std::size_t m = 0; m < n; ++m) {
    Track& t = tracks_[m];
    MarkerSample& s = out.markers[m];
    if (t.point >= 0) {
      const Vec3f data = config_.smooth_output ? t.kf.position_mm() : t.meas_mm;
      s.expected_error_mm = config_.smooth_output ? t.kf.position_std_mm() : model_.noise_mm;
      if (t.state == TrackState::kBlending) {
        s.pos_mm = t.blend.step(data);
        s.state = MarkerState::kBlended;
        s.expected_error_mm = std::max(s.expected_error_mm, (s.pos_mm - data).norm());
        if (!t.blend.active()) {
          t.state = TrackState::kAvailable;
        }
      } else {
        s.pos_mm = data;
        s.state = MarkerState::kMeasured;
      }
    } else if (t.src != PredictionSource::kNone) {
      s.pos_mm = t.pred_mm;
      s.state = MarkerState::kPredicted;
      s.expected_error_mm = t.pred_err_mm;
    } else {
      s.pos_mm = Vec3f::Zero();
      s.state = MarkerState::kMissing;
      s.expected_error_mm = 0.0F;
    }
    t.had_output = has_position(s.state);
    if (t.had_output) {
      t.out_mm = s.pos_mm;
    }
  }
  out.counters = counters_;
  out.health = summarize_health(out, config_.degraded_share);
}

}  // namespace core::engine
