// Fuzz target: `--set key.path=value` parsing and its application onto the shipped 7-segment
// topology, then the topology check. The input is split at newlines into several overrides.
#include <string>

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
  const std::string_view text = kinfuse::fuzz::as_text(data, size);
  try {
    std::size_t start = 0;
    while (start <= text.size()) {
      std::size_t nl = text.find('\n', start);
      if (nl == std::string_view::npos) nl = text.size();
      const kinfuse::core::Override o =
          kinfuse::core::parse_override(text.substr(start, nl - start));
      kinfuse::core::apply_override(t, o);
      start = nl + 1;
    }
    kinfuse::core::check_topology(t);
  } catch (const kinfuse::Error&) {
  }
  return 0;
}
