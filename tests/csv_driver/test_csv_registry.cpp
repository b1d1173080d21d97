// The plugin module kinfuse_csv_driver exports a registry with the `csv` sensor driver, whose
// factory builds a driver that reads a recording.
#include <dlfcn.h>
#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "csv_test_util.hpp"
#include "kinfuse/plugin.hpp"
#include "kinfuse/sensor_driver.hpp"
#include "kinfuse_test/module_registry.hpp"

namespace kinfuse {
namespace {

TEST(CsvDriverRegistry, FactoryBuildsACsvDriverThatReadsARecording) {
  const PluginLibraryInfo* info = testing::load_registry(KINFUSE_CSV_DRIVER_MODULE);
  ASSERT_NE(info, nullptr) << dlerror();
  EXPECT_STREQ(info->abi_tag, kAbiTag);
  ASSERT_EQ(info->class_count, 1u);
  const PluginClassInfo& csv = info->classes[0];
  EXPECT_STREQ(csv.name, "csv");
  EXPECT_EQ(csv.kind, PluginKind::kSensorDriver);

  const csv::testing::TempFile file("t_s,a_gyr_x_rad_s,a_gyr_y_rad_s,a_gyr_z_rad_s\n0,1,2,3\n");
  std::unique_ptr<Plugin> object(csv.create(defaults("csv", csv.parameters())));
  ASSERT_EQ(object->kind(), PluginKind::kSensorDriver);
  auto* driver = static_cast<SensorDriver*>(object.get());
  driver->open(file.path());
  Frame frame;
  frame.resize_for(driver->layout());
  ASSERT_TRUE(driver->read(frame));
  EXPECT_DOUBLE_EQ(frame.imus[0].gyr.z(), 3.0);
  EXPECT_FALSE(driver->read(frame));
}

}  // namespace
}  // namespace kinfuse
