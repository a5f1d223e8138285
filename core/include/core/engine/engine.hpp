// Engine: real-time marker identification and gap filling, one PointFrame in, one MarkerFrame
// out (one sample per model marker, in model order). Per frame:
//   1. time update of every track (Kalman3 + average-velocity history, frame gaps included);
//   2. pass 1: markers measured in the previous frame are associated with the points (gates from
//      noise + 1-frame prediction error, global assignment per connected component);
//   3. the best prediction for every other marker: rigid cluster fit (>= 3 members visible now),
//      else a rigid fit of its constraint neighbours corrected by their distances, else own
//      history corrected by distance constraints to visible neighbours, else own history;
//   4. pass 2: those markers are associated with the remaining points (gate grows with the gap,
//      capped);
//   5. swap repair (source ids exchanged between two markers; distance constraints broken by two
//      markers that fit when exchanged), ghost rules, candidate tracks (unconfirmed, identified
//      by the model's distance structure, or near the prediction of the one briefly hidden
//      marker that can reach them), identification from scratch when nothing is tracked;
//   6. output: measured (optionally Kalman-smoothed), predicted, blended after reappearance (the
//      study's n-frame rule), missing.
// Callers: firmware (through a FrameProcessor), LaggedEngine, host_sim (clean, sim, demo), tests.
// Cost: bounded per step: O(M + P) tracks/points, gating O(M P), assignment per component
// (Hungarian up to 32 x 64, greedy beyond), scratch identification bounded by a work budget.
// No heap, no exceptions. The object is large (~1.0 MB): make it static or allocate it once in
// the configure phase. Units: mm, µs, frames.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "core/dsp/blend.hpp"
#include "core/dsp/distance_constraints.hpp"
#include "core/dsp/kalman.hpp"
#include "core/dsp/predict.hpp"
#include "core/engine/assignment.hpp"
#include "core/engine/marker_model.hpp"
#include "core/engine/scratch_id.hpp"
#include "core/fixed_vector.hpp"
#include "core/limits.hpp"
#include "core/status.hpp"
#include "core/types.hpp"

namespace core::engine {

/// Per-track state (the study's states plus unseen and the candidate stage).
enum class TrackState : std::uint8_t {
  kUnseen = 0,     // not identified yet (start-up, or after being lost)
  kAvailable = 1,  // measured this frame
  kMissing = 2,    // hidden, predicted
  kBlending = 3,   // reappeared, the output blends from the prediction to the data
  kLost = 4,       // hidden too long without a usable prediction: output missing
};

[[nodiscard]] const char* to_string(TrackState s) noexcept;

/// Where a hidden marker's position came from this frame.
enum class PredictionSource : std::uint8_t {
  kNone = 0,
  kOwnHistory = 1,
  kConstraints = 2,  // own history corrected by distance constraints
  kRigid = 3,        // rigid cluster fit
  kNeighbours = 4,   // rigid fit of the constraint neighbours (as they were at the last sight)
};

[[nodiscard]] const char* to_string(PredictionSource s) noexcept;

enum class OwnPredictor : std::uint8_t {
  kAverageVelocity = 0,  // the study's n = 12 average velocity
  kKalman = 1,           // Kalman3 (order 3) extrapolation
};

/// What happened to a point of the input frame.
enum class PointFate : std::uint8_t {
  kAssigned = 0,   // measured position of a marker
  kGhost = 1,      // rejected
  kCandidate = 2,  // held by an unconfirmed track
};

/// A decision of this step that changes labels the engine gave in earlier frames: the lag
/// buffer (LaggedEngine) applies it to the frames it still holds; at lag 0 it is only reported.
struct LabelCorrection {
  enum class Kind : std::uint8_t {
    kExchange = 0,  // markers a and b exchanged their points (a relabel): the engine had
                    // followed a swap, which may have started frames earlier
    kLate = 1,      // marker a was identified from a candidate track that held its point for
                    // `frames_back` earlier frames (candidate slot `candidate`), unlabeled then
  };
  Kind kind = Kind::kExchange;
  std::uint16_t a = 0;
  std::uint16_t b = 0;
  std::uint16_t candidate = 0;
  std::uint16_t frames_back = 0;
};
inline constexpr std::size_t kMaxCorrections = kMaxMarkers;

struct EngineConfig {
  float rate_hz = 200.0F;
  /// Reappearance blend length (frames); 1 = jump to the data.
  int blend_frames = 10;
  /// Average-velocity history (the study's n).
  int avg_velocity_n = 12;
  OwnPredictor own_predictor = OwnPredictor::kAverageVelocity;
  bool use_rigid = true;
  bool use_constraints = true;
  /// Rigid fit of the marker's constraint neighbours (>= 3 measured now and at its last
  /// sight) for markers without a usable cluster: skin markers of one segment move together.
  bool use_neighbour_fit = true;
  /// Output measured markers through the Kalman filter (no lag: filtered, not delayed).
  bool smooth_output = false;
  /// Gate radius = gate_sigma x expected error, clamped to [gate_min_mm, gate_max_mm].
  float gate_sigma = 4.0F;
  float gate_min_mm = 4.0F;
  float gate_max_mm = 100.0F;
  /// Fastest marker motion expected (mm/s): the gate of a track too young to know its
  /// velocity, and how far a point that keeps the marker's source id may have moved.
  float max_speed_mm_per_s = 20000.0F;
  /// Acceleration assumed by the own-history error model: e(k) = 0.5 a (k dt)^2 (mm/s^2).
  float own_accel_mm_per_s2 = 8000.0F;
  /// Own-history predictions are given up after this many frames (0 = 2 s).
  int max_predict_frames = 0;
  /// Frames a candidate track must live before it may be identified (1 = at once: the
  /// provisional checks of a re-acquired marker reject wrong identifications; measured better
  /// than 2 or 3 on every recording in docs/ENGINE.md).
  int confirm_frames = 1;
  /// A candidate not identified after this many frames is a ghost.
  int candidate_max_age = 40;
  /// Subtracted from the normalised assignment cost (gate = 1) when a point keeps its
  /// marker's source id: a prior, not a rule.
  float source_id_bonus = 0.3F;
  /// Tolerance of a distance constraint (identification, consistency, swap checks):
  /// margin_std x sqrt(std^2 + 2 noise^2) + tol_mm (two noisy points make one distance).
  float constraint_margin_std = 3.0F;
  float constraint_tol_mm = 1.5F;
  /// A marker re-acquired less than this many frames ago is provisional: it is dropped again
  /// when its distance constraints break.
  int provisional_frames = 20;
  /// ... or when the mean of ((d - mean) / tolerance)^2 over its tight (<= 20 mm) checked
  /// constraints (two or more) exceeds
  /// this (a marker's own point averages about 1/9 with the default 3-sigma tolerance).
  float provisional_max_r2 = 0.5F;
  /// A point farther than this from every measured marker is a ghost (0 = from the model).
  float far_ghost_mm = 0.0F;
  /// Swap check of two close constraint neighbours: exchanged when the sum of their squared
  /// normalised constraint residuals drops by more than this (0 = off).
  float pair_swap_gain = 3.0F;
  /// ... and for a pair with fewer than three other measured constraints, one of them
  /// provisional: the gains of the frames, less 0.05 each, summed (CUSUM) up to this (0 = off).
  float swap_evidence = 1.0F;
  /// Work budget of one identification from scratch (distance checks; start-up, total loss).
  std::uint32_t scratch_budget = 10000000;
  /// Work of that search per step (0 = the whole search in the step that starts it, the
  /// offline tools' setting): a larger search goes on over the next frames on the points it
  /// started with, followed frame to frame, and labels them when it ends (those frames stay
  /// unlabeled). About 14 ns per unit on the development host; gaplessd sets 10^5 (~1.4 ms of
  /// a 5 ms cycle there; `scratch_step_work` in its config, docs/deploy.md).
  std::uint32_t scratch_step_work = 0;
  /// Work budget of the per-frame identification of candidate tracks against the measured
  /// markers (anchored search). As large as the scratch budget by default: a search cut short
  /// finds nothing and is tried again in the next frame while the candidate lives. A cap of 2e5
  /// gave the same labels on the real recordings; on gaplessd's probe scene one run with it had
  /// 61 overruns in 6000 cycles and one without it none, but other runs without it had 75 and
  /// 354 (docs/PERFORMANCE.md): the cap's effect on the daemon is not established.
  std::uint32_t candidate_budget = 10000000;
  /// Label a group of measured markers again by the structure search when their points break
  /// distances among themselves for 5 frames, or when a candidate track that a hidden
  /// neighbour of theirs could be lives on unidentified for 5 (docs/ENGINE.md, step 7f).
  bool region_relabel = true;
  /// Health: degraded when at least this share of markers is filled or missing.
  float degraded_share = 0.25F;
};

class Engine {
 public:
  /// Copies the model and builds the adjacency; kInvalidArgument for a bad model or config.
  [[nodiscard]] Status configure(const MarkerModel& model, const EngineConfig& config) noexcept;
  /// Forgets all tracks (as at start-up).
  void reset() noexcept;
  /// One frame. Before a successful configure() the output is empty.
  void step(const PointFrame& in, MarkerFrame& out) noexcept;

  [[nodiscard]] const MarkerModel& model() const noexcept { return model_; }
  [[nodiscard]] const EngineConfig& config() const noexcept { return config_; }
  [[nodiscard]] std::size_t marker_count() const noexcept { return model_.marker_count; }

  // Introspection of the last step (scoring, the lag buffer, tests).
  /// Input point index that marker m was measured from, -1 when none.
  [[nodiscard]] int assigned_point(std::size_t m) const noexcept { return tracks_[m].point; }
  [[nodiscard]] TrackState track_state(std::size_t m) const noexcept { return tracks_[m].state; }
  [[nodiscard]] PredictionSource prediction_source(std::size_t m) const noexcept {
    return tracks_[m].src;
  }
  /// The prediction for this frame made before association (valid when has_prediction()).
  [[nodiscard]] const Vec3f& predicted_mm(std::size_t m) const noexcept {
    return tracks_[m].pred_mm;
  }
  [[nodiscard]] bool has_prediction(std::size_t m) const noexcept {
    return tracks_[m].src != PredictionSource::kNone;
  }
  /// Association gate radius of the marker's last pass (mm; diagnostics).
  [[nodiscard]] float gate_mm(std::size_t m) const noexcept { return tracks_[m].gate_mm; }
  /// Measured this frame after `gap_before()` missing frames (0 = continuous).
  [[nodiscard]] int gap_before(std::size_t m) const noexcept { return tracks_[m].gap_before; }
  /// The raw measured position this frame (valid when assigned_point(m) >= 0).
  [[nodiscard]] const Vec3f& measured_mm(std::size_t m) const noexcept {
    return tracks_[m].meas_mm;
  }
  /// Source id the marker currently continues under (0 = none).
  [[nodiscard]] std::uint32_t source_id(std::size_t m) const noexcept {
    return tracks_[m].source_id;
  }
  /// Fate of input point p of the last step.
  [[nodiscard]] PointFate point_fate(std::size_t p) const noexcept { return fate_[p]; }
  /// Label corrections of the last step (exchanges, late identifications), in order.
  [[nodiscard]] const FixedVector<LabelCorrection, kMaxCorrections>& corrections() const noexcept {
    return corrections_;
  }
  /// Candidate track (slot index) holding input point p in the last step, -1 when none.
  [[nodiscard]] int point_candidate(std::size_t p) const noexcept { return point_cand_[p]; }
  /// Misfit of marker m at `pos` to the other markers measured in `frame` (an output frame
  /// of this engine; markers skip_a and skip_b left out, -1 for none): the sum over its
  /// distance constraints of ((d - mean) / tolerance)^2, tolerance as in the step's own checks.
  [[nodiscard]] float constraint_misfit(const MarkerFrame& frame, std::size_t m, const Vec3f& pos,
                                        int skip_a, int skip_b) const noexcept;
  /// For a held output frame (the lag's look-back): how many more of the model's chiralities
  /// of the pair (a, b) see a and b exchanged than see them right (measured samples only).
  [[nodiscard]] int mirror_balance(const MarkerFrame& frame, std::size_t a,
                                   std::size_t b) const noexcept;
  /// A distance constraint as seen from one of its markers (the other one, its statistics
  /// and tolerances as the step checks them).
  struct Neighbor {
    MarkerIndex other = 0;
    float mean_mm = 0.0F;
    float std_mm = 0.0F;
    float tol_mm = 0.0F;  // from std and noise: tight or loose (kTightTolMm)
    // The tolerance below and above the mean: tol_mm, or out to the learned range where it
    // reaches farther (a distance's heavy tail).
    float tol_lo_mm = 0.0F;
    float tol_hi_mm = 0.0F;
    /// The distance d's deviation from the mean in tolerances of its side.
    [[nodiscard]] float misfit(float d) const noexcept {
      return (d - mean_mm) / (d < mean_mm ? tol_lo_mm : tol_hi_mm);
    }
  };
  /// Marker m's constraint neighbours (at most kMaxNeighbors, the steadiest distances).
  [[nodiscard]] const FixedVector<Neighbor, kMaxNeighbors>& neighbours(
      std::size_t m) const noexcept {
    return adj_[m];
  }
  /// Weight of a neighbour whose distance to the marker has this std in a rigid fit of the
  /// neighbours: 1 / (std^2 + 2 noise^2), finite for a noiseless model.
  [[nodiscard]] float neighbour_weight(float std_mm) const noexcept;
  /// Totals since reset.
  [[nodiscard]] std::uint64_t frames() const noexcept { return frames_; }
  [[nodiscard]] std::uint64_t scratch_runs() const noexcept { return scratch_runs_; }

 private:
  struct Track {
    TrackState state = TrackState::kUnseen;
    dsp::Kalman3 kf;
    dsp::AverageVelocityPredictor avp;
    dsp::ReappearanceBlend blend;
    Vec3f meas_mm = Vec3f::Zero();  // this frame's raw point
    Vec3f last_meas_mm = Vec3f::Zero();
    Vec3f pred_mm = Vec3f::Zero();
    Vec3f own_mm = Vec3f::Zero();
    Vec3f out_mm = Vec3f::Zero();  // last output position
    float pred_err_mm = 0.0F;
    float own_err_mm = 0.0F;
    float gate_mm = 0.0F;
    float error_gate_mm = 0.0F;  // the gate from the prediction's error alone (no young reach)
    float innov_ms_mm2 = 0.0F;   // running mean square of 1-frame innovations (gating)
    float tol_scale = 1.0F;
    int since_acquired = 0;  // frames since the last (re)acquisition after a gap
    int run = 0;             // consecutive measured frames (velocity known after 3)
    std::uint32_t source_id = 0;
    int since_meas = 0;  // frames since the last measurement (0 = measured this frame)
    int gap_before = 0;  // missing frames before this frame's measurement
    int point = -1;      // this frame's input point
    PredictionSource src = PredictionSource::kNone;
    bool had_output = false;  // out_mm valid
    // Rigid snapshot: cluster members' positions at this marker's last measured frame.
    std::array<Vec3f, kMaxClusterMembers> snap_mm{};
    std::uint32_t snap_mask = 0;
    // Neighbour snapshot: the constraint neighbours (adj_ order) at the last measured frame.
    std::array<Vec3f, kMaxNeighbors> nsnap_mm{};
    std::uint32_t nsnap_mask = 0;
    // Trusted snapshot: the neighbour snapshot of the last frame the marker was measured while
    // established (not provisional), kept while it is hidden or provisional; the reference of
    // the recent-distance test (constraint_score). A provisional track cannot vouch for itself.
    std::array<Vec3f, kMaxNeighbors> tsnap_mm{};
    Vec3f tsnap_self_mm = Vec3f::Zero();
    std::uint32_t tsnap_mask = 0;
    std::uint64_t tsnap_frame = 0;  // input frame number of the trusted snapshot
    std::uint64_t fit_frame = 0;    // input frame number of the last sight not failing the model
    bool fit_once = false;          // fit_frame is set
    bool unfit = false;             // this frame's point fails the strict model test
    bool last_established = false;  // the last measurement was an established, clean one
    bool clean = false;             // this frame's point fits the model (strict rule)
    bool weak = false;  // identified with no constraint neighbour measured: not a reference yet
    // Evidence that this marker and `swap_partner` exchanged points, summed over the frames
    // both were measured (repair_swaps (c), pairs with few other measured constraints).
    float swap_evidence = 0.0F;
    std::int16_t swap_partner = -1;
    // Consecutive frames this marker's point broke a distance to a measured neighbour
    // (reidentify_region).
    std::uint8_t break_run = 0;
  };
  struct Candidate {
    Vec3f pos_mm = Vec3f::Zero();
    Vec3f vel_mm_per_frame = Vec3f::Zero();
    std::uint32_t source_id = 0;
    int age = 0;
    int span = 0;    // capture frames from its first point to this frame
    int point = -1;  // this frame
    bool alive = false;
  };
  void time_update(int advance) noexcept;
  void own_prediction(Track& t, int advance) noexcept;
  void associate(const std::int16_t* rows, std::size_t nrows, bool use_pred) noexcept;
  void best_prediction(std::size_t m) noexcept;
  bool rigid_prediction(std::size_t m, Vec3f* pos, float* err) const noexcept;
  bool constraint_prediction(std::size_t m, Vec3f* pos, float* err) const noexcept;
  /// The point a constraint neighbour holds this frame as a reference, -1 when none (hidden,
  /// or weak: identified with none of its own neighbours measured).
  [[nodiscard]] int reference_point(std::size_t o) const noexcept {
    return tracks_[o].weak ? -1 : tracks_[o].point;
  }
  /// Marker m's constraints to the reference points of this frame, those with std at most
  /// max_std_mm; returns the largest std taken (0 when none).
  float measured_constraints(std::size_t m, float max_std_mm,
                             dsp::NeighbourList* list) const noexcept;
  bool neighbour_prediction(std::size_t m, Vec3f* pos, float* err) const noexcept;
  void repair_swaps() noexcept;
  void exchange_points(std::size_t a, std::size_t b) noexcept;
  /// Counts a relabel and reports the exchange of a's and b's labels to the lag buffer.
  void report_exchange(std::size_t a, std::size_t b) noexcept;
  void repair_mirrors() noexcept;
  void reidentify_region() noexcept;
  /// candidate: the candidate track that started the search (kMaxPoints: broken distances).
  /// Labels the group again (relabel_group), and, when that left a point the group held
  /// unlabeled, its unanchored chiral part from scratch.
  void relabel_region(const std::uint8_t* open, std::size_t candidate) noexcept;
  /// One search and the decision; fresh: the search seeds the components no anchor reaches.
  /// False when the new labeling left a point the group held unlabeled (nothing applied).
  bool relabel_group(const std::uint8_t* open, std::size_t candidate, bool fresh) noexcept;
  /// part: the components of `open` (through constraints among open markers) that no measured
  /// marker outside it constrains and that hold a whole rigid cluster of kMinChiralMembers or
  /// more; false when there are none.
  bool chiral_part(const std::uint8_t* open, std::uint8_t* part) const noexcept;
  /// Broken distances (|e| > 1) and sum of e^2 over the measured pairs with a marker of
  /// `region`, each pair once, for the labeling point_of[m] (-1 = unlabeled).
  void region_fit(const std::uint8_t* region, const std::int16_t* point_of, int* pairs, int* broken,
                  float* r2) const noexcept;
  [[nodiscard]] std::size_t just_lost_owner(std::size_t m, std::size_t k, const Vec3f& cp,
                                            const std::int16_t* pom) const noexcept;
  float pair_misfit(std::size_t m, const Vec3f& pos, std::size_t skip, int* checked = nullptr,
                    int* broken = nullptr) const noexcept;
  /// recent: a constraint also holds when the distance is within tolerance of the one at the
  /// marker's last sight (nsnap_mm). wide_bad: the broken count when a loose constraint
  /// (tolerance > kTightTolMm) breaks only beyond twice its tolerance.
  float constraint_score(std::size_t m, const Vec3f& pos, int* checked = nullptr,
                         float* mean_r2 = nullptr, bool recent = false, float* wide_bad = nullptr,
                         int* tight_checked = nullptr) const noexcept;
  /// The largest |e| of point pos over m's measured tight distances (tolerance <= kTightTolMm).
  [[nodiscard]] float max_tight_e(std::size_t m, const Vec3f& pos) const noexcept;
  void check_consistency() noexcept;
  /// Whether point p breaks one of m's loose distances by more than kGrossBreakTol
  /// tolerances, to a neighbour whose own point is trustworthy (checked: m's measured count).
  [[nodiscard]] bool breaks_grossly(std::size_t m, std::size_t p, int checked) const noexcept;
  /// A hidden marker sharing a measured constraint neighbour with provisional marker m whose
  /// distances fit point p clearly better than m's; marker_count when none.
  [[nodiscard]] std::size_t better_hidden_owner(std::size_t m, std::size_t p) const noexcept;
  /// A measured marker whose point breaks a distance (or a provisional one with enough
  /// distances measured) takes a free point near its prediction that breaks none (a
  /// reflection that followed it took its place), with `margin` times less misfit, unless its
  /// own point's mean squared residual per distance is below `min_misfit`; true when it did.
  bool take_fitting_free_point(std::size_t m, float margin, float reach_floor_mm = 0.0F,
                               float min_misfit = 0.0F) noexcept;
  void handle_leftovers() noexcept;
  void identify_candidates() noexcept;
  /// Whether m was measured in the previous frame with a known velocity (kKnownVelocityRun
  /// frames in a row) and is not lost. When pass 1 found no point for it, its gate in pass 2
  /// and the candidate rules is kLostReachFactor times wider (best_prediction), and a point
  /// inside that reach continues its track (check_consistency) unless it was born beside it
  /// (ghost_beside).
  [[nodiscard]] bool followed_last_frame(std::size_t m) const noexcept;
  /// Whether point cpt (at cp) fits m's constraints but one: at least min_checked measured,
  /// at most one broken, the tight ones' mean squared residual at most kNearMaxR2, no loose
  /// one broken grossly. The candidate rules for markers the structured search left out.
  [[nodiscard]] bool fits_but_one(std::size_t m, const Vec3f& cp, std::size_t cpt,
                                  int min_checked) const noexcept;
  void note_continued_candidate(std::size_t k) noexcept;
  /// After pass 1: a point a young track reached only by its velocity-unknown reach goes to a
  /// marker measured in the previous frame that lost its point and predicted it nearer.
  void return_reached_points() noexcept;
  /// A marker re-acquired this frame whose point fits a hidden constraint neighbour's
  /// distances (judged without each other) and breaks its own hands the point over.
  void hand_to_hidden_neighbour() noexcept;
  /// Whether marker m was measured while candidate k already had its points: then the
  /// candidate is another point (a ghost beside it), not m reappearing. pending: frames the
  /// candidate's span does not count yet (before handle_leftovers updates it).
  [[nodiscard]] bool coexisted(std::size_t m, std::size_t k, int pending = 0) const noexcept;
  /// predicted: m has a prediction of its own (only mates hidden very briefly count).
  [[nodiscard]] bool far_from_hidden_mates(std::size_t m, const Vec3f& cp, const std::int16_t* pom,
                                           bool predicted = false) const noexcept;
  /// The search gave candidate k (at cp) to m: a hidden marker the search left out that fits
  /// it with far more measured distances, none broken, is the owner instead; else m.
  [[nodiscard]] std::size_t better_evidence_owner(std::size_t m, std::size_t k, const Vec3f& cp,
                                                  const std::int16_t* pom) const noexcept;
  /// Whether hidden marker o, not placed by the search (pom), could be candidate k at cp:
  /// seen before, not seen beside the candidate, and cp within its candidate reach (or it
  /// has no prediction). Shared by ambiguous_take and better_evidence_owner.
  [[nodiscard]] bool could_be_candidate(std::size_t o, std::size_t k, const Vec3f& cp,
                                        const std::int16_t* pom) const noexcept;
  [[nodiscard]] bool ambiguous_take(std::size_t m, std::size_t k, const Vec3f& cp,
                                    const std::int16_t* pom) const noexcept;
  /// Where candidate c's next point is expected (its last point plus its velocity).
  [[nodiscard]] Vec3f candidate_expect(const Candidate& c) const noexcept;
  /// How far point q is from continuing candidate c: the distance to its expected position,
  /// a shared source id counting as four times nearer.
  [[nodiscard]] float continuation_mm(std::size_t q, const Candidate& c) const noexcept;
  /// Which point continues which live candidate (continues_), before association.
  void match_live_candidates() noexcept;
  /// Whether point p, at squared distance d2 from m's prediction, is a ghost seen beside m:
  /// it continues a candidate that coexisted with m, by source id or clearly nearer the
  /// candidate than m's prediction.
  [[nodiscard]] bool ghost_beside(std::size_t m, std::size_t p, float d2) const noexcept;
  void identify_from_scratch() noexcept;
  // The search under way: its points' indices in the current frame (-1 lost) and positions.
  void follow_scratch_points() noexcept;
  void apply_scratch() noexcept;
  [[nodiscard]] std::uint32_t scratch_quantum() const noexcept {
    return config_.scratch_step_work == 0 ? ~std::uint32_t{0} : config_.scratch_step_work;
  }
  // Reports a late identification: marker m is the candidate track that held its points for
  // frames_back earlier frames (the lag labels them back).
  void push_late(std::size_t m, std::size_t candidate, int frames_back) noexcept;
  void assign(std::size_t m, int point, std::uint32_t sid) noexcept;
  void update_tracks() noexcept;
  void write_output(const PointFrame& in, MarkerFrame& out) noexcept;
  [[nodiscard]] int tracked_count() const noexcept;

  MarkerModel model_{};
  EngineConfig config_{};
  dsp::KalmanParams kalman_{};
  dsp::AverageVelocityParams avp_params_{};
  bool configured_ = false;
  float far_ghost_mm_ = 1000.0F;
  float sid_reach_mm_ = 100.0F;  // per frame since the last measurement
  int max_predict_frames_ = 400;
  float innov_alpha_ = 0.05F;    // EWMA weight of the innovation mean square at this rate
  int near_max_gap_frames_ = 1;  // kNearMaxGapS in frames (near-prediction and just-lost rules)
  std::array<FixedVector<Neighbor, kMaxNeighbors>, kMaxMarkers> adj_{};
  std::array<std::int8_t, kMaxMarkers> cluster_of_{};
  std::array<std::int8_t, kMaxMarkers> member_index_{};
  std::array<Track, kMaxMarkers> tracks_{};
  std::array<Candidate, kMaxPoints> cands_{};

  // Per-frame scratch.
  std::size_t npts_ = 0;
  std::array<Vec3f, kMaxPoints> pts_{};
  std::array<std::uint32_t, kMaxPoints> sids_{};
  std::array<std::int16_t, kMaxPoints> owner_{};  // marker index, -1 free
  std::array<PointFate, kMaxPoints> fate_{};
  std::array<std::int16_t, kMaxMarkers + kMaxPoints> uf_{};
  std::array<std::int16_t, kMaxMarkers + kMaxPoints> comp_head_row_{};
  std::array<std::int16_t, kMaxMarkers + kMaxPoints> comp_head_col_{};
  std::array<std::int16_t, kMaxMarkers + kMaxPoints> comp_next_{};
  std::array<std::int16_t, kMaxMarkers> rows_{};
  std::array<std::int16_t, kMaxMarkers> comp_rows_{};
  std::array<std::int16_t, kMaxPoints> comp_cols_{};
  std::array<std::int16_t, kMaxMarkers> row_to_col_{};
  std::array<float, kMaxAssignRows * kMaxAssignCols> dist_{};  // edge costs
  std::array<std::int16_t, kMaxAssignRows * kMaxAssignCols> edge_col_{};
  std::array<std::int32_t, kMaxAssignRows + 1> row_edge_{};
  std::array<std::int16_t, kMaxPoints> col_local_{};
  std::array<float, kMaxAssignRows * kMaxAssignCols> cost_{};
  std::array<std::int16_t, kMaxPoints> free_cols_{};
  int advance_ = 1;
  FixedVector<LabelCorrection, kMaxCorrections> corrections_;
  std::array<std::int16_t, kMaxPoints> point_cand_{};
  // The live candidate a point continues (-1: none), matched before association.
  std::array<std::int16_t, kMaxPoints> continues_{};
  // The candidates alive at the start of the frame (before association).
  std::array<std::int16_t, kMaxPoints> live_cands_{};
  std::size_t nlive_cands_ = 0;
  // Each live candidate's nearest point this frame (by live_cands_ position), -1: none.
  std::array<std::int16_t, kMaxPoints> cand_nearest_{};
  AssignmentSolver solver_;
  ScratchIdentifier scratch_;
  FrameCounters counters_{};
  std::uint64_t frames_ = 0;
  std::uint64_t last_frame_number_ = 0;
  std::uint64_t scratch_runs_ = 0;
  std::uint64_t scratch_frame_ = ~std::uint64_t{0};
  bool scratch_job_ = false;
  std::size_t job_n_ = 0;
  std::uint64_t job_frame_ = 0;  // frame the search under way started on
  std::array<std::int16_t, kMaxPoints> job_point_{};
  std::array<Vec3f, kMaxPoints> job_pos_{};
  std::array<Vec3f, kMaxPoints> job_vel_{};       // mm per frame
  std::array<Vec3f, kMaxPoints> job_prev_pos_{};  // where it was in the previous frame
  bool job_followed_ = false;  // followed at least once: the velocities are known
};

}  // namespace core::engine
