#include "host_sim/synthetic_arm.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <random>

namespace host_sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Segment-local marker positions (mm). Upper arm: origin at the shoulder marker, the humerus
// axis along -z to the elbow 300 mm below; UA sits where it is 144.0 mm from S and 222.3 mm
// from E. Forearm: origin at the elbow marker, axis along -z; wrist triangle around z = -230 (TW at
// -229.2 so that E-TW is 232.6).
struct Layout {
  Eigen::Vector3d s{0.0, 0.0, 0.0};
  Eigen::Vector3d ua{101.4, 0.0, -102.2};
  Eigen::Vector3d e_upper{0.0, 0.0, -300.0};
  Eigen::Vector3d iw{-43.4, 0.0, -239.1};
  Eigen::Vector3d tw{-0.5, 39.5, -229.2};
  Eigen::Vector3d ow{43.4, 0.0, -221.7};
};

}  // namespace

Recording make_synthetic_arm(const SyntheticArmOptions& o) {
  Recording r;
  r.format = "synthetic";
  r.vendor = "gapless synthetic arm";
  r.rate_hz = o.rate_hz;
  r.first_frame = 1;
  r.names = {"S", "UA", "E", "IW", "TW", "OW"};
  const auto frames = static_cast<std::size_t>(std::llround(o.seconds * o.rate_hz));
  r.resize(frames, r.names.size());

  const Layout L;
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> noise(0.0, o.noise_mm);
  for (std::size_t f = 0; f < frames; ++f) {
    const double t = static_cast<double>(f) / o.rate_hz;
    // Trunk drifts slowly; shoulder flexion swings at 0.5 Hz, abduction at 0.3 Hz; elbow bends.
    const Eigen::Vector3d shoulder(1000.0 + 150.0 * std::sin(2 * kPi * 0.1 * t),
                                   200.0 * std::sin(2 * kPi * 0.07 * t), 1400.0);
    const double flex = 0.9 * std::sin(2 * kPi * 0.5 * t);
    const double abd = 0.4 + 0.3 * std::sin(2 * kPi * 0.3 * t + 0.5);
    const double elbow = 0.8 + 0.7 * std::sin(2 * kPi * 0.7 * t + 1.0);
    const double pron = 0.6 * std::sin(2 * kPi * 0.4 * t);
    const Eigen::Matrix3d r_upper = (Eigen::AngleAxisd(flex, Eigen::Vector3d::UnitY()) *
                                     Eigen::AngleAxisd(abd, Eigen::Vector3d::UnitX()))
                                        .toRotationMatrix();
    const Eigen::Matrix3d r_fore = r_upper * (Eigen::AngleAxisd(elbow, Eigen::Vector3d::UnitY()) *
                                              Eigen::AngleAxisd(pron, Eigen::Vector3d::UnitZ()))
                                                 .toRotationMatrix();
    const Eigen::Vector3d elbow_pos = shoulder + r_upper * L.e_upper;
    const Eigen::Vector3d p[6] = {shoulder,
                                  shoulder + r_upper * L.ua,
                                  elbow_pos,
                                  elbow_pos + r_fore * L.iw,
                                  elbow_pos + r_fore * L.tw,
                                  elbow_pos + r_fore * L.ow};
    for (std::size_t m = 0; m < 6; ++m) {
      // One draw per statement: the order in which function arguments are evaluated is
      // unspecified (GCC goes right to left on x86-64, left to right on aarch64), and the arm
      // must be the same recording on the host and on the box. z, y, x is the order the host
      // always used, so the host's recording is unchanged.
      const double nz = noise(rng);
      const double ny = noise(rng);
      const double nx = noise(rng);
      const Eigen::Vector3d n(nx, ny, nz);
      r.set(f, m, (p[m] + n).cast<float>(), SampleState::kMeasured, 0.5F);
    }
  }
  return r;
}

}  // namespace host_sim
