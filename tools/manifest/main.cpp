// kinfuse-manifest LIB OUT: writes the manifest of plugin library LIB, read from the library's own
// registry, to OUT (atomically). Run by kinfuse_add_plugin() after every link of a plugin.
#include <exception>
#include <iostream>
#include <string_view>

#include "kinfuse_core/loader.hpp"

namespace {

void print_usage(std::ostream& os) {
  os << "usage: kinfuse-manifest LIBRARY OUTPUT\n\n"
        "Loads the kinfuse plugin library LIBRARY, reads its registry ("
     << kinfuse::kPluginEntrySymbol << ")\nand writes its manifest to OUTPUT (normally LIBRARY"
     << kinfuse::core::kManifestSuffix
     << "), atomically.\n"
        "The library's SDK version and ABI tag are recorded, not checked.\n"
        "Exit codes: 0 written, 1 the library or the file failed, 2 bad usage.\n";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 2 && (std::string_view(argv[1]) == "--help" || std::string_view(argv[1]) == "-h")) {
    print_usage(std::cout);
    return 0;
  }
  if (argc != 3) {
    print_usage(std::cerr);
    return 2;
  }
  try {
    const kinfuse::core::Manifest manifest = kinfuse::core::manifest_from_library(argv[1]);
    kinfuse::core::write_manifest(manifest, argv[2]);
    // Read it back: what the build writes must be what discovery can read.
    const kinfuse::core::Manifest check = kinfuse::core::read_manifest(argv[2]);
    if (check.library != manifest.library || check.plugins.size() != manifest.plugins.size()) {
      std::cerr << "kinfuse-manifest: error: " << argv[2]
                << " does not read back as written (library or plugin count differ)\n";
      return 1;
    }
  } catch (const std::exception& e) {
    std::cerr << "kinfuse-manifest: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
