// The plugin module kinfuse_segments exports a registry listing rigid, foot and pivot whose
// factories build working objects from validated parameters.
#include <dlfcn.h>
#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "kinfuse/plugin.hpp"
#include "kinfuse/segment_model.hpp"
#include "kinfuse_test/module_registry.hpp"

namespace kinfuse {
namespace {

const PluginLibraryInfo* load_registry() {
  return testing::load_registry(KINFUSE_SEGMENTS_MODULE);
}
using testing::find_class;

TEST(SegmentsRegistry, ListsRigidFootPivotAsSegmentModels) {
  const PluginLibraryInfo* info = load_registry();
  ASSERT_NE(info, nullptr) << dlerror();
  EXPECT_EQ(info->sdk_major, KINFUSE_SDK_VERSION_MAJOR);
  EXPECT_STREQ(info->abi_tag, kAbiTag);
  ASSERT_EQ(info->class_count, 3u);
  for (const char* name : {"rigid", "foot", "pivot"}) {
    const PluginClassInfo* c = find_class(*info, name);
    ASSERT_NE(c, nullptr) << name;
    EXPECT_EQ(c->kind, PluginKind::kSegmentModel) << name;
  }
}

TEST(SegmentsRegistry, FootFactoryBuildsAFootFromConfigurationText) {
  const PluginLibraryInfo* info = load_registry();
  ASSERT_NE(info, nullptr) << dlerror();
  const PluginClassInfo* foot = find_class(*info, "foot");
  ASSERT_NE(foot, nullptr);
  RawValue points;
  points.kind = RawValue::Kind::kMap;
  RawValue arm;
  arm.kind = RawValue::Kind::kList;
  for (const char* v : {"0.02", "0.06", "0"}) arm.items.push_back(RawValue::make_scalar(v));
  points.entries.emplace_back("r_ankle", arm);
  const RawParams raw{{"points", points}, {"imu_height", RawValue::make_scalar("0.07")}};
  const Params params = validate("foot of r_foot", foot->parameters(), raw);
  std::unique_ptr<Plugin> object(foot->create(params));
  ASSERT_EQ(object->kind(), PluginKind::kSegmentModel);
  const auto* model = static_cast<const SegmentModel*>(object.get());
  EXPECT_TRUE(model->has_contact());
  const Vec3 r1 = model->contact_lever_arm(nullptr);  // default COP below the ankle
  EXPECT_NEAR(r1.x(), -0.02, 1e-12);
  EXPECT_NEAR(r1.y(), 0.07, 1e-12);
  EXPECT_NEAR(r1.z(), 0.0, 1e-12);
}

}  // namespace
}  // namespace kinfuse
