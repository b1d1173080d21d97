#include <cmath>
#include <string>

#include "kinfuse/errors.hpp"
#include "kinfuse_switching/policies.hpp"

namespace kinfuse::switching {
namespace {
constexpr const char* kOwner = "switching policy imu_stance";
constexpr const char* kMostLoaded = "most_loaded";
}  // namespace

ImuStancePolicy::ImuStancePolicy(const Params& params)
    : toe_off_(params),
      monitor_(params, kOwner),
      settings_(foot_contact_settings(params, kOwner)),
      ignore_insoles_(params.get_string("insoles") == "ignore"),
      initial_root_(params.get_string("initial_root")) {}

std::vector<ParamSpec> ImuStancePolicy::parameters() {
  std::vector<ParamSpec> specs = ToeOffPolicy::parameters();
  specs.push_back(param_string("insoles", "use", {"use", "ignore"},
                               "use: a foot with insole data in the recording is in contact by "
                               "its load and rooted at its centre of pressure (toe_off); "
                               "ignore: contacts from the foot IMUs everywhere"));
  for (ParamSpec& s : foot_contact_parameters()) specs.push_back(s.in_group("detector"));
  return specs;
}

void ImuStancePolicy::configure(const std::vector<std::string>& candidates, double body_weight_n) {
  toe_off_.configure(candidates, body_weight_n);  // checks initial_root and the candidates
  monitor_.configure(candidates.size(), body_weight_n);
  candidates_ = candidates;
  by_load_.assign(candidates.size(), 1);
  detectors_.assign(candidates.size(), FootContactDetector(settings_));
  in_contact_.assign(candidates.size(), 1);
  all_by_load_ = true;
  root_ = 0;
  started_ = false;
}

RootDecision ImuStancePolicy::update(double t, std::span<const double> loads) {
  return toe_off_.update(t, loads);
}

void ImuStancePolicy::configure_sources(std::span<const std::uint8_t> has_load,
                                        std::span<const std::uint8_t> has_imu) {
  if (has_load.size() != candidates_.size() || has_imu.size() != candidates_.size()) {
    throw UsageError(std::string(kOwner) + ": configure_sources() got " +
                     std::to_string(has_load.size()) + " load and " +
                     std::to_string(has_imu.size()) + " IMU flags for " +
                     std::to_string(candidates_.size()) + " candidates (configure() first)");
  }
  all_by_load_ = true;
  for (std::size_t i = 0; i < candidates_.size(); ++i) {
    by_load_[i] = has_load[i] != 0 && !ignore_insoles_ ? 1 : 0;
    if (by_load_[i] == 0 && has_imu[i] == 0) {
      throw ParameterError("insoles", std::string(kOwner) + ": root candidate '" + candidates_[i] +
                                          "' has neither insole data nor an IMU in the "
                                          "recording: its contacts cannot be found");
    }
    all_by_load_ = all_by_load_ && by_load_[i] != 0;
    detectors_[i].reset();
  }
}

ContactDecision ImuStancePolicy::update_contacts(double t, double dt, std::span<const double> loads,
                                                 std::span<const CandidateMotion> motion) {
  ContactDecision d;
  if (all_by_load_) {
    d.root = toe_off_.update(t, loads);  // exactly toe_off, the insole's COP as contact
    return d;
  }
  if (motion.size() != candidates_.size()) {
    throw UsageError(std::string(kOwner) + ": update_contacts() got " +
                     std::to_string(motion.size()) + " IMU samples for " +
                     std::to_string(candidates_.size()) + " candidates");
  }
  monitor_.update(loads);  // throws on a wrong number of loads
  bool any = false;
  for (std::size_t i = 0; i < candidates_.size(); ++i) {
    if (by_load_[i] != 0) {
      in_contact_[i] = monitor_.loaded(i) ? 1 : 0;
    } else {
      detectors_[i].update(t, dt, motion[i].gyr, motion[i].acc);
      in_contact_[i] = detectors_[i].in_contact() ? 1 : 0;
    }
    any = any || in_contact_[i] != 0;
  }
  // A candidate in contact other than `except` (-1: none excluded): the most loaded of those
  // with a load, else the first in candidate order.
  auto pick = [&](int except) {
    int best = -1;
    for (std::size_t i = 0; i < candidates_.size(); ++i) {
      const int index = static_cast<int>(i);
      if (index == except || in_contact_[i] == 0) continue;
      if (best < 0) {
        best = index;
        continue;
      }
      const auto b = static_cast<std::size_t>(best);
      const double lb = by_load_[b] ? monitor_.load(b) : kMissing;
      const double li = by_load_[i] ? monitor_.load(i) : kMissing;
      if (std::isfinite(li) && (!std::isfinite(lb) || li > lb)) best = index;
    }
    return best;
  };
  if (!started_) {
    started_ = true;
    int first = -1;
    for (std::size_t i = 0; i < candidates_.size(); ++i)
      if (candidates_[i] == initial_root_) first = static_cast<int>(i);
    if (first < 0) first = initial_root_ == kMostLoaded ? pick(-1) : -1;
    root_ = first >= 0 ? first : 0;
  } else if (in_contact_[static_cast<std::size_t>(root_)] == 0) {
    const int next = pick(root_);  // the root left the ground: the foot in contact takes over
    if (next >= 0) {
      root_ = next;
      d.root.switched = true;
    }
  }
  const auto r = static_cast<std::size_t>(root_);
  d.root.root = root_;
  d.root.no_load = !any;
  d.free_base = in_contact_[r] == 0;
  if (by_load_[r] == 0 && !d.free_base) d.contact = detectors_[r].contact_point();
  return d;
}

CandidateContact ImuStancePolicy::contact(std::size_t i) const {
  CandidateContact c;
  if (i >= candidates_.size()) return c;
  c.in_contact = in_contact_[i] != 0;
  c.from_imu = !all_by_load_ && by_load_[i] == 0;
  if (c.from_imu) {
    c.heel_strike_t = detectors_[i].heel_strike_t();
    c.toe_off_t = detectors_[i].toe_off_t();
  }
  return c;
}

}  // namespace kinfuse::switching
