// A test plugin library compiled for another C++ ABI (-D_GLIBCXX_USE_CXX11_ABI=0, the old
// std::string): its ABI tag differs from the host's. It calls no SDK function that takes a
// std::string, so it links; the host must refuse it before running any of its code.
#include <span>

#include "kinfuse/plugin.hpp"
#include "kinfuse/switching_policy.hpp"

namespace kft {
namespace {

class FirstRoot : public kinfuse::SwitchingPolicy {
 public:
  explicit FirstRoot(const kinfuse::Params&) {}
  static std::vector<kinfuse::ParamSpec> parameters() { return {}; }
  void configure(const std::vector<std::string>&, double) override {}
  kinfuse::RootDecision update(double, std::span<const double>) override { return {}; }
};

}  // namespace
}  // namespace kft

KINFUSE_PLUGIN_LIBRARY(KINFUSE_PLUGIN_CLASS(kft::FirstRoot, "kft_old_abi", kSwitchingPolicy,
                                            "1.0.0", "test: built with the old string ABI"));
