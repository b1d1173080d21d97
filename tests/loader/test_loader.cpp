// The plugin loader on the well-formed test library: discovery without loading, creation of each
// kind, real behaviour of the created objects, lifetime, search paths, manifests.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "kinfuse_core/config.hpp"
#include "kinfuse_core/loader.hpp"

namespace {

namespace fs = std::filesystem;
using kinfuse::PluginKind;
using kinfuse::core::PluginLoader;

const fs::path kRoot = KFT_PLUGIN_ROOT;
const fs::path kGoodDir = kRoot / "good";

kinfuse::StillPeriod still_at_rest() {
  kinfuse::StillPeriod still;
  still.acc = kinfuse::Vec3(0.0, 9.81, 0.0);
  return still;
}

std::string good_library() {
  return (kGoodDir / "libkft_good.so").string();
}

TEST(LoaderDiscovery, ListsEveryClassOfTheManifestSortedByKindThenName) {
  const PluginLoader loader({kGoodDir});
  const auto& plugins = loader.plugins();
  ASSERT_EQ(plugins.size(), 4u);
  EXPECT_EQ(plugins[0].name, "kft_gyro_filter");
  EXPECT_EQ(plugins[0].kind, PluginKind::kFilter);
  EXPECT_EQ(plugins[0].version, "1.2.0");
  EXPECT_EQ(plugins[0].description, "test: integrates the gyroscope only");
  EXPECT_EQ(plugins[0].sdk_version, KINFUSE_SDK_VERSION_STRING);
  EXPECT_EQ(plugins[0].library, fs::path(good_library()));
  EXPECT_EQ(plugins[0].manifest, fs::path(good_library() + ".kinfuse.yaml"));
  EXPECT_EQ(plugins[1].kind, PluginKind::kSegmentModel);
  EXPECT_EQ(plugins[2].kind, PluginKind::kSensorDriver);
  EXPECT_EQ(plugins[3].kind, PluginKind::kSwitchingPolicy);
  EXPECT_EQ(plugins[3].description, "test: always the same root \"quoted\", with a comma");
}

TEST(LoaderDiscovery, MissingSearchDirectoriesAreSkippedAndRepeatsIgnored) {
  const PluginLoader loader({kRoot / "no_such_dir", kGoodDir, kGoodDir / ".." / "good"});
  EXPECT_EQ(loader.plugins().size(), 4u);
  EXPECT_EQ(loader.search_paths().size(), 2u);
}

TEST(LoaderDiscovery, FindUnknownNameListsTheKnownOnes) {
  const PluginLoader loader({kGoodDir});
  try {
    loader.find("kft_nope");
    FAIL() << "no throw";
  } catch (const kinfuse::core::PluginNotFoundError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("'kft_nope'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("kft_gyro_filter"), std::string::npos) << msg;
    EXPECT_NE(msg.find(kGoodDir.string()), std::string::npos) << msg;
  }
}

TEST(LoaderCreate, GyroFilterIntegratesAQuarterTurnAboutZ) {
  PluginLoader loader({kGoodDir});
  const auto filter = loader.create<kinfuse::Filter>("kft_gyro_filter", kinfuse::RawParams{},
                                                     "filter kft_gyro_filter of test");
  kinfuse::StillPeriod still;
  still.acc = kinfuse::Vec3(0.0, 9.81, 0.0);
  filter->initialise(still);
  kinfuse::FilterInput in;
  in.dt = 0.01;
  in.gyr = kinfuse::Vec3(0.0, 0.0, std::numbers::pi / 2.0);  // 90 deg/s about z
  for (int i = 0; i < 100; ++i) filter->step(in);
  const kinfuse::Quat expected(Eigen::AngleAxisd(std::numbers::pi / 2.0, kinfuse::Vec3::UnitZ()));
  EXPECT_NEAR(filter->estimate().q.angularDistance(expected), 0.0, 1e-9);
  EXPECT_NEAR(filter->covariance().trace(), 3.0, 1e-9);
  EXPECT_FALSE(filter->uses_magnetometer());
}

TEST(LoaderCreate, ParametersReachThePlugin) {
  PluginLoader loader({kGoodDir});
  const kinfuse::RawValue yaml =
      kinfuse::core::parse_config_text("gyro_scale: 2\n", "filter_params.yaml");
  const auto filter = loader.create<kinfuse::Filter>(
      "kft_gyro_filter", kinfuse::core::as_params(yaml, "filter_params"), "test");
  filter->initialise(still_at_rest());
  kinfuse::FilterInput in;
  in.dt = 0.01;
  in.gyr = kinfuse::Vec3(std::numbers::pi / 4.0, 0.0, 0.0);  // doubled: 90 deg/s about x
  for (int i = 0; i < 100; ++i) filter->step(in);
  const kinfuse::Quat expected(Eigen::AngleAxisd(std::numbers::pi / 2.0, kinfuse::Vec3::UnitX()));
  EXPECT_NEAR(filter->estimate().q.angularDistance(expected), 0.0, 1e-9);
}

TEST(LoaderCreate, InvalidRawParamsAreAParameterErrorNamingOwnerKeyAndOrigin) {
  PluginLoader loader({kGoodDir});
  const kinfuse::RawValue yaml = kinfuse::core::parse_config_text("gyro_scale: 20\n", "f.yaml");
  try {
    loader.create<kinfuse::Filter>("kft_gyro_filter", yaml.entries, "filter of r_shank");
    FAIL() << "no throw";
  } catch (const kinfuse::ParameterError& e) {
    EXPECT_EQ(e.key(), "gyro_scale");
    const std::string msg = e.what();
    EXPECT_NE(msg.find("filter of r_shank"), std::string::npos) << msg;
    EXPECT_NE(msg.find("f.yaml:1:13"), std::string::npos) << msg;
  }
}

TEST(LoaderCreate, SegmentModelDriverAndPolicyWork) {
  PluginLoader loader({kGoodDir});
  const kinfuse::RawValue yaml = kinfuse::core::parse_config_text(
      "q_si: [0, 0, 0, 1]\npoints: {knee: [0, 0.2, 0], ankle: [0, -0.2, 0.01]}\n", "seg.yaml");
  const auto segment = loader.create<kinfuse::SegmentModel>("kft_point_segment", yaml.entries,
                                                            "segment model of r_shank");
  ASSERT_EQ(segment->point_count(), 2u);
  EXPECT_EQ(segment->point_name(1), "ankle");
  EXPECT_EQ(segment->find_point("knee"), kinfuse::PointId(0));
  const kinfuse::LeverArms arms = segment->lever_arms(kinfuse::PointId(1), kinfuse::PointId(0));
  EXPECT_EQ(arms.r1, kinfuse::Vec3(0.0, 0.2, -0.01));  // ankle -> IMU
  EXPECT_EQ(arms.r2, kinfuse::Vec3(0.0, 0.2, 0.0));    // IMU -> knee
  EXPECT_NEAR(segment->imu_to_segment().z(), 1.0, 1e-12);

  const auto driver = loader.create<kinfuse::SensorDriver>(
      "kft_constant_rate",
      kinfuse::core::parse_config_text("frames: 3\nrate_hz: 50\ngyr: [0, 1, 0]\n", "d.yaml")
          .entries,
      "driver");
  driver->open("");
  kinfuse::Frame frame;
  frame.resize_for(driver->layout());
  int count = 0;
  double last_t = -1.0;
  while (driver->read(frame)) {
    ++count;
    last_t = frame.t;
    EXPECT_EQ(frame.imus[0].gyr, kinfuse::Vec3(0.0, 1.0, 0.0));
  }
  EXPECT_EQ(count, 3);
  EXPECT_DOUBLE_EQ(last_t, 0.04);

  const auto policy = loader.create<kinfuse::SwitchingPolicy>(
      "kft_fixed_root", kinfuse::core::parse_config_text("root: l_foot\n", "s.yaml").entries,
      "switching");
  policy->configure({"r_foot", "l_foot"}, 700.0);
  const double loads[] = {300.0, 400.0};
  const kinfuse::RootDecision d = policy->update(0.0, loads);
  EXPECT_EQ(d.root, 1);
  EXPECT_FALSE(d.no_load);
}

TEST(LoaderCreate, AskingForAnotherKindIsAWrongKindError) {
  PluginLoader loader({kGoodDir});
  try {
    loader.create<kinfuse::Filter>("kft_fixed_root", kinfuse::Params{});
    FAIL() << "no throw";
  } catch (const kinfuse::core::WrongKindError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("'kft_fixed_root'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("is a switching_policy, but a filter is needed"), std::string::npos) << msg;
  }
}

TEST(LoaderLifetime, ObjectsOutliveTheLoaderAndStillWork) {
  std::shared_ptr<kinfuse::Filter> filter;
  {
    PluginLoader loader({kGoodDir});
    filter = loader.create<kinfuse::Filter>("kft_gyro_filter", kinfuse::RawParams{}, "t");
  }
  filter->initialise(still_at_rest());
  kinfuse::FilterInput in;
  in.gyr = kinfuse::Vec3(0.0, 0.5, 0.0);
  in.dt = 0.1;
  filter->step(in);
  EXPECT_NEAR(filter->estimate().q.angularDistance(kinfuse::Quat::Identity()), 0.05, 1e-12);
  filter.reset();
}

TEST(LoaderLifetime, MovedLoaderKeepsWorking) {
  PluginLoader first({kGoodDir});
  PluginLoader second(std::move(first));
  EXPECT_EQ(second.plugins().size(), 4u);
  EXPECT_EQ(second.parameters("kft_gyro_filter").size(), 1u);
}

TEST(LoaderParameters, DeclarationIsReadFromTheLibrary) {
  PluginLoader loader({kGoodDir});
  const auto specs = loader.parameters("kft_constant_rate");
  ASSERT_EQ(specs.size(), 3u);
  EXPECT_EQ(specs[1].name, "rate_hz");
  EXPECT_EQ(specs[1].unit, "Hz");
  EXPECT_EQ(specs[1].min, 1.0);
  EXPECT_EQ(specs[1].max, 10000.0);
}

TEST(LoaderAddLibrary, RegistersTheClassesOfALibraryWithoutManifest) {
  PluginLoader loader({});
  EXPECT_TRUE(loader.plugins().empty());
  const auto added = loader.add_library(good_library());
  ASSERT_EQ(added.size(), 4u);
  EXPECT_TRUE(added[0].manifest.empty());
  EXPECT_EQ(loader.plugins().size(), 4u);
  const auto policy =
      loader.create<kinfuse::SwitchingPolicy>("kft_fixed_root", kinfuse::RawParams{}, "t");
  policy->configure({"a"}, 1.0);
  const double nan_load[] = {std::nan("")};
  EXPECT_TRUE(policy->update(0.0, nan_load).no_load);
  // Adding the library that the manifest already declared is not a duplicate.
  PluginLoader with_manifest({kGoodDir});
  EXPECT_EQ(with_manifest.add_library(good_library()).size(), 4u);
  EXPECT_EQ(with_manifest.plugins().size(), 4u);
}

TEST(LoaderSearchPath, EnvironmentComesFirstThenConfigThenExecutableRelative) {
  ASSERT_EQ(::setenv("KINFUSE_PLUGIN_PATH", "/env/one::/env/two", 1), 0);
  const auto paths = PluginLoader::default_search_paths({"/config/dir"});
  ::unsetenv("KINFUSE_PLUGIN_PATH");
  ASSERT_EQ(paths.size(), 4u);
  EXPECT_EQ(paths[0], fs::path("/env/one"));
  EXPECT_EQ(paths[1], fs::path("/env/two"));
  EXPECT_EQ(paths[2], fs::path("/config/dir"));
  const fs::path exe_dir = fs::canonical("/proc/self/exe").parent_path();
  EXPECT_EQ(paths[3], (exe_dir / ".." / "lib/kinfuse/plugins").lexically_normal());
}

TEST(Manifest, ReadBackEqualsTheLibraryRegistry) {
  const auto from_library = kinfuse::core::manifest_from_library(good_library());
  const auto from_file = kinfuse::core::read_manifest(good_library() + ".kinfuse.yaml");
  EXPECT_EQ(from_file.library, from_library.library);
  EXPECT_EQ(from_file.sdk_version, KINFUSE_SDK_VERSION_STRING);
  EXPECT_EQ(from_file.abi, kinfuse::kAbiTag);
  ASSERT_EQ(from_file.plugins.size(), from_library.plugins.size());
  for (std::size_t i = 0; i < from_file.plugins.size(); ++i) {
    EXPECT_EQ(from_file.plugins[i].name, from_library.plugins[i].name);
    EXPECT_EQ(from_file.plugins[i].kind, from_library.plugins[i].kind);
    EXPECT_EQ(from_file.plugins[i].version, from_library.plugins[i].version);
    EXPECT_EQ(from_file.plugins[i].description, from_library.plugins[i].description);
  }
}

TEST(Manifest, WrittenFormatIsTheDocumentedOne) {
  std::ifstream in(good_library() + ".kinfuse.yaml");
  std::stringstream text;
  text << in.rdbuf();
  const std::string s = text.str();
  EXPECT_NE(s.find("kinfuse_manifest: 1\nlibrary: libkft_good.so\nsdk_version: " +
                   std::string(KINFUSE_SDK_VERSION_STRING) + "\nabi: " + kinfuse::kAbiTag +
                   "\nplugins:\n"),
            std::string::npos)
      << s;
  EXPECT_NE(s.find("  - {name: kft_gyro_filter, kind: filter, version: 1.2.0, description: "
                   "\"test: integrates the gyroscope only\"}\n"),
            std::string::npos)
      << s;
}

TEST(Manifest, WriteToAnotherFolderUsesAnAbsoluteLibraryPathAndLeavesNoTemporary) {
  const fs::path dir = fs::path(KFT_WORK_DIR) / "manifest_elsewhere";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path out = dir / "copy.kinfuse.yaml";
  kinfuse::core::write_manifest(kinfuse::core::manifest_from_library(good_library()), out);
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 1);
  const auto m = kinfuse::core::read_manifest(out);
  EXPECT_EQ(m.library, fs::path(good_library()));
  std::ifstream in(out);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_NE(text.str().find("\nlibrary: " + good_library() + "\n"), std::string::npos)
      << text.str();
  const PluginLoader loader({dir});
  EXPECT_EQ(loader.plugins().size(), 4u);
}

TEST(ManifestTool, WritesTheManifestAndFailsOnANonPlugin) {
  const fs::path dir = fs::path(KFT_WORK_DIR) / "manifest_tool";
  fs::create_directories(dir);
  const fs::path out = dir / "tool.kinfuse.yaml";
  fs::remove(out);
  const std::string ok = std::string(KFT_MANIFEST_TOOL) + " " + good_library() + " " + out.string();
  EXPECT_EQ(std::system(ok.c_str()), 0);
  EXPECT_EQ(kinfuse::core::read_manifest(out).plugins.size(), 4u);
  const fs::path bad_out = dir / "bad.kinfuse.yaml";
  const std::string bad = std::string(KFT_MANIFEST_TOOL) + " " +
                          (kRoot / "missing_symbol" / "libkft_no_registry.so").string() + " " +
                          bad_out.string() + " 2>" + (dir / "stderr.txt").string();
  const int status = std::system(bad.c_str());
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 1) << status;
  EXPECT_FALSE(fs::exists(bad_out));
  std::ifstream err(dir / "stderr.txt");
  std::stringstream text;
  text << err.rdbuf();
  EXPECT_NE(text.str().find("kinfuse_plugin_library_v1"), std::string::npos) << text.str();
  const std::string usage = std::string(KFT_MANIFEST_TOOL) + " only_one_arg 2>/dev/null";
  const int usage_status = std::system(usage.c_str());
  EXPECT_TRUE(WIFEXITED(usage_status) && WEXITSTATUS(usage_status) == 2) << usage_status;
}

}  // namespace
