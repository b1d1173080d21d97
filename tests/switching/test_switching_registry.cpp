// The plugin module kinfuse_switching exports a registry listing toe_off, max_load, fixed and
// imu_stance whose factories build working objects from validated parameters.
#include <dlfcn.h>
#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "kinfuse/plugin.hpp"
#include "kinfuse/switching_policy.hpp"
#include "kinfuse_test/module_registry.hpp"

namespace kinfuse {
namespace {

const PluginLibraryInfo* load_registry() {
  return testing::load_registry(KINFUSE_SWITCHING_MODULE);
}
using testing::find_class;

TEST(SwitchingRegistry, ListsToeOffMaxLoadFixedImuStanceAsSwitchingPolicies) {
  const PluginLibraryInfo* info = load_registry();
  ASSERT_NE(info, nullptr) << dlerror();
  EXPECT_EQ(info->sdk_major, KINFUSE_SDK_VERSION_MAJOR);
  EXPECT_STREQ(info->abi_tag, kAbiTag);
  ASSERT_EQ(info->class_count, 4u);
  for (const char* name : {"toe_off", "max_load", "fixed", "imu_stance"}) {
    const PluginClassInfo* c = find_class(*info, name);
    ASSERT_NE(c, nullptr) << name;
    EXPECT_EQ(c->kind, PluginKind::kSwitchingPolicy) << name;
  }
}

TEST(SwitchingRegistry, ToeOffFactoryBuildsAWorkingPolicyFromDefaults) {
  const PluginLibraryInfo* info = load_registry();
  ASSERT_NE(info, nullptr) << dlerror();
  const PluginClassInfo* toe_off = find_class(*info, "toe_off");
  ASSERT_NE(toe_off, nullptr);
  std::unique_ptr<Plugin> object(toe_off->create(defaults("toe_off", toe_off->parameters())));
  ASSERT_EQ(object->kind(), PluginKind::kSwitchingPolicy);
  auto* policy = static_cast<SwitchingPolicy*>(object.get());
  policy->configure({"r_foot", "l_foot"}, 700.0);
  const double standing[] = {300.0, 400.0};
  EXPECT_EQ(policy->update(0.0, standing).root, 1);
  const double right_only[] = {700.0, 0.0};  // left toe-off
  const RootDecision d = policy->update(0.01, right_only);
  EXPECT_EQ(d.root, 0);
  EXPECT_TRUE(d.switched);
}

}  // namespace
}  // namespace kinfuse
