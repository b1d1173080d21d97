// kinfuse: estimate body-segment orientations and joint angles over a kinematic chain.
#include <cstring>
#include <exception>
#include <iostream>
#include <string_view>

#include "commands.hpp"
#include "kinfuse/version.hpp"

namespace {

struct Subcommand {
  const char* name;
  int (*run)(int, char**);
  const char* summary;
};

constexpr Subcommand kSubcommands[] = {
    {"plugins", kinfuse::cli::cmd_plugins, "list discovered plugins; 'plugins show NAME'"},
    {"run", kinfuse::cli::cmd_run, "run a recording through a kinematic chain"},
    {"simulate", kinfuse::cli::cmd_simulate, "write a synthetic walk with exact ground truth"},
    {"compare", kinfuse::cli::cmd_compare, "score filter variants on recordings, HTML report"},
    {"calibrate", kinfuse::cli::cmd_calibrate, "estimate IMU mounting and lever arms (CAL.yaml)"},
    {"conformance", kinfuse::cli::cmd_conformance, "run the conformance suite on a plugin"},
};

void print_usage(std::ostream& os) {
  os << "kinfuse " << KINFUSE_SDK_VERSION_STRING
     << ": orientation and joint-angle estimation over kinematic chains\n\n"
        "usage: kinfuse <command> [options]   (kinfuse <command> --help for its options)\n\n"
        "commands:\n";
  for (const auto& sub : kSubcommands) {
    os << "  " << sub.name;
    for (std::size_t i = std::strlen(sub.name); i < 13; ++i) os << ' ';
    os << sub.summary << "\n";
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    print_usage(std::cerr);
    return 2;
  }
  const std::string_view name = argv[1];
  if (name == "--help" || name == "-h" || name == "help") {
    print_usage(std::cout);
    return 0;
  }
  if (name == "--version") {
    std::cout << "kinfuse " << KINFUSE_SDK_VERSION_STRING << "\n";
    return 0;
  }
  for (const auto& sub : kSubcommands) {
    if (name == sub.name) {
      try {
        return sub.run(argc - 1, argv + 1);
      } catch (const std::exception& e) {
        std::cerr << "kinfuse " << sub.name << ": error: " << e.what() << "\n";
        return 1;
      }
    }
  }
  std::cerr << "kinfuse: unknown command '" << name << "'\n\n";
  print_usage(std::cerr);
  return 2;
}
