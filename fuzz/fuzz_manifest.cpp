// Fuzz target: a plugin manifest (read_manifest; the library it names is never opened).
#include "fuzz_common.hpp"
#include "kinfuse/errors.hpp"
#include "kinfuse_core/loader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = kinfuse::fuzz::scratch_file(data, size, ".kinfuse.yaml");
  try {
    (void)kinfuse::core::read_manifest(path);
  } catch (const kinfuse::Error&) {
  }
  return 0;
}
