// One command-line parser for every `kinfuse` subcommand: Boost's parser plus
// two checks it lacks. A value taken from the next word that starts with `--` (`--out --out B`) is
// refused, since it is almost always a forgotten value (`--out=--x` still means the literal), and
// a word that is no option is refused unless the command declares positional arguments.
#pragma once

#include <boost/program_options.hpp>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

namespace kinfuse::cli {

/// The help of every command's `--plugin-path DIR` (run_assembly.hpp owns the search order).
inline constexpr const char* kPluginPathHelp =
    "extra plugin directory (repeatable; searched after $KINFUSE_PLUGIN_PATH and the topology's "
    "plugin_paths; the first plugin of a name wins)";

/// Parses argv[1..argc) against `opts` into `vm` and notifies it. `positional` (may be null: none
/// allowed) names the positional arguments. Throws boost::program_options::error naming the
/// offending argument; callers print it and exit 2.
void parse_command_line(
    int argc, char** argv, const boost::program_options::options_description& opts,
    boost::program_options::variables_map& vm,
    const boost::program_options::positional_options_description* positional = nullptr);

/// The frame every subcommand shares: its name in messages, its visible options and how it
/// prints its help, so that a bad command line, `--help` and a missing option are handled alike.
class Command {
 public:
  /// Prints the command's usage and `opts` (a non-capturing lambda converts to it).
  using HelpPrinter = void (*)(std::ostream&, const boost::program_options::options_description&);

  /// `name` as in "kinfuse NAME: ..."; `visible` is what the help shows. Both must outlive this.
  Command(std::string name, const boost::program_options::options_description& visible,
          HelpPrinter help);

  /// Parses the command line (parse_command_line against `all`, or the visible options when
  /// null). Returns the exit code to return now: 2 after printing "kinfuse NAME: why" and the
  /// help to stderr for a bad command line, 0 after printing the help to stdout for --help;
  /// nullopt to go on.
  std::optional<int> parse(
      int argc, char** argv, boost::program_options::variables_map& vm,
      const boost::program_options::options_description* all = nullptr,
      const boost::program_options::positional_options_description* positional = nullptr) const;

  /// Prints "kinfuse NAME: why" and the help to stderr; returns 2 (a usage error).
  int usage_error(const std::string& why) const;

 private:
  std::string name_;
  const boost::program_options::options_description& visible_;
  HelpPrinter help_;
};

/// The estimation flags of the commands that run a recording: `--offline`, `--lag SECONDS`
/// (fixed-lag) and `--mode causal|offline|fixed_lag`, as the topology overrides they stand for.
struct EstimationFlags {
  bool offline = false;  ///< --offline
  std::string mode;      ///< --mode, empty if not given
  double lag_s = 0.0;    ///< --lag, if given
  bool lag_given = false;

  /// Adds the flags to `opts` (`with_offline`: --offline and --mode too; live takes --lag only).
  void add_to(boost::program_options::options_description& opts, bool with_offline);
  /// Reads whether --lag was given from `vm`, checks the values and returns the overrides
  /// ("mode=...", "lag_s=...") to apply after the --set ones (they win). Throws ParameterError
  /// naming the flag for a bad value (--lag not > 0, an unknown --mode) and UsageError for flags
  /// that contradict each other (--offline with --lag).
  std::vector<std::string> overrides(const boost::program_options::variables_map& vm);
};

}  // namespace kinfuse::cli
