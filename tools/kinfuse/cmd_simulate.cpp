// PLACEHOLDER: replaced by the issue that delivers 'kinfuse simulate'.
#include <iostream>

#include "commands.hpp"

namespace kinfuse::cli {

int cmd_simulate(int, char**) {
  std::cerr << "kinfuse simulate: not built yet\n";
  return 2;
}

}  // namespace kinfuse::cli
