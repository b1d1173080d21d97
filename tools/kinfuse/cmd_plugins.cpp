// PLACEHOLDER: replaced by the issue that delivers 'kinfuse plugins'.
#include <iostream>

#include "commands.hpp"

namespace kinfuse::cli {

int cmd_plugins(int, char**) {
  std::cerr << "kinfuse plugins: not built yet\n";
  return 2;
}

}  // namespace kinfuse::cli
