// What makes a shared library a kinfuse plugin library.
//
// A plugin library exports exactly one symbol, the C function `kinfuse_plugin_library_v1`, which
// returns a PluginLibraryInfo: the SDK version the library was compiled against, an ABI tag, and
// one PluginClassInfo per class it provides (name, kind, version, description, parameter
// declaration, factory). Write it with the KINFUSE_PLUGIN_LIBRARY / KINFUSE_PLUGIN_CLASS macros
// below; the build helper `kinfuse_add_plugin()` compiles the library with hidden visibility and
// writes the manifest the host discovers it by, without loading it.
//
// Lifecycle: the host loads the library, checks the version and ABI tag, calls `parameters()` to
// validate the configuration, then `create()` with validated Params. Objects are destroyed
// through their virtual destructor before the library can be released. The registry is constant
// data: the library owns no static object with a destructor.
//
// Invariants of every plugin class, enforced by the conformance checks every kind shares
// (sdk/conformance/src/common.hpp): the manifest, the registry and the object agree on name,
// kind and version, the name is snake_case and the version major.minor.patch
// [manifest_matches_registry_and_factory]; constructing and destroying an object repeatedly
// leaves no live allocation behind [repeated_construction_does_not_leak]; the parameter
// invariants of params.hpp.
//
// Concurrency (every plugin kind): distinct instances of a plugin may run concurrently on
// different threads (`kinfuse compare` runs every variant and recording on its own thread, each
// with its own instances); one instance is used by one thread at a time (the host never calls
// one object from two threads at once). So a plugin keeps all mutable state in the instance and
// none shared across instances: no mutable static or global data, no caches shared between
// objects. Constant tables are fine. Enforced for filters by the conformance check
// `concurrent_instances_match_sequential` (two instances stepped on two threads give exactly the
// results of the same two runs in sequence) and for every kind by the determinism checks.
//
// Version: KINFUSE_SDK_VERSION_MAJOR changes whenever this interface changes incompatibly
// (2026-12: 1.0.0 — scoped FilterFlags, FilterInput::dt NaN by default, PointId; 1.1.0 — the
// optional OrientationCorrectable capability, a second interface, so 1.0 plugins load as they
// are and a 1.1 plugin is refused by a 1.0 host; 1.2.0 — the optional HeadingShiftable
// capability, a third interface, in the same way; 2.0.0 — ParamSpec gains a group and named
// presets, which changes its layout, so 1.x plugins are refused; with it the optional
// FileRecordingDriver and OrientationFollower interfaces and the live datagram codec; 2.1.0 —
// names.hpp, additive; 2.2.0 — the optional Smoothable capability, smoothing.hpp, additive); the
// host refuses a library of another major version, or of a newer minor
// version, with a message naming both versions and the library (VersionMismatchError), before any
// of its code runs.
#pragma once

#include <cstddef>
#include <memory>
#include <string_view>
#include <vector>

#include "kinfuse/export.hpp"
#include "kinfuse/params.hpp"
#include "kinfuse/version.hpp"

namespace kinfuse {

/// The four plugin kinds.
enum class PluginKind {
  kFilter,           ///< one segment's orientation estimator (filter.hpp)
  kSegmentModel,     ///< one segment's geometry and contact (segment_model.hpp)
  kSensorDriver,     ///< a source of IMU and insole samples (sensor_driver.hpp)
  kSwitchingPolicy,  ///< the root chooser (switching_policy.hpp)
};

/// "filter", "segment_model", "sensor_driver", "switching_policy".
KINFUSE_SDK_EXPORT const char* to_string(PluginKind kind);
/// Parses the names above; returns false on anything else.
KINFUSE_SDK_EXPORT bool parse_plugin_kind(std::string_view text, PluginKind* kind);

/// Common base of every plugin object. The host owns it and destroys it before the library that
/// made it is released. Each kind interface (Filter, SegmentModel, SensorDriver,
/// SwitchingPolicy) names its kind as `static constexpr PluginKind kKind`, and kind() returns it.
class KINFUSE_SDK_EXPORT Plugin {
 public:
  virtual ~Plugin();
  /// The kind this object implements.
  virtual PluginKind kind() const = 0;
};

/// The PluginKind of a kind interface type T (Filter, SegmentModel, SensorDriver,
/// SwitchingPolicy): T::kKind.
template <class T>
constexpr PluginKind kind_of() {
  return T::kKind;
}

/// One class a plugin library provides.
struct PluginClassInfo {
  const char* name;                        ///< unique plugin name, e.g. "model_ekf"
  PluginKind kind;                         ///< which interface create() returns
  const char* version;                     ///< the plugin's own version, "1.0.0"
  const char* description;                 ///< one line
  std::vector<ParamSpec> (*parameters)();  ///< the parameter declaration
  Plugin* (*create)(const Params&);        ///< new object from validated params (may throw)
};

/// What `kinfuse_plugin_library_v1()` returns.
struct PluginLibraryInfo {
  int sdk_major;        ///< KINFUSE_SDK_VERSION_MAJOR the library was compiled with
  int sdk_minor;        ///< KINFUSE_SDK_VERSION_MINOR
  int sdk_patch;        ///< KINFUSE_SDK_VERSION_PATCH
  const char* abi_tag;  ///< compiler / standard library / Eigen ABI (kAbiTag)
  std::size_t class_count;
  const PluginClassInfo* classes;
};

/// The exported symbol's name and signature.
inline constexpr const char* kPluginEntrySymbol = "kinfuse_plugin_library_v1";
using PluginEntryFn = const PluginLibraryInfo*();

#define KINFUSE_STRINGIFY_DETAIL(x) #x
#define KINFUSE_STRINGIFY(x) KINFUSE_STRINGIFY_DETAIL(x)

/// The ABI a library was compiled for: the C++ standard library and its dual ABI, and the Eigen
/// version (its fixed-size types cross the interface). Host and plugin must agree exactly.
#if defined(__GLIBCXX__)
#define KINFUSE_ABI_STDLIB "libstdc++-cxx11abi" KINFUSE_STRINGIFY(_GLIBCXX_USE_CXX11_ABI)
#elif defined(_LIBCPP_VERSION)
#define KINFUSE_ABI_STDLIB "libc++"
#else
#define KINFUSE_ABI_STDLIB "unknown-stdlib"
#endif
#define KINFUSE_ABI_TAG \
  KINFUSE_ABI_STDLIB    \
  "/eigen-" KINFUSE_STRINGIFY(EIGEN_WORLD_VERSION) "." KINFUSE_STRINGIFY(EIGEN_MAJOR_VERSION)

/// This translation unit's ABI tag.
inline constexpr const char* kAbiTag = KINFUSE_ABI_TAG;

namespace detail {
template <class T>
Plugin* create_plugin(const Params& params) {
  return new T(params);
}
}  // namespace detail

}  // namespace kinfuse

/// One entry of KINFUSE_PLUGIN_LIBRARY. `Class` must have a constructor from `const Params&`
/// and a static `std::vector<ParamSpec> parameters()`.
#define KINFUSE_PLUGIN_CLASS(Class, name, kind, version, description)            \
  ::kinfuse::PluginClassInfo {                                                   \
    name, ::kinfuse::PluginKind::kind, version, description, &Class::parameters, \
        &::kinfuse::detail::create_plugin<Class>                                 \
  }

/// Defines the library's single exported symbol listing its classes, e.g.
///   KINFUSE_PLUGIN_LIBRARY(
///       KINFUSE_PLUGIN_CLASS(ModelEkf, "model_ekf", kFilter, "1.0.0", "The paper's EKF"));
#define KINFUSE_PLUGIN_LIBRARY(...)                                            \
  extern "C" KINFUSE_PLUGIN_EXPORT const ::kinfuse::PluginLibraryInfo*         \
  kinfuse_plugin_library_v1() {                                                \
    static const ::kinfuse::PluginClassInfo kinfuse_classes[] = {__VA_ARGS__}; \
    static const ::kinfuse::PluginLibraryInfo kinfuse_info{                    \
        KINFUSE_SDK_VERSION_MAJOR,                                             \
        KINFUSE_SDK_VERSION_MINOR,                                             \
        KINFUSE_SDK_VERSION_PATCH,                                             \
        KINFUSE_ABI_TAG,                                                       \
        sizeof(kinfuse_classes) / sizeof(kinfuse_classes[0]),                  \
        kinfuse_classes};                                                      \
    return &kinfuse_info;                                                      \
  }
