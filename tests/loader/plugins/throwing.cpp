// Test plugin library whose factories and declarations throw.
#include "fixed_root.hpp"
#include "kinfuse/plugin.hpp"

namespace kft {
namespace {

/// Its constructor throws a kinfuse::DataError.
class ThrowsError : public FixedRoot {
 public:
  explicit ThrowsError(const kinfuse::Params& params) : FixedRoot(params) {
    throw kinfuse::DataError("calibration table kft.cal is missing");
  }
};

/// Its constructor throws something that is not a std::exception.
class ThrowsInt : public FixedRoot {
 public:
  explicit ThrowsInt(const kinfuse::Params& params) : FixedRoot(params) { throw 42; }
};

/// Its parameter declaration throws.
class BadDeclaration : public FixedRoot {
 public:
  using FixedRoot::FixedRoot;
  static std::vector<kinfuse::ParamSpec> parameters() {
    throw std::runtime_error("declaration table corrupt");
  }
};

}  // namespace
}  // namespace kft

KINFUSE_PLUGIN_LIBRARY(KINFUSE_PLUGIN_CLASS(kft::ThrowsError, "kft_throws_error", kSwitchingPolicy,
                                            "1.0.0", "test: factory throws DataError"),
                       KINFUSE_PLUGIN_CLASS(kft::ThrowsInt, "kft_throws_int", kSwitchingPolicy,
                                            "1.0.0", "test: factory throws an int"),
                       KINFUSE_PLUGIN_CLASS(kft::BadDeclaration, "kft_bad_declaration",
                                            kSwitchingPolicy, "1.0.0",
                                            "test: parameters() throws"));
