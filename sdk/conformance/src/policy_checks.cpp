// Conformance checks of the SwitchingPolicy kind (switching_policy.hpp), on synthetic two-foot
// loading patterns: walking (single and double support), running (flight phases), standing, and
// a sensor dropout. Loads switch sharply between 0 and at least 40 % of body weight, so any
// sensible load threshold agrees on which foot is loaded. A policy with the ImuContactPolicy
// capability is also run without loads on analytic foot IMU signals of walking and running
// (foot_signal below), whose contacts any zero-velocity and rocker detector finds.
#include <algorithm>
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

// ---------------------------------------------------------------------------------------------
// The ImuContactPolicy capability.

/// One foot's stride pattern: stride and stance time, first heel strike, s.
struct Stride {
  double stride, stance, offset;
};

/// Analytic foot IMU signals (segment frame, +omega_Z lifts the toes) of a stride pattern, and
/// whether the foot is on the ground. From heel strike (u = 0): a heel rocker of R s (omega_Z
/// down to -3 rad/s), the foot at rest, a push-off of P s (omega_Z down to -5 rad/s, the
/// specific force peaking at toe-off u = stance), the forward swing (omega_Z up to +5 rad/s,
/// the specific force off gravity).
CandidateMotion foot_signal(const Stride& p, double t, bool* on_ground) {
  CandidateMotion m;
  m.gyr = Vec3::Zero();
  m.acc = Vec3(0.0, kGravity, 0.0);
  double u = std::fmod(t - p.offset, p.stride);
  if (u < 0.0) u += p.stride;
  const double S = p.stance, R = std::min(0.1, S / 3.0), P = std::min(0.3, S / 2.0);
  const double push = S - 0.8 * P, swing = S + 0.2 * P;
  *on_ground = u < S;
  if (u < R) {
    const double x = std::sin(M_PI * u / R);
    m.gyr.z() = -3.0 * x;
    m.acc += Vec3(-2.0, 4.0, 0.0) * x;
  } else if (u >= push && u < swing) {
    m.gyr.z() = -5.0 * std::sin(M_PI * (u - push) / P);
    const double d = (u - S) / 0.02;
    m.acc += Vec3(1.0, 1.0 + 8.0 * std::exp(-d * d), 0.0);
  } else if (u >= swing) {
    const double len = p.stride - swing - 0.05;
    m.gyr.z() = u < swing + len ? 5.0 * std::sin(M_PI * (u - swing) / len) : 0.0;
    m.acc += Vec3(4.0, 3.0, 1.0);
  }
  return m;
}

struct ImuRun {
  std::vector<double> t;
  std::vector<ContactDecision> d;
  std::vector<std::array<bool, kFeet>> ground;
  std::array<int, kFeet> heel_strikes{}, toe_offs{};
};

/// A fresh policy without load sensors over `seconds` of two feet; false if it lacks the
/// capability.
bool run_imu(const Subject<SwitchingPolicy>& s, const Stride& right, const Stride& left,
             double seconds, ImuRun* run) {
  auto p = s.factory(internal::check_params(s.manifest, s.parameters, s.base_params));
  ImuContactPolicy* c = imu_contacts(*p);
  if (c == nullptr) return false;
  p->configure({"r_foot", "l_foot"}, kWeight);
  const std::array<std::uint8_t, kFeet> no_load{0, 0}, imu{1, 1};
  c->configure_sources(no_load, imu);
  const std::array<double, kFeet> loads{kMissing, kMissing};
  std::array<double, kFeet> hs{kMissing, kMissing}, to{kMissing, kMissing};
  for (double t = 0.0; t < seconds; t += 1.0 / kRate) {
    std::array<bool, kFeet> g{};
    const std::array<CandidateMotion, kFeet> m{foot_signal(right, t, &g[0]),
                                               foot_signal(left, t, &g[1])};
    const ContactDecision d = c->update_contacts(t, 1.0 / kRate, loads, m);
    if (d.root.root < 0 || d.root.root >= kFeet) {
      ADD_FAILURE() << "at t = " << t << " s update_contacts() returned root " << d.root.root;
      return true;
    }
    for (std::size_t i = 0; i < kFeet; ++i) {
      const CandidateContact k = c->contact(i);
      if (std::isfinite(k.heel_strike_t) && k.heel_strike_t != hs[i] && k.heel_strike_t > 2.0) {
        hs[i] = k.heel_strike_t;
        ++run->heel_strikes[i];
      }
      if (std::isfinite(k.toe_off_t) && k.toe_off_t != to[i] && k.toe_off_t > 2.0) {
        to[i] = k.toe_off_t;
        ++run->toe_offs[i];
      }
    }
    run->t.push_back(t);
    run->d.push_back(d);
    run->ground.push_back(g);
  }
  return true;
}

/// Seconds since the last change of either foot's ground contact at sample i (detector latency).
double since_change(const ImuRun& r, std::size_t i) {
  std::size_t k = i;
  while (k > 0 && r.ground[k - 1] == r.ground[i]) --k;
  return r.t[i] - r.t[k];
}

void check_imu_stance(const Subject<SwitchingPolicy>& s) {
  ImuRun r;
  // Walking: stride 1.2 s, stance 60 %, the feet half a stride apart; events after 2 s count
  // (8 or 9 of each kind per foot).
  if (!run_imu(s, {1.2, 0.72, 0.5}, {1.2, 0.72, 1.1}, 12.5, &r)) return;
  for (std::size_t f = 0; f < kFeet; ++f) {
    if (r.heel_strikes[f] < 8 || r.heel_strikes[f] > 10 || r.toe_offs[f] < 8 ||
        r.toe_offs[f] > 10) {
      ADD_FAILURE() << "walking without loads: candidate " << f << " had " << r.heel_strikes[f]
                    << " heel strikes and " << r.toe_offs[f]
                    << " toe-offs after 2 s (expected 8 or 9 each)";
      return;
    }
  }
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    const ContactDecision& d = r.d[i];
    if (since_change(r, i) < 0.15) continue;
    if (!r.ground[i][static_cast<std::size_t>(d.root.root)] || d.free_base || d.root.no_load) {
      ADD_FAILURE() << "walking without loads: at t = " << r.t[i] << " s the root is candidate "
                    << d.root.root << (d.free_base ? " as a free base" : "")
                    << " although a foot is on the ground"
                    << (r.ground[i][static_cast<std::size_t>(d.root.root)] ? ""
                                                                           : " (not this one)");
      return;
    }
    if (i > 0 && d.root.switched != (d.root.root != r.d[i - 1].root.root)) {
      ADD_FAILURE() << "at t = " << r.t[i] << " s switched disagrees with the root change";
      return;
    }
  }
}

void check_imu_flight(const Subject<SwitchingPolicy>& s) {
  ImuRun r;
  // Running: stride 0.8 s, stance 0.25 s, the feet half a stride apart: flights of 0.15 s.
  if (!run_imu(s, {0.8, 0.25, 0.5}, {0.8, 0.25, 0.9}, 8.0, &r)) return;
  int flights = 0;
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    if (r.t[i] < 1.5) continue;
    const bool air = !r.ground[i][0] && !r.ground[i][1];
    const ContactDecision& d = r.d[i];
    if (air && since_change(r, i) >= 0.05) {
      ++flights;
      if (!d.free_base || !d.root.no_load) {
        ADD_FAILURE() << "running without loads: at t = " << r.t[i]
                      << " s both feet are in the air but free_base = " << d.free_base
                      << ", no_load = " << d.root.no_load;
        return;
      }
    } else if (!air && since_change(r, i) >= 0.12 &&
               (d.free_base || !r.ground[i][static_cast<std::size_t>(d.root.root)])) {
      ADD_FAILURE() << "running without loads: at t = " << r.t[i]
                    << " s a foot is on the ground but the root is candidate " << d.root.root
                    << (d.free_base ? " as a free base" : " in the air");
      return;
    }
  }
  EXPECT_GT(flights, 50) << "the running pattern has no judged flight phase";
}

void check_imu_defers_to_loads(const Subject<SwitchingPolicy>& s) {
  auto p = s.factory(internal::check_params(s.manifest, s.parameters, s.base_params));
  auto q = s.factory(internal::check_params(s.manifest, s.parameters, s.base_params));
  ImuContactPolicy* c = imu_contacts(*p);
  if (c == nullptr) return;
  p->configure({"r_foot", "l_foot"}, kWeight);
  q->configure({"r_foot", "l_foot"}, kWeight);
  const std::array<std::uint8_t, kFeet> load{1, 1}, imu{1, 1};
  c->configure_sources(load, imu);
  const std::array<CandidateMotion, kFeet> still{};
  for (const LoadStep& st : make_pattern(false)) {
    const ContactDecision d = c->update_contacts(st.t, 1.0 / kRate, st.loads, still);
    const RootDecision e = q->update(st.t, std::span<const double>(st.loads));
    if (d.root.root != e.root || d.root.switched != e.switched || d.root.no_load != e.no_load) {
      ADD_FAILURE() << "with a load on every candidate, at t = " << st.t
                    << " s update_contacts() gives root " << d.root.root << " (switched "
                    << d.root.switched << ", no_load " << d.root.no_load << ") but update() "
                    << e.root << " (" << e.switched << ", " << e.no_load << ")";
      return;
    }
  }
}

void check_imu_no_allocation(const Subject<SwitchingPolicy>& s) {
  if (!internal::allocation_counting_ready()) return;
  auto p = s.factory(internal::check_params(s.manifest, s.parameters, s.base_params));
  ImuContactPolicy* c = imu_contacts(*p);
  if (c == nullptr) return;
  p->configure({"r_foot", "l_foot"}, kWeight);
  const std::array<std::uint8_t, kFeet> no_load{0, 0}, imu{1, 1};
  c->configure_sources(no_load, imu);
  const std::array<double, kFeet> loads{kMissing, kMissing};
  const Stride right{1.2, 0.72, 0.5}, left{1.2, 0.72, 1.1};
  std::vector<std::array<CandidateMotion, kFeet>> m;
  for (double t = 0.0; t < 5.0; t += 1.0 / kRate) {
    bool g = false;
    m.push_back({foot_signal(right, t, &g), foot_signal(left, t, &g)});
  }
  const std::uint64_t before = internal::allocations_now();
  int sum = 0;
  for (std::size_t i = 0; i < m.size(); ++i)
    sum += c->update_contacts(static_cast<double>(i) / kRate, 1.0 / kRate, loads, m[i]).root.root;
  const std::uint64_t count = internal::allocations_now() - before;
  EXPECT_EQ(count, 0u) << count << " heap allocations in " << m.size()
                       << " calls of update_contacts() (none allowed; root sum " << sum << ")";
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
  add("imu_contacts_follow_stance", check_imu_stance);
  add("imu_flight_is_free_base", check_imu_flight);
  add("imu_contacts_defer_to_loads", check_imu_defers_to_loads);
  add("no_heap_allocation_in_update_contacts", check_imu_no_allocation);
}

}  // namespace kinfuse::conformance
