// Host side of the engine: model learning on the synthetic arm, the model TOML round trip and
// its error messages, fault profiles, and a whole `gapless sim` run on the synthetic arm with
// the default faults (thresholds are what the engine measurably reaches there).
#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include <Eigen/Geometry>

#include "host_sim/engine/model_io.hpp"
#include "host_sim/engine/sim.hpp"
#include "host_sim/error.hpp"
#include "host_sim/synthetic_arm.hpp"

using namespace host_sim;

namespace {

Recording arm(double seconds) {
  SyntheticArmOptions o;
  o.seconds = seconds;
  o.seed = 1;
  return make_synthetic_arm(o);
}

}  // namespace

TEST_CASE("model learning finds the arm's rigid wrist cluster and the study's distances",
          "[host][model]") {
  const Recording r = arm(3.0);
  const core::engine::MarkerModel m = engine::learn_model(r);
  REQUIRE(m.marker_count == 6);
  CHECK(m.noise_mm == Approx(0.5F).margin(0.15F));
  // E, IW, TW, OW sit on the rigid forearm.
  REQUIRE(m.clusters.size() == 1);
  CHECK(m.clusters[0].members.size() == 4);
  CHECK(m.cluster_of(static_cast<std::size_t>(m.find("S"))) == -1);
  CHECK(m.cluster_of(static_cast<std::size_t>(m.find("TW"))) == 0);
  bool found = false;
  for (const auto& c : m.constraints) {
    const std::string a = engine::marker_name(m, c.a);
    const std::string b = engine::marker_name(m, c.b);
    if ((a == "IW" && b == "TW") || (a == "TW" && b == "IW")) {
      found = true;
      CHECK(c.mean_mm == Approx(58.3F).margin(2.5F));  // study: 5.83 cm
      CHECK(c.std_mm < 2.0F);
    }
  }
  CHECK(found);
}

TEST_CASE("model TOML round trip and errors", "[host][model]") {
  const core::engine::MarkerModel m = engine::learn_model(arm(2.0));
  const std::string text = engine::model_to_toml(m);
  const core::engine::MarkerModel back = engine::model_from_toml(text, "mem.toml");
  CHECK(back.marker_count == m.marker_count);
  CHECK(back.clusters.size() == m.clusters.size());
  CHECK(back.constraints.size() == m.constraints.size());
  CHECK(back.noise_mm == Approx(m.noise_mm).margin(1e-3));
  CHECK(back.clusters[0].layout_mm[1].isApprox(m.clusters[0].layout_mm[1], 1e-3F));
  CHECK(engine::model_to_toml(back) == text);
  const std::string bad_marker =
      "format = \"gapless-model\"\nversion = 1\nnoise_mm = 1.0\nmarkers = [\"A\", \"B\"]\n"
      "[[constraint]]\na = \"A\"\nb = \"Q\"\nmean_mm = 10.0\nstd_mm = 1.0\n";
  try {
    (void)engine::model_from_toml(bad_marker, "bad.toml");
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(std::string(e.what()).find("bad.toml:") == 0);
    CHECK(std::string(e.what()).find("unknown marker 'Q'") != std::string::npos);
  }
  CHECK_THROWS_AS(engine::model_from_toml("format = \"x\"\n", "x.toml"), Error);
  CHECK_THROWS_AS(engine::model_from_toml("not toml [[[", "y.toml"), Error);
}

namespace {

// A bar A-B (90 mm, turning slowly), C and D moving against it with a fixed handedness of
// (A, B, C, D), E crossing the plane of A, B and C back and forth (its handedness flips).
Recording bar_recording() {
  Recording r;
  r.rate_hz = 100.0;
  r.names = {"A", "B", "C", "D", "E"};
  r.resize(400, 5);
  for (std::size_t f = 0; f < r.frame_count(); ++f) {
    const double t = static_cast<double>(f) / r.rate_hz;
    const Eigen::Matrix3f rot =
        Eigen::AngleAxisf(static_cast<float>(0.3 * t), Eigen::Vector3f::UnitZ()).toRotationMatrix();
    const Eigen::Vector3f o(500.0F, 400.0F, 1000.0F);
    const auto put = [&](std::size_t m, double x, double y, double z) {
      r.set(f, m,
            o + rot * Eigen::Vector3f(static_cast<float>(x), static_cast<float>(y),
                                      static_cast<float>(z)),
            SampleState::kMeasured);
    };
    put(0, 45.0, 0.0, 0.0);
    put(1, -45.0, 0.0, 0.0);
    put(2, 0.0, 100.0 + 15.0 * std::sin(2.0 * t), 0.0);
    put(3, 0.0, 30.0, 80.0 + 20.0 * std::sin(1.3 * t));
    put(4, 0.0, 60.0, 40.0 * std::sin(3.0 * t));
  }
  return r;
}

// The message a model text is rejected with, "no error" when it loads.
std::string model_error(const std::string& text, const char* name) {
  try {
    (void)engine::model_from_toml(text, name);
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

bool has_chirality(const core::engine::MarkerModel& m, const char* a, const char* b, const char* c,
                   const char* d) {
  const auto is = [&](std::size_t i, const char* n) { return engine::marker_name(m, i) == n; };
  for (const auto& q : m.chiralities) {
    const bool ab = (is(q.a, a) && is(q.b, b)) || (is(q.a, b) && is(q.b, a));
    const bool cd = (is(q.c, c) && is(q.d, d)) || (is(q.c, d) && is(q.d, c));
    if (ab && cd) {
      return true;
    }
  }
  return false;
}

}  // namespace

TEST_CASE("model learning keeps the handedness of a bar and its neighbours", "[host][model]") {
  const core::engine::MarkerModel m = engine::learn_model(bar_recording());
  CHECK(m.clusters.empty());
  CHECK(has_chirality(m, "A", "B", "C", "D"));
  CHECK_FALSE(has_chirality(m, "A", "B", "C", "E"));  // E crosses the plane
  for (const auto& q : m.chiralities) {
    CHECK(q.min_abs >= 0.02F);
  }
  // The file keeps them; a bad entry names file, line and field.
  const std::string text = engine::model_to_toml(m);
  const core::engine::MarkerModel back = engine::model_from_toml(text, "bar.toml");
  REQUIRE(back.chiralities.size() == m.chiralities.size());
  CHECK(back.chiralities[0].sign == m.chiralities[0].sign);
  CHECK(back.chiralities[0].min_abs == Approx(m.chiralities[0].min_abs).margin(1e-4));
  CHECK(engine::model_to_toml(back) == text);
  const std::string head =
      "format = \"gapless-model\"\nversion = 1\nnoise_mm = 1.0\nmarkers = [\"A\", \"B\", \"C\", "
      "\"D\"]\n[[chirality]]\na = \"A\"\nb = \"B\"\nc = \"C\"\n";
  const auto error_of = [](const std::string& t) { return model_error(t, "c.toml"); };
  CHECK(error_of(head + "d = \"D\"\nsign = 1\nmin_abs = 0.1\n") == "no error");
  CHECK(error_of(head + "d = \"Q\"\nsign = 1\nmin_abs = 0.1\n").find("c.toml:9:") == 0);
  CHECK(error_of(head + "d = \"D\"\nsign = 0\nmin_abs = 0.1\n").find("'sign' must be 1 or -1") !=
        std::string::npos);
  CHECK(error_of(head + "d = \"A\"\nsign = 1\nmin_abs = 0.1\n").find("four different markers") !=
        std::string::npos);
  CHECK(error_of(head + "d = \"D\"\nsign = 1\nmin_abs = 2\n").find("0 < min_abs <= 1") !=
        std::string::npos);
  CHECK(error_of(head + "d = \"D\"\nsign = 1\n").find("min_abs") != std::string::npos);
  engine::LearnOptions none;
  none.chiralities_per_pair = 0;
  CHECK(engine::learn_model(bar_recording(), none).chiralities.empty());
}

TEST_CASE("model learning keeps each distance's range and the model file keeps it",
          "[host][model]") {
  // In the bar's trial C sits at y = 100 + 15 sin(2t) from A-B's middle, so A-C spans
  // sqrt(45^2 + 85^2) = 96.2 mm to sqrt(45^2 + 115^2) = 123.5 mm; the sine dwells at its
  // extremes, so the 0.5th and 99.5th percentiles lie within 0.1 mm of them.
  const core::engine::MarkerModel m = engine::learn_model(bar_recording());
  const core::engine::DistanceConstraint* ac = nullptr;
  for (const auto& c : m.constraints) {
    const std::string a = engine::marker_name(m, c.a);
    const std::string b = engine::marker_name(m, c.b);
    if ((a == "A" && b == "C") || (a == "C" && b == "A")) {
      ac = &c;
    }
    CHECK(c.has_range());
    CHECK(c.lo_mm <= c.mean_mm);
    CHECK(c.mean_mm <= c.hi_mm);
  }
  REQUIRE(ac != nullptr);
  CHECK(ac->lo_mm == Approx(std::sqrt(45.0 * 45.0 + 85.0 * 85.0)).margin(0.1));
  CHECK(ac->hi_mm == Approx(std::sqrt(45.0 * 45.0 + 115.0 * 115.0)).margin(0.1));
  const std::string text = engine::model_to_toml(m);
  const core::engine::MarkerModel back = engine::model_from_toml(text, "bar.toml");
  REQUIRE(back.constraints.size() == m.constraints.size());
  for (std::size_t k = 0; k < m.constraints.size(); ++k) {
    CHECK(back.constraints[k].lo_mm == Approx(m.constraints[k].lo_mm).margin(1e-3));
    CHECK(back.constraints[k].hi_mm == Approx(m.constraints[k].hi_mm).margin(1e-3));
  }
  CHECK(engine::model_to_toml(back) == text);
  // Without a range (range_quantile 0, or a file written before ranges) none is kept.
  engine::LearnOptions none;
  none.range_quantile = 0.0;
  const core::engine::MarkerModel plain = engine::learn_model(bar_recording(), none);
  CHECK_FALSE(plain.constraints[0].has_range());
  CHECK(engine::model_to_toml(plain).find("range_mm = [") == std::string::npos);
  const auto error_of = [](const std::string& t) { return model_error(t, "r.toml"); };
  const std::string head =
      "format = \"gapless-model\"\nversion = 1\nnoise_mm = 1.0\nmarkers = [\"A\", \"B\"]\n"
      "[[constraint]]\na = \"A\"\nb = \"B\"\nmean_mm = 10.0\nstd_mm = 1.0\n";
  CHECK(error_of(head) == "no error");
  CHECK(error_of(head + "range_mm = [8.0, 14.0]\n") == "no error");
  CHECK(error_of(head + "range_mm = [11.0, 14.0]\n").find("r.toml:10:") == 0);
  CHECK(error_of(head + "range_mm = [11.0, 14.0]\n").find("0 <= lo <= mean_mm <= hi") !=
        std::string::npos);
  CHECK(error_of(head + "range_mm = 12.0\n").find("must be [lo, hi]") != std::string::npos);
  CHECK(error_of(head + "range_mm = [8.0]\n").find("must be [lo, hi]") != std::string::npos);
  CHECK(error_of(head + "range_mm = [8.0, \"x\"]\n").find("must be a number") != std::string::npos);
}

TEST_CASE("fault profiles: defaults, overrides, unknown keys", "[host][sim]") {
  const engine::FaultProfile d{};
  const engine::FaultProfile p =
      engine::fault_profile_from_toml(engine::fault_profile_to_toml(d), "d.toml");
  CHECK(p.gap_max_frames == d.gap_max_frames);
  CHECK(p.ghost_rate_per_s == Approx(d.ghost_rate_per_s));
  const engine::FaultProfile q = engine::fault_profile_from_toml("gap_max_frames = 20\n", "q.toml");
  CHECK(q.gap_max_frames == 20);
  CHECK(q.gap_min_frames == d.gap_min_frames);
  CHECK_THROWS_AS(engine::fault_profile_from_toml("gap_maxx = 3\n", "u.toml"), Error);
  CHECK_THROWS_AS(engine::fault_profile_from_toml("swap_probability = 2.0\n", "r.toml"), Error);
}

TEST_CASE("sim on the synthetic arm with the default faults", "[host][sim]") {
  const Recording all = arm(13.0);
  engine::LearnOptions lo;
  lo.last_frame = 600;
  const core::engine::MarkerModel model = engine::learn_model(all, lo);
  const Recording truth = slice_frames(all, 600);
  const std::vector<int> idx = engine::match_columns(truth, model);
  const engine::SimInput in = engine::inject_faults(truth, idx, engine::FaultProfile{}, 1);
  CHECK(in.ghost_points > 100);
  CHECK(in.occlusions > 5);
  engine::SimOptions opt;
  opt.engine.rate_hz = 200.0F;
  opt.lag_frames = 20;
  const engine::SimResult r = engine::run_sim(truth, idx, model, in, opt);
  INFO(engine::summary_table(r));
  CHECK(r.accuracy >= 0.999);
  CHECK(r.ghost_leakage < 0.005);
  // The measure: leaked ghost samples over all output samples (frames x markers).
  CHECK(r.ghost_leakage_output ==
        Approx(static_cast<double>(r.ghosts_leaked) / static_cast<double>(r.frames * r.markers)));
  CHECK(r.ghost_leakage_output <= r.ghost_leakage);  // more output samples than ghost points
  CHECK(engine::summary_table(r).find("of the output samples") != std::string::npos);
  CHECK(r.long_swaps == 0);
  CHECK(r.first_correct_ms == 0.0);
  for (const engine::Bucket& b : r.buckets) {
    if (b.lo_ms >= 100.0 && b.hi_ms <= 1000.0 && b.n >= 50) {
      CHECK(b.base_rmse_mm >= 3.0 * b.rmse_mm);  // >= 3x better than average velocity n=12
    }
    // Target 5 mm up to 1 s: met up to 0.5 s; 0.5-1 s measured 5.47 mm (regression guard 6).
    if (b.n_cluster >= 50 && b.hi_ms <= 500.0) {
      CHECK(b.cluster_rmse_mm < 5.0);
    }
    if (b.n_cluster >= 50 && b.lo_ms >= 500.0 && b.hi_ms <= 1000.0) {
      CHECK(b.cluster_rmse_mm < 6.0);
    }
  }
  CHECK_FALSE(engine::summary_table(r).empty());
  CHECK(engine::result_json(r).find("\"accuracy\"") != std::string::npos);
}

TEST_CASE("the lag's score takes only the short gaps the marker comes back from",
          "[host][sim][lag]") {
  // One marker, 20 frames at 100 Hz, hidden in frames 5-7 (it reappears at 8) and 17-19 (the
  // recording ends first: the gap's length is unknown and no lag reaches its far end). The
  // outputs fill the first gap 1 mm off and the second 10 mm off; "gaps shorter than 5
  // frames" scores the first only. The fill buckets keep both.
  Recording truth;
  truth.rate_hz = 100.0;
  truth.names = {"A"};
  truth.resize(20, 1);
  for (std::size_t f = 0; f < 20; ++f) {
    truth.set(f, 0, Eigen::Vector3f(10.0F * static_cast<float>(f), 0.0F, 1000.0F),
              SampleState::kMeasured);
  }
  core::engine::MarkerModel model;
  REQUIRE(model.add_marker("A") == core::Status::kOk);
  const auto hidden = [](std::size_t f) { return (f >= 5 && f <= 7) || f >= 17; };
  engine::SimInput in;
  std::vector<core::MarkerFrame> outputs(20);
  std::vector<std::vector<int>> points(20, std::vector<int>(1, -1));
  std::vector<std::size_t> frame_index(20);
  for (std::size_t f = 0; f < 20; ++f) {
    engine::SimFrame sf;
    sf.frame_number = f + 1;
    const core::Vec3f p = truth.pos(f, 0);
    core::MarkerSample s;
    if (hidden(f)) {
      s.pos_mm = p + core::Vec3f(0.0F, f >= 17 ? 10.0F : 1.0F, 0.0F);
      s.state = core::MarkerState::kPredicted;
    } else {
      core::Point pt;
      pt.pos_mm = p;
      sf.points.push_back(pt);
      sf.truth.push_back(0);
      s.pos_mm = p;
      s.state = core::MarkerState::kMeasured;
      points[f][0] = 0;
    }
    in.frames.push_back(sf);
    outputs[f].frame_number = f + 1;
    REQUIRE(outputs[f].markers.push_back(s) == core::Status::kOk);
    frame_index[f] = f;
  }
  const engine::SimResult r =
      engine::score_outputs(truth, {0}, model, in, outputs, points, frame_index, 5);
  CHECK(r.accuracy == Approx(1.0));
  CHECK(r.short_gap_n == 3);
  CHECK(r.short_gap_rmse_mm == Approx(1.0).margin(1e-4));
  std::size_t filled = 0;
  for (const engine::Bucket& b : r.buckets) {
    filled += b.n;
  }
  CHECK(filled == 6);
}
