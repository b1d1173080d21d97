// Fuzz target: a recording description applied onto the shipped 7-segment topology.
#include "fuzz_common.hpp"
#include "kinfuse/errors.hpp"
#include "kinfuse_core/config.hpp"
#include "kinfuse_core/topology.hpp"

namespace {
const kinfuse::core::Topology& base() {
  static const kinfuse::core::Topology t =
      kinfuse::core::load_topology(kinfuse::fuzz::configs_dir() / "lower_body_7.yaml");
  return t;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  kinfuse::core::Topology t = base();
  try {
    kinfuse::core::apply_description(
        t, kinfuse::core::parse_config_text(kinfuse::fuzz::as_text(data, size),
                                            "fuzz_description.yaml"));
    kinfuse::core::check_topology(t);
  } catch (const kinfuse::Error&) {
  }
  return 0;
}
