// The SDK's interface helpers: PointId (one strong type for a segment's attachment points, its
// contact point and "none"), SegmentModel::lever_arms() / find_point() through it, and the
// PluginKind every kind interface carries.
#include <gtest/gtest.h>

#include <sstream>
#include <type_traits>

#include "kinfuse/filter.hpp"
#include "kinfuse/segment_model.hpp"
#include "kinfuse/sensor_driver.hpp"
#include "kinfuse/switching_policy.hpp"

namespace kinfuse {
namespace {

/// Two points a (IMU -> a) and b, and a contact point below the IMU.
class TwoPoints final : public SegmentModel {
 public:
  Quat imu_to_segment() const override { return Quat::Identity(); }
  std::size_t point_count() const override { return 2; }
  std::string_view point_name(std::size_t i) const override { return i == 0 ? "a" : "b"; }
  Vec3 point(std::size_t i) const override { return i == 0 ? Vec3(0, 0.2, 0) : Vec3(0, -0.3, 0.1); }
  bool has_contact() const override { return true; }
  Vec3 contact_lever_arm(const InsoleSample*) const override { return Vec3(0.0, 0.07, 0.0); }
};

TEST(PointId, KindsAreDistinctAndIndexIsExplicit) {
  static_assert(!std::is_convertible_v<int, PointId>, "no implicit conversion from an index");
  static_assert(!std::is_convertible_v<std::size_t, PointId>);
  EXPECT_TRUE(PointId(3).is_point());
  EXPECT_EQ(PointId(3).index(), 3u);
  EXPECT_TRUE(PointId::contact().is_contact());
  EXPECT_FALSE(PointId::contact().is_point());
  EXPECT_TRUE(PointId::none().is_none());
  EXPECT_FALSE(PointId::none().is_point());
  EXPECT_EQ(PointId(), PointId::none());
  EXPECT_NE(PointId::contact(), PointId::none());
  EXPECT_NE(PointId(0), PointId(1));
  std::ostringstream os;
  os << PointId(2) << ", " << PointId::contact() << ", " << PointId::none();
  EXPECT_EQ(os.str(), "point 2, contact, none");
}

TEST(PointId, FindPointGivesTheIndexOrNone) {
  const TwoPoints m;
  EXPECT_EQ(m.find_point("b"), PointId(1));
  EXPECT_EQ(m.find_point("c"), PointId::none());
}

TEST(PointId, LeverArmsThroughPointsContactAndNone) {
  const TwoPoints m;
  const LeverArms ab = m.lever_arms(PointId(0), PointId(1));
  EXPECT_EQ(ab.r1, Vec3(0, -0.2, 0));    // a -> IMU
  EXPECT_EQ(ab.r2, Vec3(0, -0.3, 0.1));  // IMU -> b
  const LeverArms root = m.lever_arms(PointId::contact(), PointId(0));
  EXPECT_EQ(root.r1, Vec3(0, 0.07, 0));  // contact -> IMU (eq 28)
  EXPECT_EQ(root.r2, Vec3(0, 0.2, 0));
  const LeverArms last = m.lever_arms(PointId(1), PointId::contact());
  EXPECT_EQ(last.r2, Vec3(0, -0.07, 0));  // IMU -> contact
  const LeverArms end = m.lever_arms(PointId(0), PointId::none());
  EXPECT_EQ(end.r2, Vec3::Zero());
  EXPECT_EQ(m.lever_arms(PointId::none(), PointId(1)).r1, Vec3::Zero());
}

TEST(PluginKinds, EachInterfaceCarriesItsKind) {
  static_assert(Filter::kKind == PluginKind::kFilter);
  static_assert(SegmentModel::kKind == PluginKind::kSegmentModel);
  static_assert(SensorDriver::kKind == PluginKind::kSensorDriver);
  static_assert(SwitchingPolicy::kKind == PluginKind::kSwitchingPolicy);
  static_assert(kind_of<Filter>() == PluginKind::kFilter);
  EXPECT_EQ(TwoPoints().kind(), PluginKind::kSegmentModel);
}

}  // namespace
}  // namespace kinfuse
