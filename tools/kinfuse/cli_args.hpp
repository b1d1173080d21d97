// One command-line parser for every `kinfuse` subcommand (issue #13 item 6): Boost's parser plus
// two checks it lacks. A value taken from the next word that starts with `--` (`--out --out B`) is
// refused, since it is almost always a forgotten value (`--out=--x` still means the literal), and
// a word that is no option is refused unless the command declares positional arguments.
#pragma once

#include <boost/program_options.hpp>

namespace kinfuse::cli {

/// Parses argv[1..argc) against `opts` into `vm` and notifies it. `positional` (may be null: none
/// allowed) names the positional arguments. Throws boost::program_options::error naming the
/// offending argument; callers print it and exit 2.
void parse_command_line(
    int argc, char** argv, const boost::program_options::options_description& opts,
    boost::program_options::variables_map& vm,
    const boost::program_options::positional_options_description* positional = nullptr);

}  // namespace kinfuse::cli
