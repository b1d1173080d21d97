// The SDK's inline kinematics (kinfuse/kinematics.hpp): the start-up orientation of eq 13 maps
// the still accelerometer mean onto Earth +Y and the field into the Earth X-Y plane, and its
// rotation matrix has the Earth axes as rows (no transpose: the matrix built is already R_ES).
#include <gtest/gtest.h>

#include <random>

#include "kinfuse/kinematics.hpp"

namespace kinfuse {
namespace {

/// Random unit vectors, reproducible.
Vec3 random_direction(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Vec3(n(rng), n(rng), n(rng)).normalized();
}

TEST(StartupOrientation, MapsTheStillAccelerometerMeanOntoEarthUp) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 50; ++trial) {
    const Vec3 a0 = 9.81 * random_direction(rng);
    const Vec3 b0 = 45.0 * random_direction(rng);
    const Quat q = startup_orientation(a0, b0);
    EXPECT_LT((rotate(q, a0) - Vec3(0.0, a0.norm(), 0.0)).norm(), 1e-12) << "trial " << trial;
    const Vec3 b = rotate(q, b0);
    EXPECT_LT(std::abs(b.z()), 1e-12 * b0.norm()) << "trial " << trial;
    EXPECT_GT(b.x(), 0.0) << "trial " << trial;
  }
}

TEST(StartupOrientation, RecoversAKnownOrientationFromGravityAndField) {
  // A segment at q_true sees gravity and the Earth field rotated into its frame; eq 13 must give
  // back q_true when the Earth field lies in the X-Y plane with X > 0 (the frame eq 13 defines).
  const Quat q_true(Eigen::AngleAxisd(0.9, Vec3(0.3, -0.8, 0.5).normalized()));
  const Vec3 field_earth(22.0, -41.0, 0.0);
  const Vec3 a0 = rotate_inverse(q_true, Vec3(0.0, kGravity, 0.0));
  const Vec3 b0 = rotate_inverse(q_true, field_earth);
  EXPECT_LT(angle_between(startup_orientation(a0, b0), q_true), 1e-12);
}

TEST(StartupOrientation, RotationMatrixHasTheEarthAxesAsRows) {
  // Rows, not columns: row i of R_ES is Earth axis i in segment coordinates. A transposed matrix
  // would map a0 elsewhere than +Y for any tilted segment.
  const Vec3 a0(1.0, 9.0, 3.0);
  const Vec3 b0(30.0, -20.0, 10.0);
  const Mat3 R = startup_orientation(a0, b0).toRotationMatrix();
  const Vec3 y = a0.normalized();
  const Vec3 z = b0.cross(a0).normalized();
  EXPECT_LT((R.row(1).transpose() - y).norm(), 1e-12);
  EXPECT_LT((R.row(2).transpose() - z).norm(), 1e-12);
  EXPECT_LT((R.row(0).transpose() - y.cross(z)).norm(), 1e-12);
  EXPECT_GT((R.col(1) - y).norm(), 0.1);  // the columns are not the Earth axes here
}

TEST(StartupOrientation, GravityOnlyMapsTheStillMeanOntoEarthUp) {
  std::mt19937 rng(4);
  for (int trial = 0; trial < 50; ++trial) {
    const Vec3 a0 = 9.81 * random_direction(rng);
    const Quat q = startup_orientation_gravity_only(a0);
    EXPECT_LT((rotate(q, a0) - Vec3(0.0, a0.norm(), 0.0)).norm(), 1e-12) << "trial " << trial;
  }
}

TEST(CardanZxy, RoundTripsThroughTheRotation) {
  const Vec3 abc(0.4, -0.3, 0.2);
  EXPECT_LT((cardan_zxy(from_cardan_zxy(abc)) - abc).norm(), 1e-12);
}

}  // namespace
}  // namespace kinfuse
