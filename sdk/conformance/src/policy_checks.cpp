// Conformance checks of the SwitchingPolicy kind (switching_policy.hpp), on synthetic two-foot
// loading patterns: walking (single and double support), running (flight phases), standing, and
// a sensor dropout. Loads switch sharply between 0 and at least 40 % of body weight, so any
// sensible load threshold agrees on which foot is loaded.
#include <array>
#include <cmath>
#include <memory>

#include "common.hpp"

namespace kinfuse::conformance {
namespace {

constexpr double kRate = 100.0;    // Hz
constexpr double kWeight = 735.0;  // N (75 kg)
constexpr int kGrace = 5;          // samples a policy may take to react to a load change
constexpr int kFeet = 2;

/// Loading state of one step: per foot loaded (true/false) or no sensor value (NaN).
struct LoadStep {
  double t;
  std::array<double, kFeet> loads;
  std::array<bool, kFeet> loaded;
  int stable;  ///< samples since the loading pattern (which feet are loaded) last changed
};

double stance_force(double phase) {
  // A double-humped stance profile between 0.6 and 1.1 body weights.
  return kWeight * (0.85 + 0.25 * std::cos(4.0 * M_PI * phase));
}

/// Walking 3 s, running 2.4 s, standing 1 s, dropout 0.4 s, walking 2 s.
std::vector<LoadStep> make_pattern(bool swap_feet) {
  std::vector<LoadStep> steps;
  auto push = [&](double t, double right, double left) {
    LoadStep s;
    s.t = t;
    s.loads =
        swap_feet ? std::array<double, kFeet>{left, right} : std::array<double, kFeet>{right, left};
    for (int i = 0; i < kFeet; ++i) s.loaded[i] = std::isfinite(s.loads[i]) && s.loads[i] > 0.0;
    s.stable = 0;
    if (!steps.empty() && steps.back().loaded == s.loaded) s.stable = steps.back().stable + 1;
    steps.push_back(s);
  };
  double t = 0.0;
  auto walk = [&](double seconds) {
    // Period 1.0 s: right stance [0, 0.62), left stance [0.5, 1.12).
    for (double end = t + seconds; t < end; t += 1.0 / kRate) {
      const double p = std::fmod(t, 1.0);
      const double pl = std::fmod(p + 0.5, 1.0);
      const double r = p < 0.62 ? stance_force(p / 0.62) : 0.0;
      const double l = pl < 0.62 ? stance_force(pl / 0.62) : 0.0;
      push(t, r, l);
    }
  };
  walk(3.0);
  for (double end = t + 2.4; t < end; t += 1.0 / kRate) {
    // Period 0.8 s: right [0, 0.3), flight, left [0.4, 0.7), flight.
    const double p = std::fmod(t - 3.0, 0.8);
    const double r = p < 0.3 ? 2.0 * stance_force(p / 0.3) : 0.0;
    const double l = (p >= 0.4 && p < 0.7) ? 2.0 * stance_force((p - 0.4) / 0.3) : 0.0;
    push(t, r, l);
  }
  for (double end = t + 1.0; t < end; t += 1.0 / kRate) push(t, 0.5 * kWeight, 0.5 * kWeight);
  for (double end = t + 0.4; t < end; t += 1.0 / kRate) push(t, kMissing, kMissing);
  walk(2.0);
  return steps;
}

struct Run {
  std::vector<LoadStep> pattern;
  std::vector<RootDecision> decisions;
};

/// Runs a fresh policy over the pattern; `weight` may be NaN (unknown body weight).
bool run_pattern(const Subject<SwitchingPolicy>& s, bool swap_feet, double weight, Run* run) {
  auto p = s.factory(internal::check_params(s.manifest, s.parameters, s.base_params));
  const std::vector<std::string> names = swap_feet ? std::vector<std::string>{"l_foot", "r_foot"}
                                                   : std::vector<std::string>{"r_foot", "l_foot"};
  const internal::Caught c = internal::catch_all([&] { p->configure(names, weight); });
  if (c.outcome != internal::Caught::Outcome::kReturned) {
    ADD_FAILURE() << "configure({" << names[0] << ", " << names[1] << "}, " << weight << ") "
                  << internal::describe(c);
    return false;
  }
  run->pattern = make_pattern(swap_feet);
  run->decisions.clear();
  for (const LoadStep& step : run->pattern) {
    const RootDecision d = p->update(step.t, std::span<const double>(step.loads));
    if (d.root < 0 || d.root >= kFeet) {
      ADD_FAILURE() << "at t = " << step.t << " s the root index " << d.root
                    << " is not a candidate";
      return false;
    }
    run->decisions.push_back(d);
  }
  return true;
}

/// The runs every check looks at: both candidate orders; known and unknown body weight (the
/// first walking period is then a learning phase and not judged).
struct Case {
  bool swap;
  double weight;
  double judged_from;  ///< s
};
constexpr Case kCases[] = {{false, kWeight, 0.0}, {true, kWeight, 0.0}, {false, NAN, 1.5}};

std::string case_text(const Case& c) {
  return std::string(c.swap ? "candidates {l_foot, r_foot}" : "candidates {r_foot, l_foot}") +
         (std::isnan(c.weight) ? ", unknown body weight" : "");
}

/// For a policy that declares follows_load() == false: the root never changes.
void check_root_never_changes(const Subject<SwitchingPolicy>& s) {
  for (const Case& c : kCases) {
    Run run;
    if (!run_pattern(s, c.swap, c.weight, &run)) return;
    for (std::size_t i = 0; i < run.decisions.size(); ++i) {
      if (run.decisions[i].root != run.decisions[0].root || run.decisions[i].switched) {
        ADD_FAILURE() << case_text(c) << ": the policy declares a fixed root (follows_load() is "
                      << "false) but its root changes at t = " << run.pattern[i].t << " s";
        return;
      }
    }
  }
}

void check_loaded_foot(const Subject<SwitchingPolicy>& s) {
  {
    const auto probe = s.factory(internal::check_params(s.manifest, s.parameters, s.base_params));
    if (!probe->follows_load()) {
      check_root_never_changes(s);
      return;
    }
  }
  for (const Case& c : kCases) {
    Run run;
    if (!run_pattern(s, c.swap, c.weight, &run)) return;
    for (std::size_t i = 0; i < run.pattern.size(); ++i) {
      const LoadStep& st = run.pattern[i];
      const bool any = st.loaded[0] || st.loaded[1];
      if (!any || st.stable < kGrace || st.t < c.judged_from) continue;
      const RootDecision& d = run.decisions[i];
      if (!st.loaded[static_cast<std::size_t>(d.root)] || d.no_load) {
        ADD_FAILURE() << case_text(c) << ": at t = " << st.t << " s the root is candidate "
                      << d.root << (d.no_load ? " flagged no-load" : " (unloaded)")
                      << " although a foot is loaded (loads " << st.loads[0] << ", " << st.loads[1]
                      << " N)";
        return;
      }
    }
  }
}

void check_holds(const Subject<SwitchingPolicy>& s) {
  for (const Case& c : kCases) {
    Run run;
    if (!run_pattern(s, c.swap, c.weight, &run)) return;
    for (std::size_t i = 1; i < run.pattern.size(); ++i) {
      const RootDecision& d = run.decisions[i];
      const bool changed = d.root != run.decisions[i - 1].root;
      if (d.switched != changed) {
        ADD_FAILURE() << case_text(c) << ": at t = " << run.pattern[i].t
                      << " s switched = " << d.switched << " but the root "
                      << (changed ? "changed" : "did not change");
        return;
      }
      const LoadStep& st = run.pattern[i];
      const bool single = st.loaded[0] != st.loaded[1];
      if (single && st.stable >= kGrace && st.t >= c.judged_from && changed) {
        ADD_FAILURE() << case_text(c) << ": at t = " << st.t
                      << " s the root changed during single support";
        return;
      }
    }
  }
}

void check_no_load(const Subject<SwitchingPolicy>& s) {
  for (const Case& c : kCases) {
    Run run;
    if (!run_pattern(s, c.swap, c.weight, &run)) return;
    for (std::size_t i = 0; i < run.pattern.size(); ++i) {
      const LoadStep& st = run.pattern[i];
      if (st.loaded[0] || st.loaded[1] || st.stable < kGrace || st.t < c.judged_from) continue;
      if (!run.decisions[i].no_load) {
        ADD_FAILURE() << case_text(c) << ": at t = " << st.t << " s no foot is loaded (loads "
                      << st.loads[0] << ", " << st.loads[1] << " N) but no_load is not set";
        return;
      }
    }
  }
}

void check_no_allocation(const Subject<SwitchingPolicy>& s) {
  if (!internal::allocation_counting_ready()) return;
  auto p = s.factory(internal::check_params(s.manifest, s.parameters, s.base_params));
  p->configure({"r_foot", "l_foot"}, kWeight);
  const std::vector<LoadStep> pattern = make_pattern(false);
  const std::uint64_t before = internal::allocations_now();
  int sum = 0;
  for (const LoadStep& st : pattern) sum += p->update(st.t, std::span<const double>(st.loads)).root;
  const std::uint64_t count = internal::allocations_now() - before;
  EXPECT_EQ(count, 0u) << count << " heap allocations in " << pattern.size()
                       << " calls of update() (none allowed; root sum " << sum << ")";
}

void check_errors(const Subject<SwitchingPolicy>& s) {
  internal::check_factory_errors(s);
}

}  // namespace

void register_checks(const Subject<SwitchingPolicy>& subject) {
  internal::register_common_checks<SwitchingPolicy>(
      subject, [](const std::shared_ptr<SwitchingPolicy>& p) {
        p->configure({"r_foot", "l_foot"}, kWeight);
        const std::array<double, kFeet> loads{kWeight, 0.0};
        for (int i = 0; i < 10; ++i) p->update(i / kRate, std::span<const double>(loads));
      });
  const auto s = std::make_shared<const Subject<SwitchingPolicy>>(subject);
  const std::string suite = internal::suite_of(s->manifest);
  auto add = [&](const char* name, void (*check)(const Subject<SwitchingPolicy>&)) {
    detail::register_check(suite, name, [s, check] { check(*s); });
  };
  add("errors_are_sdk_errors_with_messages", check_errors);
  add("names_a_loaded_foot_when_one_is_loaded", check_loaded_foot);
  add("holds_choice_during_single_support", check_holds);
  add("flags_no_load_periods", check_no_load);
  add("no_heap_allocation_in_update", check_no_allocation);
}

}  // namespace kinfuse::conformance
