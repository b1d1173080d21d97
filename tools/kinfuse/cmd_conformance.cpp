// PLACEHOLDER: replaced by the issue that delivers 'kinfuse conformance'.
#include <iostream>

#include "commands.hpp"

namespace kinfuse::cli {

int cmd_conformance(int, char**) {
  std::cerr << "kinfuse conformance: not built yet\n";
  return 2;
}

}  // namespace kinfuse::cli
