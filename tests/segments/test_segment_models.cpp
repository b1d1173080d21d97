// Tests of the SegmentModel plugins rigid, foot and pivot: lever arms in both directions of
// travel (docs/conventions.md, "The chain"), the foot's COP lever arm (eq 28), the pivot's constant
// contact lever arm, parameter errors, and that the per-step calls do not allocate.
#include <gtest/gtest.h>

#include <cmath>

#include "kinfuse/errors.hpp"
#include "kinfuse_segments/segment_models.hpp"
#include "kinfuse_test/alloc_counter.hpp"

namespace kinfuse::segments {
namespace {

using Given = std::vector<std::pair<std::string, ParamValue>>;

// Validated params from typed values, through the same path as a configuration.
Params make_params(const std::vector<ParamSpec>& specs, const Given& given) {
  RawParams raw;
  for (const auto& [key, value] : given) raw.emplace_back(key, to_raw(value));
  return validate("test", specs, raw);
}

void expect_vec_near(const Vec3& actual, const Vec3& expected, double tol = 1e-12) {
  EXPECT_NEAR(actual.x(), expected.x(), tol);
  EXPECT_NEAR(actual.y(), expected.y(), tol);
  EXPECT_NEAR(actual.z(), expected.z(), tol);
}

// A thigh: IMU -> hip and IMU -> knee in the segment frame.
const Vec3 kHip(0.01, 0.18, 0.02);
const Vec3 kKnee(-0.02, -0.24, 0.01);

RigidSegment make_thigh() {
  return RigidSegment(make_params(RigidSegment::parameters(),
                                  {{"points", Vec3Map{{"r_hip", kHip}, {"r_knee", kKnee}}}}));
}

// A foot: IMU -> ankle (the foot frame's origin) and h = 0.07 m.
const Vec3 kAnkle(0.02, 0.06, 0.0);
constexpr double kImuHeight = 0.07;

FootSegment make_foot(Given extra = {}) {
  Given given{{"points", Vec3Map{{"r_ankle", kAnkle}}}, {"imu_height", kImuHeight}};
  for (auto& e : extra) given.push_back(std::move(e));
  return FootSegment(make_params(FootSegment::parameters(), given));
}

TEST(RigidSegment, ReportsPointsInDeclarationOrderAndQsi) {
  const Quat q_si(Eigen::AngleAxisd(0.3, Vec3::UnitZ()));
  const RigidSegment thigh(
      make_params(RigidSegment::parameters(),
                  {{"q_si", q_si}, {"points", Vec3Map{{"r_hip", kHip}, {"r_knee", kKnee}}}}));
  ASSERT_EQ(thigh.point_count(), 2u);
  EXPECT_EQ(thigh.point_name(0), "r_hip");
  EXPECT_EQ(thigh.point_name(1), "r_knee");
  expect_vec_near(thigh.point(0), kHip);
  expect_vec_near(thigh.point(1), kKnee);
  EXPECT_EQ(thigh.find_point("r_knee"), PointId(1));
  EXPECT_EQ(thigh.find_point("l_knee"), PointId::none());
  EXPECT_NEAR(thigh.imu_to_segment().angularDistance(q_si), 0.0, 1e-12);
  EXPECT_FALSE(thigh.has_contact());
}

TEST(RigidSegment, DefaultQsiIsIdentity) {
  const RigidSegment thigh = make_thigh();
  EXPECT_NEAR(thigh.imu_to_segment().angularDistance(Quat::Identity()), 0.0, 1e-15);
}

TEST(RigidSegment, LeverArmsRunFromEntryToImuAndFromImuToExit) {
  const RigidSegment thigh = make_thigh();
  // Travel knee -> hip (right stance, RL order): r1 = knee -> IMU, r2 = IMU -> hip.
  const LeverArms up = thigh.lever_arms(PointId(1), PointId(0));
  expect_vec_near(up.r1, -kKnee);
  expect_vec_near(up.r2, kHip);
}

TEST(RigidSegment, ReversingDirectionOfTravelSwapsAndNegatesLeverArms) {
  const RigidSegment thigh = make_thigh();
  const LeverArms ab = thigh.lever_arms(PointId(0), PointId(1));
  const LeverArms ba = thigh.lever_arms(PointId(1), PointId(0));
  expect_vec_near(ab.r1, -ba.r2);
  expect_vec_near(ab.r2, -ba.r1);
  // The path entry -> IMU -> exit spans the two points in either direction.
  expect_vec_near(ab.r1 + ab.r2, kKnee - kHip);
  expect_vec_near(ba.r1 + ba.r2, kHip - kKnee);
}

TEST(RigidSegment, WalkEndingAtSegmentHasZeroR2) {
  const RigidSegment thigh = make_thigh();
  const LeverArms end = thigh.lever_arms(PointId(0), PointId::none());
  expect_vec_near(end.r1, -kHip);
  expect_vec_near(end.r2, Vec3::Zero());
}

TEST(RigidSegment, ContactLeverArmIsAUsageError) {
  const RigidSegment thigh = make_thigh();
  EXPECT_THROW(thigh.contact_lever_arm(nullptr), UsageError);
}

TEST(RigidSegment, PointIndexOutOfRangeIsAUsageError) {
  const RigidSegment thigh = make_thigh();
  EXPECT_THROW(thigh.point(2), UsageError);
  EXPECT_THROW(thigh.point_name(5), UsageError);
}

TEST(RigidSegment, MissingPointsIsAParameterErrorNamingPoints) {
  try {
    RigidSegment thigh(make_params(RigidSegment::parameters(), {}));
    FAIL() << "no error";
  } catch (const ParameterError& e) {
    EXPECT_EQ(e.key(), "points");
  }
}

TEST(RigidSegment, EmptyPointsIsAParameterErrorNamingPoints) {
  try {
    RigidSegment thigh(make_params(RigidSegment::parameters(), {{"points", Vec3Map{}}}));
    FAIL() << "no error";
  } catch (const ParameterError& e) {
    EXPECT_EQ(e.key(), "points");
  }
}

TEST(FootSegment, ContactLeverArmRunsFromCopOnSoleToImu) {
  const FootSegment foot = make_foot();
  // IMU in the ankle-centred foot frame: -points[origin].
  expect_vec_near(foot.imu_position(), Vec3(-0.02, -0.06, 0.0));
  InsoleSample insole;
  insole.force = 400.0;
  insole.cop = Vec3(0.10, -0.08, 0.01);  // 10 cm in front of the ankle, 1 cm to the right
  // eq 28: r1 = [p.x - cop.x, h, p.z - cop.z].
  const Vec3 r1 = foot.contact_lever_arm(&insole);
  expect_vec_near(r1, Vec3(-0.12, 0.07, -0.01));
  // The contact point it implies lies on the sole, h below the IMU, at the COP's X and Z.
  const Vec3 contact = foot.imu_position() - r1;
  EXPECT_NEAR(contact.x(), 0.10, 1e-12);
  EXPECT_NEAR(contact.y(), foot.imu_position().y() - kImuHeight, 1e-12);
  EXPECT_NEAR(contact.z(), 0.01, 1e-12);
}

TEST(FootSegment, CopMovingHeelToToeMovesLeverArmBackwards) {
  const FootSegment foot = make_foot();
  InsoleSample heel, toe;
  heel.cop = Vec3(-0.03, 0.0, 0.0);
  toe.cop = Vec3(0.15, 0.0, 0.0);
  const Vec3 d = foot.contact_lever_arm(&toe) - foot.contact_lever_arm(&heel);
  expect_vec_near(d, Vec3(-0.18, 0.0, 0.0));
}

TEST(FootSegment, RootPassUsesContactAsEntryAndLastFootUsesItAsExit) {
  const FootSegment foot = make_foot();
  InsoleSample insole;
  insole.cop = Vec3(0.05, 0.0, -0.01);
  const Vec3 r_contact = foot.contact_lever_arm(&insole);
  // Root: contact -> IMU -> ankle.
  const LeverArms root = foot.lever_arms(PointId::contact(), PointId(0), &insole);
  expect_vec_near(root.r1, r_contact);
  expect_vec_near(root.r2, kAnkle);
  // Last foot of the chain (reverse direction): ankle -> IMU -> contact (eq 28, r_2,7).
  const LeverArms last = foot.lever_arms(PointId(0), PointId::contact(), &insole);
  expect_vec_near(last.r1, -root.r2);
  expect_vec_near(last.r2, -root.r1);
}

TEST(FootSegment, MissingInsoleSampleUsesDefaultCop) {
  const FootSegment foot = make_foot({{"default_cop", Vec3(0.06, 0.0, 0.0)}});
  const Vec3 expected(-0.08, 0.07, 0.0);
  expect_vec_near(foot.contact_lever_arm(nullptr), expected);
  InsoleSample missing;  // all NaN
  expect_vec_near(foot.contact_lever_arm(&missing), expected);
  InsoleSample half;
  half.cop = Vec3(0.1, 0.0, kMissing);
  expect_vec_near(foot.contact_lever_arm(&half), expected);
}

TEST(FootSegment, DefaultCopIsBelowTheAnkle) {
  const FootSegment foot = make_foot();
  expect_vec_near(foot.contact_lever_arm(nullptr), Vec3(-0.02, 0.07, 0.0));
}

TEST(FootSegment, OriginSelectsTheFrameOriginAmongSeveralPoints) {
  const Vec3 toe(0.20, 0.0, 0.0);
  const FootSegment foot(make_params(FootSegment::parameters(),
                                     {{"points", Vec3Map{{"r_toe", toe}, {"r_ankle", kAnkle}}},
                                      {"origin", std::string("r_ankle")},
                                      {"imu_height", kImuHeight}}));
  expect_vec_near(foot.imu_position(), -kAnkle);
}

TEST(FootSegment, OriginNotAmongPointsIsAParameterErrorNamingOrigin) {
  try {
    make_foot({{"origin", std::string("l_ankle")}});
    FAIL() << "no error";
  } catch (const ParameterError& e) {
    EXPECT_EQ(e.key(), "origin");
    EXPECT_NE(std::string(e.what()).find("l_ankle"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("r_ankle"), std::string::npos) << e.what();
  }
}

TEST(FootSegment, EmptyOriginWithSeveralPointsIsAParameterError) {
  try {
    FootSegment foot(
        make_params(FootSegment::parameters(),
                    {{"points", Vec3Map{{"r_toe", Vec3(0.2, 0, 0)}, {"r_ankle", kAnkle}}},
                     {"imu_height", kImuHeight}}));
    FAIL() << "no error";
  } catch (const ParameterError& e) {
    EXPECT_EQ(e.key(), "origin");
  }
}

TEST(FootSegment, ImuHeightIsRequiredAndNonNegative) {
  try {
    make_params(FootSegment::parameters(), {{"points", Vec3Map{{"r_ankle", kAnkle}}}});
    FAIL() << "no error";
  } catch (const ParameterError& e) {
    EXPECT_EQ(e.key(), "imu_height");
  }
  try {
    make_params(FootSegment::parameters(),
                {{"points", Vec3Map{{"r_ankle", kAnkle}}}, {"imu_height", -0.01}});
    FAIL() << "no error";
  } catch (const ParameterError& e) {
    EXPECT_EQ(e.key(), "imu_height");
  }
}

TEST(PivotSegment, ContactLeverArmIsConstantFromPivotToImu) {
  const Vec3 pivot(0.0, 0.15, 0.0);
  const Vec3 joint(0.0, -0.12, 0.0);
  const PivotSegment link(make_params(
      PivotSegment::parameters(),
      {{"points", Vec3Map{{"pivot", pivot}, {"joint1", joint}}}, {"pivot", std::string("pivot")}}));
  EXPECT_TRUE(link.has_contact());
  expect_vec_near(link.contact_lever_arm(nullptr), -pivot);
  InsoleSample insole;
  insole.force = 100.0;
  insole.cop = Vec3(1.0, 2.0, 3.0);
  expect_vec_near(link.contact_lever_arm(&insole), -pivot);
  // As root it behaves like a walk entering through the pivot point.
  const LeverArms root = link.lever_arms(PointId::contact(), PointId(1));
  const LeverArms through = link.lever_arms(PointId(0), PointId(1));
  expect_vec_near(root.r1, through.r1);
  expect_vec_near(root.r2, joint);
}

TEST(PivotSegment, PivotNotAmongPointsIsAParameterErrorNamingPivot) {
  try {
    PivotSegment link(make_params(
        PivotSegment::parameters(),
        {{"points", Vec3Map{{"joint1", Vec3(0, -0.1, 0)}}}, {"pivot", std::string("hinge")}}));
    FAIL() << "no error";
  } catch (const ParameterError& e) {
    EXPECT_EQ(e.key(), "pivot");
    EXPECT_NE(std::string(e.what()).find("hinge"), std::string::npos) << e.what();
  }
}

TEST(SegmentModels, PerStepCallsDoNotAllocate) {
  const RigidSegment thigh = make_thigh();
  const FootSegment foot = make_foot();
  const PivotSegment link(make_params(
      PivotSegment::parameters(),
      {{"points", Vec3Map{{"pivot", Vec3(0, 0.1, 0)}}}, {"pivot", std::string("pivot")}}));
  InsoleSample insole;
  insole.cop = Vec3(0.05, 0.0, 0.0);
  Vec3 sum = Vec3::Zero();
  const long before = kinfuse::testing::allocation_count();
  for (int i = 0; i < 100; ++i) {
    sum += thigh.point(1) + thigh.lever_arms(PointId(0), PointId(1)).r2 +
           foot.contact_lever_arm(&insole) +
           foot.lever_arms(PointId::contact(), PointId(0), &insole).r1 +
           link.contact_lever_arm(nullptr);
  }
  EXPECT_EQ(kinfuse::testing::allocation_count() - before, 0);
  EXPECT_TRUE(sum.allFinite());
}

}  // namespace
}  // namespace kinfuse::segments
