// Distance-constraint correction and rigid cluster fit.
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <string_view>

#include "core/dsp/distance_constraints.hpp"
#include "core/dsp/rigid_fit.hpp"

using core::Status;
using core::Vec3f;
using namespace core::dsp;

namespace {
DistanceConstraint dc(Vec3f p, float mean, float sd) {
  DistanceConstraint c;
  c.neighbour_mm = p;
  c.mean_mm = mean;
  c.std_mm = sd;
  return c;
}
}  // namespace

TEST_CASE("distance correction moves a violating prediction to the expected distance") {
  NeighbourList nb;
  REQUIRE(nb.push_back(dc(Vec3f(10.0F, 0.0F, 0.0F), 100.0F, 1.0F)) == Status::kOk);
  const DistanceCorrectionResult r = correct_distances(Vec3f(160.0F, 0.0F, 0.0F), nb);
  CHECK(r.converged);
  CHECK(r.corrections == 1);
  CHECK(r.iterations == 2);  // one pass that moves, one that confirms
  CHECK(r.pos_mm(0) == Approx(110.0F));
  CHECK(r.pos_mm(1) == 0.0F);
  // Too close is corrected too (and can be switched off).
  const DistanceCorrectionResult c = correct_distances(Vec3f(10.0F, 50.0F, 0.0F), nb);
  CHECK(c.pos_mm(1) == Approx(100.0F));
  DistanceCorrectionParams far_only{};
  far_only.correct_too_close = false;
  CHECK(correct_distances(Vec3f(10.0F, 50.0F, 0.0F), nb, far_only).corrections == 0);
}

TEST_CASE("distance correction leaves satisfied predictions alone") {
  NeighbourList nb;
  REQUIRE(nb.push_back(dc(Vec3f::Zero(), 100.0F, 1.0F)) == Status::kOk);
  REQUIRE(nb.push_back(dc(Vec3f(0.0F, 200.0F, 0.0F), 100.0F, 2.0F)) == Status::kOk);
  const Vec3f p(0.0F, 101.5F, 0.0F);  // 1.5 from the first mean (margin 2), 1.5 from the second
  const DistanceCorrectionResult r = correct_distances(p, nb);
  CHECK(r.converged);
  CHECK(r.iterations == 1);
  CHECK(r.corrections == 0);
  CHECK(r.pos_mm == p);
  CHECK(count_violations(p, nb) == 0);
  CHECK(count_violations(Vec3f(0.0F, 150.0F, 0.0F), nb) == 2);
}

TEST_CASE("distance correction converges with several compatible neighbours") {
  // Three wrist-like neighbours of a marker at the truth; the prediction is 40 mm off.
  const Vec3f truth(30.0F, 40.0F, 10.0F);
  const Vec3f n1(0.0F, 0.0F, 0.0F), n2(60.0F, 0.0F, 0.0F), n3(20.0F, 90.0F, -30.0F);
  NeighbourList nb;
  for (const Vec3f& n : {n1, n2, n3}) {
    REQUIRE(nb.push_back(dc(n, (truth - n).norm(), 0.2F)) == Status::kOk);
  }
  DistanceCorrectionParams prm{};
  prm.max_iterations = 200;
  const DistanceCorrectionResult r =
      correct_distances(truth + Vec3f(25.0F, -20.0F, 25.0F), nb, prm);
  CHECK(r.converged);
  CHECK(r.iterations < 200);
  for (const DistanceConstraint& c : nb) {
    CHECK(std::abs((r.pos_mm - c.neighbour_mm).norm() - c.mean_mm) <= 2.0F * c.std_mm + 1e-3F);
  }
  CHECK(count_violations(r.pos_mm, nb) == 0);
}

TEST_CASE("contradictory constraints stop at the iteration bound and report it") {
  NeighbourList nb;
  REQUIRE(nb.push_back(dc(Vec3f::Zero(), 10.0F, 0.1F)) == Status::kOk);
  REQUIRE(nb.push_back(dc(Vec3f(100.0F, 0.0F, 0.0F), 10.0F, 0.1F)) == Status::kOk);
  DistanceCorrectionParams prm{};
  prm.max_iterations = 7;
  const DistanceCorrectionResult r = correct_distances(Vec3f(50.0F, 1.0F, 0.0F), nb, prm);
  CHECK_FALSE(r.converged);
  CHECK(r.iterations == 7);
  CHECK(r.corrections == 14);
  CHECK(std::isfinite(r.pos_mm.norm()));
  // Degenerate inputs are skipped: neighbour at the prediction, mean 0.
  NeighbourList odd;
  REQUIRE(odd.push_back(dc(Vec3f(1.0F, 1.0F, 1.0F), 10.0F, 0.1F)) == Status::kOk);
  REQUIRE(odd.push_back(dc(Vec3f::Zero(), 0.0F, 0.1F)) == Status::kOk);
  const DistanceCorrectionResult s = correct_distances(Vec3f(1.0F, 1.0F, 1.0F), odd);
  CHECK(s.converged);
  CHECK(s.corrections == 0);
}

TEST_CASE("DistanceStats gives the mean and population std") {
  DistanceStats d;
  CHECK(d.std_mm() == 0.0F);
  for (double v : {2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0}) {
    d.add(v);
  }
  CHECK(d.count() == 8);
  CHECK(d.mean_mm() == Approx(5.0F));
  CHECK(d.std_mm() == Approx(2.0F));
}

namespace {
Eigen::Matrix3f random_rotation(std::uint32_t seed) {
  std::uint32_t st = seed;
  auto u = [&]() {
    st = st * 1664525U + 1013904223U;
    return static_cast<float>(st >> 8) / 16777216.0F - 0.5F;
  };
  Eigen::Quaternionf q(u(), u(), u(), u());
  q.normalize();
  return q.toRotationMatrix();
}

ClusterPoints cluster_layout() {
  ClusterPoints ref;
  const Vec3f pts[] = {{0.0F, 0.0F, 0.0F},
                       {80.0F, 5.0F, 0.0F},
                       {10.0F, 60.0F, 3.0F},
                       {50.0F, 40.0F, 30.0F},
                       {-20.0F, 30.0F, 15.0F}};
  for (const Vec3f& p : pts) {
    (void)ref.push_back(p + Vec3f(200.0F, -100.0F, 900.0F));
  }
  return ref;
}
}  // namespace

TEST_CASE("rigid fit recovers a random rotation and translation exactly") {
  const ClusterPoints ref = cluster_layout();
  for (std::uint32_t seed = 1; seed <= 20; ++seed) {
    const Eigen::Matrix3f R = random_rotation(seed);
    const Vec3f t(static_cast<float>(seed) * 13.0F, -400.0F, 55.0F);
    ClusterPoints obs;
    for (const Vec3f& p : ref) {
      (void)obs.push_back(R * p + t);
    }
    const RigidFitResult f = fit_rigid(ref, obs, 0x1FU);
    REQUIRE(f.status == RigidFitStatus::kOk);
    CHECK(f.used == 5);
    CHECK((f.transform.rotation - R).norm() < 1e-5F);
    CHECK((f.transform.translation_mm - t).norm() < 1e-2F);
    CHECK(f.rms_residual_mm < 1e-3F);
    CHECK_FALSE(f.reflection_fixed);
    // Hide member 2 (and its observed value is garbage): predicted exactly from the other four.
    ClusterPoints hidden = obs;
    hidden[2] = Vec3f(1e6F, 1e6F, 1e6F);
    const std::uint32_t mask = 0x1FU & ~(1U << 2);
    const RigidFitResult g = fit_rigid(ref, hidden, mask);
    REQUIRE(g.status == RigidFitStatus::kOk);
    CHECK(g.used == 4);
    CHECK(predict_hidden(g, ref, mask, hidden) == 1);
    CHECK((hidden[2] - obs[2]).norm() < 1e-3F);
    // Three members, exactly coplanar: the SVD may return a reflection, which must be fixed.
    const RigidFitResult h = fit_rigid(ref, obs, 0x7U);
    REQUIRE(h.status == RigidFitStatus::kOk);
    CHECK((h.transform.rotation - R).norm() < 1e-4F);
  }
}

TEST_CASE("rigid fit of a mirrored cluster returns a proper rotation, flagged") {
  const ClusterPoints ref = cluster_layout();
  ClusterPoints obs;
  for (const Vec3f& p : ref) {
    (void)obs.push_back(Vec3f(-p(0), p(1), p(2)));
  }
  const RigidFitResult f = fit_rigid(ref, obs, 0x1FU);
  REQUIRE(f.status == RigidFitStatus::kOk);
  CHECK(f.reflection_fixed);
  CHECK(f.transform.rotation.determinant() == Approx(1.0F).epsilon(1e-5));
  CHECK((f.transform.rotation * f.transform.rotation.transpose() - Eigen::Matrix3f::Identity())
            .norm() < 1e-5F);
  CHECK(f.rms_residual_mm > 1.0F);  // a mirror image is not a rigid motion
}

TEST_CASE("rigid fit reports too few and collinear members") {
  const ClusterPoints ref = cluster_layout();
  CHECK(fit_rigid(ref, ref, 0x3U).status == RigidFitStatus::kTooFewPoints);
  ClusterPoints line;
  ClusterPoints line_obs;
  for (int i = 0; i < 4; ++i) {
    const float x = static_cast<float>(i) * 30.0F;
    (void)line.push_back(Vec3f(x, 2.0F * x, 0.0F));
    (void)line_obs.push_back(Vec3f(x + 5.0F, 2.0F * x, 1.0F));
  }
  const RigidFitResult f = fit_rigid(line, line_obs, 0xFU);
  CHECK(f.status == RigidFitStatus::kDegenerate);
  CHECK(f.transform.rotation == Eigen::Matrix3f::Identity());
  ClusterPoints hide = line_obs;
  CHECK(predict_hidden(f, line, 0x7U, hide) == 0);
  ClusterPoints shorter = ref;
  (void)shorter.pop_back();
  CHECK(fit_rigid(ref, shorter, 0x7U).status == RigidFitStatus::kTooFewPoints);
  CHECK(std::string_view(to_string(RigidFitStatus::kDegenerate)) == "degenerate");
}

TEST_CASE("rigid fit's collinearity decision equals the eigenvalue test, near the threshold too") {
  // fit_rigid skips the eigen solver when a bound on the middle eigenvalue clears the threshold;
  // the decision must stay the solver's: compare with it on clusters from well spread to exactly
  // collinear, with spreads around min_spread_mm.
  std::uint32_t st = 12345U;
  auto uni = [&]() {
    st = st * 1664525U + 1013904223U;
    return static_cast<float>(st >> 8) / 16777216.0F - 0.5F;
  };
  const float spreads[] = {0.0F, 1e-3F, 0.3F, 0.9F, 0.999F, 1.0F, 1.001F, 1.1F, 2.0F, 20.0F};
  int degenerate = 0;
  int ok = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const float spread = spreads[trial % 10];
    const std::size_t n = 3 + static_cast<std::size_t>(trial % 4);
    Vec3f ref[8];
    Vec3f obs[8];
    const Vec3f dir = Vec3f(uni(), uni(), uni()).normalized();
    const Vec3f side = dir.cross(Vec3f(uni(), uni(), uni())).normalized();
    for (std::size_t i = 0; i < n; ++i) {
      // Along a line, off it by about `spread` (sign alternating so the RMS is near it).
      const float off = (i % 2 == 0 ? 1.0F : -1.0F) * spread * (1.0F + 0.2F * uni());
      ref[i] = Vec3f(100.0F, -40.0F, 900.0F) + 200.0F * uni() * dir + off * side;
      obs[i] = ref[i] + Vec3f(5.0F, 1.0F, -3.0F);
    }
    const std::uint32_t mask = (1U << n) - 1U;
    const RigidFitResult f = fit_rigid(ref, obs, n, mask);
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < n; ++i) {
      c += ref[i].cast<double>();
    }
    c /= static_cast<double>(n);
    Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d a = ref[i].cast<double>() - c;
      s += a * a.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(s, Eigen::EigenvaluesOnly);
    const bool expect_degenerate = !(eig.eigenvalues()(1) / static_cast<double>(n) >= 1.0);
    CHECK((f.status == RigidFitStatus::kDegenerate) == expect_degenerate);
    degenerate += expect_degenerate ? 1 : 0;
    ok += f.status == RigidFitStatus::kOk ? 1 : 0;
  }
  CHECK(degenerate > 50);  // both sides of the threshold were exercised
  CHECK(ok > 50);
}

TEST_CASE("weighted rigid fit: no weights is the plain fit, equal weights the same transform") {
  const ClusterPoints ref = cluster_layout();
  const Eigen::Matrix3f R = random_rotation(7);
  const Vec3f t(40.0F, -12.0F, 300.0F);
  ClusterPoints obs;
  std::uint32_t k = 0;
  for (const Vec3f& p : ref) {
    // A little non-rigid motion, so that the residual is not zero.
    const float d = 0.3F * static_cast<float>(k++ % 3) - 0.3F;
    (void)obs.push_back(R * p + t + Vec3f(d, -d, 0.5F * d));
  }
  const RigidFitResult plain = fit_rigid(ref, obs, 0x1FU);
  const RigidFitResult none =
      fit_rigid_weighted(ref.data(), obs.data(), nullptr, ref.size(), 0x1FU);
  REQUIRE(plain.status == RigidFitStatus::kOk);
  REQUIRE(none.status == RigidFitStatus::kOk);
  CHECK(none.transform.rotation == plain.transform.rotation);  // bit for bit
  CHECK(none.transform.translation_mm == plain.transform.translation_mm);
  CHECK(none.rms_residual_mm == plain.rms_residual_mm);
  const float twos[] = {2.5F, 2.5F, 2.5F, 2.5F, 2.5F};
  const RigidFitResult equal = fit_rigid_weighted(ref.data(), obs.data(), twos, ref.size(), 0x1FU);
  REQUIRE(equal.status == RigidFitStatus::kOk);
  CHECK((equal.transform.rotation - plain.transform.rotation).norm() < 1e-5F);
  CHECK((equal.transform.translation_mm - plain.transform.translation_mm).norm() < 1e-3F);
  CHECK(equal.rms_residual_mm == Approx(plain.rms_residual_mm).epsilon(1e-4));
}

TEST_CASE("weighted rigid fit follows the heavy members and rejects bad weights") {
  const ClusterPoints ref = cluster_layout();
  const Eigen::Matrix3f R = random_rotation(3);
  const Vec3f t(-200.0F, 75.0F, 10.0F);
  ClusterPoints obs;
  for (const Vec3f& p : ref) {
    (void)obs.push_back(R * p + t);
  }
  obs[4] += Vec3f(0.0F, 40.0F, -30.0F);  // one member moved 50 mm off the rigid motion
  const RigidFitResult even = fit_rigid(ref, obs, 0x1FU);
  const float w[] = {1.0F, 1.0F, 1.0F, 1.0F, 1.0e-4F};  // that member barely counts
  const RigidFitResult weighted = fit_rigid_weighted(ref.data(), obs.data(), w, ref.size(), 0x1FU);
  REQUIRE(even.status == RigidFitStatus::kOk);
  REQUIRE(weighted.status == RigidFitStatus::kOk);
  // The even fit spreads the 50 mm over all members; the weighted one keeps the rigid motion.
  CHECK((even.transform.apply(ref[0]) - obs[0]).norm() > 2.0F);
  for (std::size_t i = 0; i < 4; ++i) {
    CHECK((weighted.transform.apply(ref[i]) - obs[i]).norm() < 0.05F);
  }
  // Weighted RMS: the moved member's 50 mm residual counts with its weight only.
  CHECK(weighted.rms_residual_mm < 1.0F);
  CHECK(even.rms_residual_mm > 10.0F);
  CHECK(weighted.max_residual_mm > 45.0F);  // not weighted
  for (const float bad : {0.0F, -1.0F, std::nanf(""), INFINITY}) {
    float wb[] = {1.0F, 1.0F, bad, 1.0F, 1.0F};
    CHECK(fit_rigid_weighted(ref.data(), obs.data(), wb, ref.size(), 0x1FU).status ==
          RigidFitStatus::kTooFewPoints);
    // A hidden member's weight is never read.
    CHECK(fit_rigid_weighted(ref.data(), obs.data(), wb, ref.size(), 0x1BU).status ==
          RigidFitStatus::kOk);
  }
}
