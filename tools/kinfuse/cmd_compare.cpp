// PLACEHOLDER: replaced by the issue that delivers 'kinfuse compare'.
#include <iostream>

#include "commands.hpp"

namespace kinfuse::cli {

int cmd_compare(int, char**) {
  std::cerr << "kinfuse compare: not built yet\n";
  return 2;
}

}  // namespace kinfuse::cli
