#include "cli_args.hpp"

#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>

#include "kinfuse/errors.hpp"
#include "kinfuse/names.hpp"
#include "kinfuse_core/smoothing_options.hpp"

namespace kinfuse::cli {

namespace po = boost::program_options;

void parse_command_line(int argc, char** argv, const po::options_description& opts,
                        po::variables_map& vm,
                        const po::positional_options_description* positional) {
  // Without a positional description Boost keeps the free words with an empty key (and store()
  // drops them silently); they are assigned or refused here, naming the word.
  po::parsed_options parsed = po::command_line_parser(argc, argv).options(opts).run();
  unsigned next_position = 0;
  for (po::option& o : parsed.options) {
    if (o.string_key.empty()) {
      const std::string word = o.original_tokens.empty() ? std::string() : o.original_tokens[0];
      if (positional == nullptr || next_position >= positional->max_total_count()) {
        throw po::error("unexpected argument '" + word + "' (every value needs its option, " +
                        "e.g. --out PREFIX)");
      }
      o.string_key = positional->name_for_position(next_position++);
      continue;
    }
    // `--out --out B`: the value was the next word and looks like an option.
    if (o.original_tokens.size() >= 2) {
      for (std::size_t i = 1; i < o.original_tokens.size(); ++i) {
        const std::string& v = o.original_tokens[i];
        if (v.rfind("--", 0) == 0) {
          throw po::error("option '--" + o.string_key + "' got '" + v +
                          "' as its value, which looks like an option; give the value (or write "
                          "--" +
                          o.string_key + "=" + v + " if that is really meant)");
        }
      }
    }
  }
  po::store(parsed, vm);
  po::notify(vm);
}

Command::Command(std::string name, const po::options_description& visible, HelpPrinter help)
    : name_(std::move(name)), visible_(visible), help_(help) {}

std::optional<int> Command::parse(int argc, char** argv, po::variables_map& vm,
                                  const po::options_description* all,
                                  const po::positional_options_description* positional) const {
  try {
    parse_command_line(argc, argv, all != nullptr ? *all : visible_, vm, positional);
  } catch (const po::error& e) {
    return usage_error(e.what());
  }
  if (vm.count("help") != 0) {
    help_(std::cout, visible_);
    return 0;
  }
  return std::nullopt;
}

int Command::usage_error(const std::string& why) const {
  std::cerr << "kinfuse " << name_ << ": " << why << "\n\n";
  help_(std::cerr, visible_);
  return 2;
}

void EstimationFlags::add_to(po::options_description& opts, bool with_offline) {
  if (with_offline) {
    opts.add_options()("offline", po::bool_switch(&offline),
                       "offline estimation: every sample from the whole recording, forward and "
                       "backward (docs/offline.md); same as --mode offline")(
        "mode", po::value(&mode)->value_name("MODE"),
        "causal (default: sample k from samples 0..k, as live use) | offline | fixed_lag "
        "(overrides the topology's mode:)");
  }
  opts.add_options()("lag", po::value(&lag_s)->value_name("SECONDS"),
                     "fixed-lag estimation: every sample from the recording up to SECONDS later "
                     "(> 0, e.g. 0.2); outputs come SECONDS late");
}

std::vector<std::string> EstimationFlags::overrides(const po::variables_map& vm) {
  lag_given = vm.count("lag") != 0;
  std::vector<std::string> out;
  core::EstimationMode m = core::EstimationMode::kCausal;
  if (!mode.empty() && !core::parse_estimation_mode(mode, &m)) {
    std::string best;
    std::size_t best_distance = std::string::npos;
    for (const char* name : {"causal", "offline", "fixed_lag"}) {
      const std::size_t d = edit_distance(mode, name);
      if (d < best_distance) {
        best_distance = d;
        best = name;
      }
    }
    const bool close = best_distance <= std::max<std::size_t>(2, mode.size() / 3);
    throw ParameterError("--mode", "--mode must be causal, offline or fixed_lag, got '" + mode +
                                       "'" + (close ? ": did you mean '" + best + "'?" : ""));
  }
  if (offline && !mode.empty() && m != core::EstimationMode::kOffline) {
    throw UsageError("--offline and --mode " + mode + " contradict each other");
  }
  if (offline) m = core::EstimationMode::kOffline;
  if (lag_given) {
    if (!std::isfinite(lag_s) || lag_s <= 0.0 || lag_s > 60.0) {
      char value[64];
      std::snprintf(value, sizeof value, "%g", lag_s);
      throw ParameterError("--lag", std::string("--lag must be a window of more than 0 and at "
                                                "most 60 seconds, got ") +
                                        value);
    }
    if (offline || (!mode.empty() && m != core::EstimationMode::kFixedLag)) {
      throw UsageError("--lag asks for fixed-lag estimation; it cannot be combined with " +
                       std::string(offline ? "--offline" : "--mode " + mode));
    }
    char value[64];
    std::snprintf(value, sizeof value, "%.17g", lag_s);
    out.push_back("mode=fixed_lag");
    out.push_back(std::string("lag_s=") + value);
    return out;
  }
  if (offline || !mode.empty()) out.push_back(std::string("mode=") + core::to_string(m));
  return out;
}

}  // namespace kinfuse::cli
