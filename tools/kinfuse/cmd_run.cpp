// PLACEHOLDER: replaced by the issue that delivers 'kinfuse run'.
#include <iostream>

#include "commands.hpp"

namespace kinfuse::cli {

int cmd_run(int, char**) {
  std::cerr << "kinfuse run: not built yet\n";
  return 2;
}

}  // namespace kinfuse::cli
