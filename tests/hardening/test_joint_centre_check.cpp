// The joint-centre check (core/include/kinfuse_core/eval/joint_centre_check.hpp) on an exact
// two-segment motion: a proximal segment swinging in three axes about a still point and a distal
// one hinged to it, each with an IMU away from the joint. Clean data leaves no residual after the
// fit; a flipped accelerometer axis of either IMU leaves a large one that the same axis negated
// back removes; lever arms 3 cm from the described ones are fitted away; a time column at 1.2
// times the data's steps gives a dw/dt scale of 1.2.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "kinfuse_core/eval/joint_centre_check.hpp"

namespace kinfuse::core::eval {
namespace {

constexpr double kPi = 3.14159265358979323846;
const Vec3 kGravity(0.0, -9.81, 0.0);  // world Y up
constexpr double kLength = 0.4;        // m, pivot -> joint along the proximal segment's -Y
const Vec3 kImuP(0.03, -0.15, 0.06);   // proximal IMU in its segment frame (from the pivot)
const Vec3 kImuD(0.02, -0.2, 0.05);    // distal IMU in its segment frame (from the joint)

Mat3 proximal(double t) {
  return (Eigen::AngleAxisd(0.6 * std::sin(2 * kPi * 0.9 * t), Vec3::UnitZ()) *
          Eigen::AngleAxisd(0.25 * std::sin(2 * kPi * 0.45 * t + 1.0), Vec3::UnitX()) *
          Eigen::AngleAxisd(0.3 * std::sin(2 * kPi * 0.7 * t + 2.0), Vec3::UnitY()))
      .toRotationMatrix();
}
Mat3 distal(double t) {
  return proximal(t) *
         Eigen::AngleAxisd(-0.5 - 0.5 * std::sin(2 * kPi * 0.9 * t + 0.8), Vec3::UnitZ())
             .toRotationMatrix();
}
Vec3 imu_p(double t) {
  return proximal(t) * kImuP;
}
Vec3 imu_d(double t) {
  return proximal(t) * Vec3(0.0, -kLength, 0.0) + distal(t) * kImuD;
}

/// Angular rate in the body frame and specific force in the IMU (= segment) frame, by central
/// differences of the exact motion (h = 1e-4 s: errors far below the check's resolution).
ImuSample sample(Mat3 (*rot)(double), Vec3 (*pos)(double), double t) {
  constexpr double h = 1e-4;
  const Mat3 r = rot(t);
  const Mat3 rd = (rot(t + h) - rot(t - h)) / (2 * h);
  const Mat3 w = r.transpose() * rd;
  const Vec3 acc = (pos(t + h) - 2 * pos(t) + pos(t - h)) / (h * h);
  ImuSample s;
  s.gyr = Vec3(w(2, 1) - w(1, 2), w(0, 2) - w(2, 0), w(1, 0) - w(0, 1)) / 2.0;
  s.acc = r.transpose() * (acc - kGravity);
  return s;
}

struct Options {
  int flip_imu = -1, flip_axis = 0;
  double time_scale = 1.0;
  Vec3 lever_error = Vec3::Zero();
};

JointCentreCheck check_of(const Options& o) {
  JointCentreCheck::JointIn joint;
  joint.name = "knee";
  joint.proximal_imu = 0;
  joint.distal_imu = 1;
  joint.o_proximal = Vec3(0.0, -kLength, 0.0) - kImuP + o.lever_error;
  joint.o_distal = -kImuD;
  JointCentreCheck check({joint}, 2);
  Frame f;
  f.imus.resize(2);
  for (int k = 0; k < 4000; ++k) {  // 40 s at 100 Hz
    const double t = 0.01 * k;
    f.t = t * o.time_scale;
    f.imus[0] = sample(proximal, imu_p, t);
    f.imus[1] = sample(distal, imu_d, t);
    if (o.flip_imu >= 0) {
      double& v = f.imus[static_cast<std::size_t>(o.flip_imu)].acc[o.flip_axis];
      v = -v;
    }
    check.add(f);
  }
  return check;
}

TEST(JointCentreCheck, ExactMotionLeavesNoResidualAndNoBetterHypothesis) {
  const JointCentreCheck c = check_of({});
  ASSERT_GT(c.blocks(0), JointCentreCheck::kMinBlocks);
  EXPECT_EQ(c.joints_of(0), "knee");
  for (std::size_t imu = 0; imu < 2; ++imu) {
    const double rec = c.cost(imu, 0);
    EXPECT_LT(rec, 1e-3) << imu;
    // An accelerometer axis negated spoils the fit; a gyroscope axis does where the motion turns
    // about it (this one turns least about Y).
    for (int h = 1; h < JointCentreCheck::kHypotheses; ++h)
      EXPECT_GT(c.cost(imu, h), (h <= 3 ? 10.0 : 3.0) * rec + 0.005) << imu << " h" << h;
  }
  EXPECT_NEAR(c.time_scale(0), 1.0, 0.02);
}

TEST(JointCentreCheck, FlippedAccelerometerAxisIsUndoneOnlyByNegatingItBack) {
  for (int imu = 0; imu < 2; ++imu)
    for (int axis : {0, 2}) {
      const JointCentreCheck c = check_of({imu, axis, 1.0, Vec3::Zero()});
      const auto i = static_cast<std::size_t>(imu);
      const double rec = c.cost(i, 0), back = c.cost(i, 1 + axis);
      EXPECT_GT(rec, 20.0 * back) << imu << " " << axis;
      for (int h = 1; h < JointCentreCheck::kHypotheses; ++h)
        if (h != 1 + axis) {
          EXPECT_GT(c.cost(i, h), 5.0 * back) << imu << " " << axis << " h" << h;
        }
    }
}

TEST(JointCentreCheck, LeverArmsOffByThreeCentimetresAreFitted) {
  const JointCentreCheck c = check_of({-1, 0, 1.0, Vec3(0.02, -0.015, 0.015)});
  EXPECT_LT(c.cost(0, 0), 0.01);
  EXPECT_LT(c.cost(1, 0), 0.01);
}

TEST(JointCentreCheck, TimeColumnAtAnotherRateScalesTheAngularAcceleration) {
  for (double scale : {0.8, 1.2}) {
    const JointCentreCheck c = check_of({-1, 0, scale, Vec3::Zero()});
    EXPECT_NEAR(c.time_scale(0), scale, 0.03 * scale) << scale;
  }
  // One joint alone does not make the shared estimate.
  EXPECT_TRUE(std::isnan(check_of({}).time_scale()));
}

}  // namespace
}  // namespace kinfuse::core::eval
