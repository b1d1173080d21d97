// Fuzz target: a topology file (YAML -> RawValue -> Topology -> check_topology).
#include "fuzz_common.hpp"
#include "kinfuse/errors.hpp"
#include "kinfuse_core/config.hpp"
#include "kinfuse_core/topology.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const kinfuse::RawValue raw =
        kinfuse::core::parse_config_text(kinfuse::fuzz::as_text(data, size), "fuzz.yaml");
    kinfuse::core::Topology t = kinfuse::core::parse_topology(raw);
    kinfuse::core::check_topology(t);
  } catch (const kinfuse::Error&) {
  }
  return 0;
}
