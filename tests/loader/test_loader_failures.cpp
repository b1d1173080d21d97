// Every way a plugin can fail to load, each from its own folder of test plugins: the error type
// and a message that names the file, symbol, plugin or versions concerned.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>

#include "kinfuse_core/loader.hpp"

namespace {

namespace fs = std::filesystem;
using namespace kinfuse::core;

const fs::path kRoot = KFT_PLUGIN_ROOT;

/// Runs `f`, expects it to throw exactly E (or a subclass) and returns the message.
template <class E, class F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "threw another type: " << typeid(e).name() << ": " << e.what();
    return {};
  }
  ADD_FAILURE() << "nothing thrown";
  return {};
}

#define EXPECT_HAS(text, part) \
  EXPECT_NE((text).find(part), std::string::npos) << "missing '" << (part) << "' in: " << (text)

/// Creates plugin `name` found in folder `folder` as a switching policy with default params.
void create_policy(const std::string& folder, const std::string& name) {
  PluginLoader loader({kRoot / folder});
  loader.create<kinfuse::SwitchingPolicy>(name, kinfuse::RawParams{}, "test");
}

TEST(LoaderFailure, MissingLibraryFileIsALibraryLoadErrorNamingFileAndManifest) {
  PluginLoader loader({kRoot / "missing_library"});
  ASSERT_EQ(loader.plugins().size(), 1u);  // discovery does not open the library
  const std::string msg = message_of<LibraryLoadError>([&] { loader.parameters("kft_absent"); });
  EXPECT_HAS(msg, (kRoot / "missing_library" / "libkft_absent.so").string());
  EXPECT_HAS(msg, "does not exist");
  EXPECT_HAS(msg, "libkft_absent.so.kinfuse.yaml");
}

TEST(LoaderFailure, DlopenFailureIsALibraryLoadErrorWithTheSystemMessage) {
  PluginLoader loader({kRoot / "not_a_library"});
  const std::string msg = message_of<LibraryLoadError>([&] { loader.parameters("kft_garbage"); });
  EXPECT_HAS(msg, (kRoot / "not_a_library" / "libkft_garbage.so").string());
  EXPECT_HAS(msg, "cannot load");
  EXPECT_HAS(msg, "dlerror");
}

TEST(LoaderFailure, LibraryWithoutRegistryIsAMissingSymbolError) {
  PluginLoader loader({kRoot / "missing_symbol"});
  const std::string msg =
      message_of<MissingSymbolError>([&] { loader.parameters("kft_no_registry"); });
  EXPECT_HAS(msg, "libkft_no_registry.so");
  EXPECT_HAS(msg, "'kinfuse_plugin_library_v1'");
  const std::string direct = message_of<MissingSymbolError>(
      [] { manifest_from_library(kRoot / "missing_symbol" / "libkft_no_registry.so"); });
  EXPECT_HAS(direct, "kinfuse_plugin_library_v1");
}

TEST(LoaderFailure, UnparsableManifestIsAManifestErrorWithLineAndColumn) {
  const std::string msg =
      message_of<ManifestError>([] { PluginLoader loader({kRoot / "unparsable"}); });
  // The flow map opened on line 4 is never closed; yaml-cpp gives up at the ':' of line 5
  // ("sdk_version: ..." read as part of the flow map), column 12.
  EXPECT_HAS(msg, (kRoot / "unparsable" / "broken.kinfuse.yaml").string() + ":5:12");
  EXPECT_HAS(msg, "end of map flow not found");
  EXPECT_HAS(msg, "does not parse");
}

TEST(LoaderFailure, ManifestLackingAFieldIsAManifestErrorNamingTheField) {
  const std::string msg =
      message_of<ManifestError>([] { PluginLoader loader({kRoot / "missing_field"}); });
  EXPECT_HAS(msg, (kRoot / "missing_field" / "nolib.kinfuse.yaml").string());
  EXPECT_HAS(msg, "lacks the field 'library'");
}

TEST(LoaderFailure, ManifestWithUnknownKindIsAManifestErrorAtItsPosition) {
  const std::string msg =
      message_of<ManifestError>([] { PluginLoader loader({kRoot / "unknown_kind"}); });
  EXPECT_HAS(msg, (kRoot / "unknown_kind" / "gizmo.kinfuse.yaml").string() + ":6:29");  // 'gizmo'
  EXPECT_HAS(msg, "'gizmo'");
}

TEST(LoaderFailure, ClassListedButNotInLibraryIsAPluginNotFoundError) {
  PluginLoader loader({kRoot / "class_not_in_library"});
  const std::string msg = message_of<PluginNotFoundError>(
      [&] { loader.create<kinfuse::Filter>("kft_ghost", kinfuse::Params{}); });
  EXPECT_HAS(msg, "'kft_ghost'");
  EXPECT_HAS(msg, "ghost.kinfuse.yaml");
  EXPECT_HAS(msg, (kRoot / "good" / "libkft_good.so").string());
  EXPECT_HAS(msg, "kft_gyro_filter");  // what the library does provide
}

TEST(LoaderFailure, DuplicateNamesAreADuplicatePluginErrorNamingBothManifests) {
  const std::string msg =
      message_of<DuplicatePluginError>([] { PluginLoader loader({kRoot / "duplicates"}); });
  EXPECT_HAS(msg, "'kft_same'");
  EXPECT_HAS(msg, "libkft_dup_a.so.kinfuse.yaml");
  EXPECT_HAS(msg, "libkft_dup_b.so.kinfuse.yaml");
}

TEST(LoaderSearchPath, FirstPluginOfANameWinsAndLaterOnesAreReportedOnceAsShadowed) {
  // Like PATH: the earlier directory wins; the later plugin of the same name is not an error.
  // (wrong_kind's manifest declares the good library's kft_fixed_root as a filter.)
  PluginLoader loader({kRoot / "good", kRoot / "wrong_kind"});
  EXPECT_EQ(loader.find("kft_fixed_root").kind, kinfuse::PluginKind::kSwitchingPolicy);
  ASSERT_EQ(loader.shadowed().size(), 1u);
  const std::string& note = loader.shadowed()[0];
  EXPECT_HAS(note, "'kft_fixed_root'");
  EXPECT_HAS(note, "wrong_kind.kinfuse.yaml");      // the hidden one
  EXPECT_HAS(note, "libkft_good.so.kinfuse.yaml");  // the winner
  PluginLoader reversed({kRoot / "wrong_kind", kRoot / "good"});
  EXPECT_EQ(reversed.find("kft_fixed_root").kind, kinfuse::PluginKind::kFilter);
  EXPECT_EQ(reversed.shadowed().size(), 1u);
}

TEST(LoaderSearchPath, TheSameLibraryFoundTwiceIsNoConflictAndNoNote) {
  // An installed plugin also found through KINFUSE_PLUGIN_PATH: two identical manifests.
  const fs::path copy = fs::temp_directory_path() / ("kft_copy_" + std::to_string(::getpid()));
  fs::create_directories(copy);
  const Manifest good = read_manifest(kRoot / "good" / "libkft_good.so.kinfuse.yaml");
  write_manifest(good, copy / "libkft_good.so.kinfuse.yaml");
  PluginLoader loader({kRoot / "good", copy});
  EXPECT_TRUE(loader.shadowed().empty());
  EXPECT_EQ(loader.plugins().size(), good.plugins.size());
  loader.create<kinfuse::SwitchingPolicy>("kft_fixed_root", kinfuse::RawParams{}, "t");
  fs::remove_all(copy);
}

TEST(LoaderFailure, TwoLibrariesGivenDirectlyWithOneNameAreADuplicate) {
  PluginLoader loader({kRoot / "wrong_kind"});
  const std::string added = message_of<DuplicatePluginError>([&] {
    loader.add_library(kRoot / "duplicates" / "libkft_dup_a.so");
    loader.add_library(kRoot / "duplicates" / "libkft_dup_b.so");
  });
  EXPECT_HAS(added, "libkft_dup_a.so");
  EXPECT_HAS(added, "libkft_dup_b.so");
}

TEST(LoaderFailure, APluginOfTheWrongKindOrATypoListsOnlyThatKindWithASuggestion) {
  PluginLoader loader({kRoot / "good"});
  const std::string typo = message_of<PluginNotFoundError>([&] {
    loader.create<kinfuse::Filter>("kft_gyro_filtr", kinfuse::RawParams{}, "filter of seg");
  });
  EXPECT_HAS(typo, "filter of seg: ");
  EXPECT_HAS(typo, "did you mean 'kft_gyro_filter'?");
  EXPECT_HAS(typo, "known filters: kft_gyro_filter");
  EXPECT_EQ(typo.find("kft_fixed_root"), std::string::npos) << typo;  // a policy: not listed
  const std::string far = message_of<PluginNotFoundError>(
      [&] { loader.create<kinfuse::Filter>("zzzzzzzz", kinfuse::RawParams{}, "f"); });
  EXPECT_EQ(far.find("did you mean"), std::string::npos) << far;
}

TEST(LoaderFailure, ManifestKindDisagreeingWithRegistryIsAWrongKindError) {
  PluginLoader loader({kRoot / "wrong_kind"});
  const std::string msg = message_of<WrongKindError>(
      [&] { loader.create<kinfuse::Filter>("kft_fixed_root", kinfuse::Params{}); });
  EXPECT_HAS(msg, "wrong_kind.kinfuse.yaml");
  EXPECT_HAS(msg, "is a filter");
  EXPECT_HAS(msg, "registers it as a switching_policy");
}

TEST(LoaderFailure, ManifestVersionDisagreeingWithRegistryIsAManifestError) {
  PluginLoader loader({kRoot / "stale_version"});
  const std::string msg = message_of<ManifestError>([&] { loader.parameters("kft_fixed_root"); });
  EXPECT_HAS(msg, "version 2.0.0");
  EXPECT_HAS(msg, "registers version 0.3.1");
}

TEST(LoaderFailure, FactoryThrowingAKinfuseErrorIsAFactoryErrorWithItsMessage) {
  const std::string msg =
      message_of<FactoryError>([] { create_policy("throwing", "kft_throws_error"); });
  EXPECT_HAS(msg, "'kft_throws_error'");
  EXPECT_HAS(msg, "libkft_throwing.so");
  EXPECT_HAS(msg, "calibration table kft.cal is missing");
}

TEST(LoaderFailure, FactoryThrowingANonStandardExceptionIsAFactoryError) {
  const std::string msg =
      message_of<FactoryError>([] { create_policy("throwing", "kft_throws_int"); });
  EXPECT_HAS(msg, "'kft_throws_int'");
  EXPECT_HAS(msg, "non-standard exception");
}

TEST(LoaderFailure, ThrowingParameterDeclarationIsAFactoryError) {
  PluginLoader loader({kRoot / "throwing"});
  const std::string msg =
      message_of<FactoryError>([&] { loader.parameters("kft_bad_declaration"); });
  EXPECT_HAS(msg, "declaration table corrupt");
}

TEST(LoaderFailure, OtherSdkMajorVersionIsAVersionMismatchNamingBothVersions) {
  PluginLoader loader({kRoot / "sdk9"});
  ASSERT_EQ(loader.find("kft_sdk9").sdk_version, "9.0.0");  // recorded by kinfuse-manifest
  const std::string msg = message_of<VersionMismatchError>([&] { loader.parameters("kft_sdk9"); });
  EXPECT_HAS(msg, std::string("built against kinfuse SDK 9.0.0; this host has SDK ") +
                      KINFUSE_SDK_VERSION_STRING);
  EXPECT_HAS(msg, (kRoot / "sdk9" / "libkft_sdk9.so").string());
}

TEST(LoaderFailure, PluginBuiltBeforeSdk1IsRefusedNamingBothVersionsAndTheFix) {
  PluginLoader loader({kRoot / "sdk0"});
  const std::string msg = message_of<VersionMismatchError>([&] { loader.parameters("kft_sdk0"); });
  EXPECT_HAS(msg, std::string("built against kinfuse SDK 0.1.0; this host has SDK ") +
                      KINFUSE_SDK_VERSION_STRING);
  EXPECT_HAS(msg, "rebuild it against this SDK");
  EXPECT_HAS(msg, "libkft_sdk0.so");
}

TEST(LoaderFailure, NewerSdkMinorVersionIsAVersionMismatch) {
  const std::string msg =
      message_of<VersionMismatchError>([] { create_policy("sdk_newer", "kft_sdk_newer"); });
  EXPECT_HAS(msg, std::string("built against kinfuse SDK ") + KFT_NEWER_MINOR_VERSION);
}

TEST(LoaderCompatibility, OtherSdkPatchVersionLoads) {
  PluginLoader loader({kRoot / "sdk_patch"});
  EXPECT_NE(loader.find("kft_sdk_patch").sdk_version, KINFUSE_SDK_VERSION_STRING);
  const auto policy =
      loader.create<kinfuse::SwitchingPolicy>("kft_sdk_patch", kinfuse::RawParams{}, "test");
  policy->configure({"r_foot"}, 700.0);
  const double loads[] = {500.0};
  EXPECT_FALSE(policy->update(0.0, loads).no_load);
}

TEST(LoaderFailure, OtherAbiIsAnAbiMismatchNamingBothTags) {
  PluginLoader loader({kRoot / "abi"});
  const std::string msg = message_of<AbiMismatchError>([&] { loader.parameters("kft_old_abi"); });
  EXPECT_HAS(msg, "'libstdc++-cxx11abi0/");
  EXPECT_HAS(msg, std::string("'") + kinfuse::kAbiTag + "'");
  EXPECT_HAS(msg, "libkft_abi.so");
}

TEST(LoaderFailure, AllLoaderErrorsAreKinfuseErrors) {
  EXPECT_THROW(create_policy("throwing", "kft_throws_int"), kinfuse::Error);
  EXPECT_THROW(create_policy("sdk9", "kft_sdk9"), LoaderError);
}

}  // namespace
