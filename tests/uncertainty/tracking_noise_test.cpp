#include "uncertainty/tracking_noise.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <stdexcept>
#include <string>

#include "geometry/pose.hpp"

namespace needlebench::uncertainty {
namespace {

using geometry::Mat3;
using geometry::Pose;
using geometry::Vec3;

constexpr int kObservations = 10000;
constexpr double kPi = 3.14159265358979323846;

Pose trueNeedle() {
  return geometry::makePose(Vec3(0.01, 0.04, 0.12),
                            geometry::rotationAboutAxis(Vec3(-0.2, 0.9, 0.4), 2.1));
}

// An oblique endoscope, so the depth axis is not a world axis.
Pose camera() {
  return geometry::makePose(Vec3(0.0, -0.1, 0.25),
                            geometry::rotationAboutAxis(Vec3(1.0, 0.3, -0.2), 0.8));
}

Vec3 depthAxis() { return -camera().linear().col(2); }

// Relative 4-sigma band of a sample standard deviation: sd(s)/sigma ~ 1/sqrt(2(n-1)).
double stdTolerance(int n) { return 4.0 / std::sqrt(2.0 * (n - 1)); }

struct Moments {
  double sum = 0.0;
  double sum_sq = 0.0;
  int n = 0;
  void add(double x) {
    sum += x;
    sum_sq += x * x;
    ++n;
  }
  double mean() const { return sum / n; }
  double sd() const { return std::sqrt((sum_sq - sum * sum / n) / (n - 1)); }
};

// Position error in camera coordinates (depth, lateral x, lateral y) and the noise rotation.
struct ErrorSample {
  double depth;
  double lateral_x;
  double lateral_y;
  Mat3 rotation;
};

ErrorSample observe(const TrackingNoiseSpec& spec, util::Rng& rng) {
  const Pose truth = trueNeedle();
  const Pose seen = addTrackingNoise(truth, camera(), spec, rng);
  const Vec3 e = seen.translation() - truth.translation();
  const Mat3 c = camera().linear();
  return {e.dot(depthAxis()), e.dot(c.col(0)), e.dot(c.col(1)),
          seen.linear() * truth.linear().transpose()};
}

void expectRejected(const TrackingNoiseSpec& spec, const std::string& field) {
  try {
    spec.validate();
    ADD_FAILURE() << "accepted a bad " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(TrackingNoise, NoiselessReturnsTruthAndDrawsNothing) {
  util::Rng rng(42);
  const util::Rng before = rng;
  const Pose seen = addTrackingNoise(trueNeedle(), camera(), TrackingNoiseSpec{}, rng);
  EXPECT_EQ(seen.matrix(), trueNeedle().matrix());
  EXPECT_EQ(rng, before);
}

TEST(TrackingNoise, DepthNoiseLiesAlongCameraDepthAxis) {
  TrackingNoiseSpec spec;
  spec.sigma_depth = 0.002;
  util::Rng rng(1001);
  Moments depth;
  double max_lateral = 0.0;
  for (int i = 0; i < kObservations; ++i) {
    const ErrorSample s = observe(spec, rng);
    depth.add(s.depth);
    max_lateral = std::max({max_lateral, std::abs(s.lateral_x), std::abs(s.lateral_y)});
    EXPECT_EQ(s.rotation, trueNeedle().linear() * trueNeedle().linear().transpose());
  }
  EXPECT_NEAR(depth.sd() / spec.sigma_depth, 1.0, stdTolerance(kObservations));
  EXPECT_NEAR(depth.mean(), 0.0, 4.0 * spec.sigma_depth / std::sqrt(kObservations));
  EXPECT_LT(max_lateral, 1e-15);
  std::cout << "[ measured ] depth sd/sigma = " << depth.sd() / spec.sigma_depth
            << ", mean = " << depth.mean() << " m, max |lateral| = " << max_lateral << " m\n";
}

TEST(TrackingNoise, DepthNoiseIsAlongCameraLocalZ) {
  // MuJoCo cameras look along local -z: in camera coordinates depth noise moves only z.
  TrackingNoiseSpec spec;
  spec.sigma_depth = 0.001;
  util::Rng rng(3);
  const Pose camera_T_world = camera().inverse();
  const Vec3 truth = camera_T_world * trueNeedle().translation();
  for (int i = 0; i < 100; ++i) {
    const Vec3 seen =
        camera_T_world * addTrackingNoise(trueNeedle(), camera(), spec, rng).translation();
    EXPECT_NEAR(seen.x(), truth.x(), 1e-15);
    EXPECT_NEAR(seen.y(), truth.y(), 1e-15);
    EXPECT_GT(std::abs(seen.z() - truth.z()), 0.0);
  }
}

TEST(TrackingNoise, LateralNoiseOnBothImageAxes) {
  TrackingNoiseSpec spec;
  spec.sigma_lateral = 0.0005;
  util::Rng rng(2002);
  Moments x;
  Moments y;
  double sum_xy = 0.0;
  double max_depth = 0.0;
  for (int i = 0; i < kObservations; ++i) {
    const ErrorSample s = observe(spec, rng);
    x.add(s.lateral_x);
    y.add(s.lateral_y);
    sum_xy += s.lateral_x * s.lateral_y;
    max_depth = std::max(max_depth, std::abs(s.depth));
  }
  EXPECT_NEAR(x.sd() / spec.sigma_lateral, 1.0, stdTolerance(kObservations));
  EXPECT_NEAR(y.sd() / spec.sigma_lateral, 1.0, stdTolerance(kObservations));
  const double correlation = (sum_xy / kObservations - x.mean() * y.mean()) / (x.sd() * y.sd());
  EXPECT_NEAR(correlation, 0.0, 4.0 / std::sqrt(kObservations));
  EXPECT_LT(max_depth, 1e-15);
  std::cout << "[ measured ] lateral sd/sigma x = " << x.sd() / spec.sigma_lateral
            << ", y = " << y.sd() / spec.sigma_lateral << ", corr = " << correlation
            << ", max |depth| = " << max_depth << " m\n";
}

TEST(TrackingNoise, RotationNoiseHasGaussianAngleAboutIsotropicAxis) {
  TrackingNoiseSpec spec;
  spec.sigma_rotation = 0.03;
  util::Rng rng(3003);
  double sum_angle_sq = 0.0;
  double sum_angle = 0.0;
  Mat3 axis_second_moment = Mat3::Zero();
  for (int i = 0; i < kObservations; ++i) {
    const Pose truth = trueNeedle();
    const Pose seen = addTrackingNoise(truth, camera(), spec, rng);
    EXPECT_EQ(seen.translation(), truth.translation());
    const Mat3 noise = seen.linear() * truth.linear().transpose();
    const double angle = geometry::rotationAngle(noise);
    sum_angle_sq += angle * angle;
    sum_angle += angle;
    const Vec3 axis = Eigen::AngleAxisd(noise).axis();
    axis_second_moment += axis * axis.transpose();
  }
  const double sigma2 = spec.sigma_rotation * spec.sigma_rotation;
  // angle^2 = sigma^2 chi^2_1: mean sigma^2, sd sqrt(2) sigma^2.
  const double mean_sq = sum_angle_sq / kObservations;
  EXPECT_NEAR(mean_sq / sigma2, 1.0, 4.0 * std::sqrt(2.0 / kObservations));
  // |angle| is half-normal: mean sigma sqrt(2/pi), sd sigma sqrt(1 - 2/pi).
  const double mean_abs = sum_angle / kObservations;
  EXPECT_NEAR(mean_abs, spec.sigma_rotation * std::sqrt(2.0 / kPi),
              4.0 * spec.sigma_rotation * std::sqrt((1.0 - 2.0 / kPi) / kObservations));
  // Uniform unit axis: E[a a^T] = I/3; sd of a diagonal entry sqrt(4/45/n), off-diagonal
  // sqrt(1/15/n).
  axis_second_moment /= kObservations;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      const double expected = r == c ? 1.0 / 3.0 : 0.0;
      const double sd = std::sqrt((r == c ? 4.0 / 45.0 : 1.0 / 15.0) / kObservations);
      EXPECT_NEAR(axis_second_moment(r, c), expected, 4.0 * sd) << r << "," << c;
    }
  }
  std::cout << "[ measured ] E[angle^2]/sigma^2 = " << mean_sq / sigma2
            << ", E|angle|/(sigma sqrt(2/pi)) = "
            << mean_abs / (spec.sigma_rotation * std::sqrt(2.0 / kPi)) << "\n"
            << "[ measured ] E[a a^T] = \n"
            << axis_second_moment << "\n";
}

TEST(TrackingNoise, AllComponentsTogether) {
  // Table III's 3 mm row: the other components held at 0.001 rad and 0.1 mm.
  TrackingNoiseSpec spec;
  spec.sigma_rotation = 0.001;
  spec.sigma_depth = 0.003;
  spec.sigma_lateral = 0.0001;
  util::Rng rng(4004);
  Moments depth;
  Moments x;
  Moments y;
  double sum_angle_sq = 0.0;
  for (int i = 0; i < kObservations; ++i) {
    const ErrorSample s = observe(spec, rng);
    depth.add(s.depth);
    x.add(s.lateral_x);
    y.add(s.lateral_y);
    const double angle = geometry::rotationAngle(s.rotation);
    sum_angle_sq += angle * angle;
  }
  const double tol = stdTolerance(kObservations);
  EXPECT_NEAR(depth.sd() / spec.sigma_depth, 1.0, tol);
  EXPECT_NEAR(x.sd() / spec.sigma_lateral, 1.0, tol);
  EXPECT_NEAR(y.sd() / spec.sigma_lateral, 1.0, tol);
  const double mean_sq_ratio = sum_angle_sq / kObservations / std::pow(spec.sigma_rotation, 2);
  EXPECT_NEAR(mean_sq_ratio, 1.0, 4.0 * std::sqrt(2.0 / kObservations));
  std::cout << "[ measured ] sd/sigma depth = " << depth.sd() / spec.sigma_depth
            << ", x = " << x.sd() / spec.sigma_lateral << ", y = " << y.sd() / spec.sigma_lateral
            << ", E[angle^2]/sigma^2 = " << mean_sq_ratio << "\n";
}

TEST(TrackingNoise, SameSeedSameObservations) {
  TrackingNoiseSpec spec;
  spec.sigma_rotation = 0.01;
  spec.sigma_depth = 0.001;
  spec.sigma_lateral = 0.0002;
  util::Rng a(77);
  util::Rng b(77);
  for (int i = 0; i < 1000; ++i) {
    EXPECT_EQ(addTrackingNoise(trueNeedle(), camera(), spec, a).matrix(),
              addTrackingNoise(trueNeedle(), camera(), spec, b).matrix());
  }
  EXPECT_EQ(a, b);
}

TEST(TrackingNoise, NoiseScalesLinearlyWithSigmaFromSameState) {
  // Fixed draw pattern: one component's sigma does not shift another's draws, and the same
  // state gives noise proportional to sigma (common random numbers across conditions).
  TrackingNoiseSpec small;
  small.sigma_rotation = 0.01;
  small.sigma_depth = 0.001;
  TrackingNoiseSpec large;
  large.sigma_rotation = 0.03;
  large.sigma_depth = 0.003;
  large.sigma_lateral = 0.0005;
  TrackingNoiseSpec depth_only;
  depth_only.sigma_depth = 0.001;
  util::Rng a(909);
  util::Rng b(909);
  util::Rng c(909);
  for (int i = 0; i < 1000; ++i) {
    const ErrorSample s = observe(small, a);
    const ErrorSample l = observe(large, b);
    const ErrorSample d = observe(depth_only, c);
    EXPECT_NEAR(l.depth, 3.0 * s.depth, 1e-15);
    EXPECT_NEAR(d.depth, s.depth, 1e-15);
    EXPECT_NEAR(geometry::rotationAngle(l.rotation), 3.0 * geometry::rotationAngle(s.rotation),
                1e-12);
  }
  EXPECT_EQ(a, b);
  EXPECT_EQ(a, c);
}

TEST(TrackingNoise, ValidateRejectsBadSpecs) {
  EXPECT_NO_THROW(TrackingNoiseSpec{}.validate());
  TrackingNoiseSpec s;
  s.sigma_rotation = -0.01;
  expectRejected(s, "sigma_rotation");
  s = TrackingNoiseSpec{};
  s.sigma_depth = std::nan("");
  expectRejected(s, "sigma_depth");
  s = TrackingNoiseSpec{};
  s.sigma_lateral = std::numeric_limits<double>::infinity();
  expectRejected(s, "sigma_lateral");
  util::Rng rng(1);
  EXPECT_THROW(addTrackingNoise(trueNeedle(), camera(), s, rng), std::invalid_argument);
}

}  // namespace
}  // namespace needlebench::uncertainty
