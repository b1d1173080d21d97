// The foot contact detector and the imu_stance policy on analytic foot motions (foot_motion.hpp).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <vector>

#include "foot_motion.hpp"
#include "kinfuse/errors.hpp"
#include "kinfuse_switching/policies.hpp"
#include "kinfuse_test/alloc_counter.hpp"

namespace kinfuse::switching {
namespace {

using test::foot_sample;
using test::FootStride;

constexpr double kDt = 0.01;

Params policy_params(std::vector<std::pair<std::string, std::string>> set = {}) {
  RawParams raw;
  for (const auto& [k, v] : set) raw.emplace_back(k, RawValue::make_scalar(v, "test"));
  return validate("imu_stance", ImuStancePolicy::parameters(), raw);
}

struct Events {
  std::vector<double> hs, to;
};

/// Runs one detector over `seconds` of the stride pattern, collecting its events.
Events run_detector(const FootStride& p, double seconds, FootContactDetector* d,
                    std::vector<std::array<double, 3>>* trace = nullptr) {
  Events e;
  double last_hs = kMissing, last_to = kMissing;
  for (double t = 0.0; t < seconds; t += kDt) {
    const test::FootSample s = foot_sample(p, t);
    d->update(t, kDt, s.gyr, s.acc);
    if (std::isfinite(d->heel_strike_t()) && d->heel_strike_t() != last_hs)
      e.hs.push_back(last_hs = d->heel_strike_t());
    if (std::isfinite(d->toe_off_t()) && d->toe_off_t() != last_to)
      e.to.push_back(last_to = d->toe_off_t());
    if (trace != nullptr) trace->push_back({t, d->in_contact() ? 1.0 : 0.0, s.contact ? 1.0 : 0.0});
  }
  return e;
}

/// Every true instant in (from, to) has one found event within `tol`, and every found event in
/// that span has a true one.
void expect_events_match(const std::vector<double>& found, const std::vector<double>& truth,
                         double from, double to, double tol, const char* what) {
  std::size_t judged = 0;
  for (double t : truth) {
    if (t <= from || t >= to) continue;
    ++judged;
    double best = 1e9;
    for (double f : found) best = std::min(best, std::abs(f - t));
    EXPECT_LE(best, tol) << what << " at " << t << " s";
  }
  EXPECT_GE(judged, 5u) << what;
  for (double f : found) {
    if (f <= from + tol || f >= to - tol) continue;
    double best = 1e9;
    for (double t : truth) best = std::min(best, std::abs(f - t));
    EXPECT_LE(best, tol) << what << " found at " << f << " s without a true one";
  }
}

TEST(FootContact, FindsEveryHeelStrikeAndToeOffOfAnAnalyticWalkAtItsDefinedInstant) {
  for (const FootStride p :
       {FootStride{1.2, 0.72, 0.5}, FootStride{0.98, 0.6, 0.3}, FootStride{1.5, 0.95, 0.1}}) {
    FootContactDetector d{FootContactSettings{}};
    const Events e = run_detector(p, 12.0, &d);
    std::vector<double> hs, to;
    for (double t0 = p.offset; t0 < 13.0; t0 += p.stride) {
      hs.push_back(test::expected_heel_strike(p, t0));  // half the rocker's peak rate
      to.push_back(t0 + p.stance);                      // the push-off's largest |a|
    }
    expect_events_match(e.hs, hs, 2.0, 11.7, 0.002, "heel strike");
    expect_events_match(e.to, to, 2.0, 11.7, 0.0051, "toe-off");
  }
}

TEST(FootContact, ContactHoldsFromHeelRockerToPushOffAndNotInSwing) {
  const FootStride p{1.2, 0.72, 0.5};
  FootContactDetector d{FootContactSettings{}};
  std::vector<std::array<double, 3>> trace;
  run_detector(p, 6.0, &d, &trace);
  for (const auto& [t, detected, truth] : trace) {
    if (t < 1.7) continue;
    double u = std::fmod(t - p.offset, p.stride);
    // In contact from the heel rocker's half-recovery (u = 5 R / 6) to the push-off's
    // half-recovery; out of it from there to the next heel strike.
    if (u > 0.1 && u < 0.6) {
      EXPECT_EQ(detected, 1.0) << "stance at t = " << t;
    }
    if (u > 0.8 && u < 1.18) {
      EXPECT_EQ(detected, 0.0) << "swing at t = " << t;
    }
    (void)truth;
  }
}

TEST(FootContact, ContactPointRollsFromHeelToForefoot) {
  const FootStride p{1.2, 0.72, 0.5};
  FootContactSettings st;
  FootContactDetector d{st};
  double last_x = -1.0;
  for (double t = 0.0; t < 4.0; t += kDt) {
    const test::FootSample s = foot_sample(p, t);
    d.update(t, kDt, s.gyr, s.acc);
    const double u = std::fmod(t - p.offset, p.stride);
    if (t < 1.7) continue;
    if (d.phase() == FootPhase::kHeelRocker) {
      EXPECT_DOUBLE_EQ(d.contact_point().x(), st.heel.x());
    }
    if (d.phase() == FootPhase::kForefoot) {
      EXPECT_DOUBLE_EQ(d.contact_point().x(), st.ball.x());
    }
    if (u > 0.1 && u < 0.6) {
      EXPECT_GE(d.contact_point().x(), last_x - 1e-12) << "the contact point moved back at " << t;
      last_x = d.contact_point().x();
    } else {
      last_x = -1.0;
    }
  }
}

TEST(FootContact, StandingFootIsStillAndInContact) {
  FootContactDetector d{FootContactSettings{}};
  for (double t = 0.0; t < 2.0; t += kDt) {
    d.update(t, kDt, Vec3(0.002, -0.003, 0.001), Vec3(0.02, kGravity, -0.01));
  }
  EXPECT_TRUE(d.still());
  EXPECT_TRUE(d.in_contact());
  EXPECT_LT(d.statistic(), 0.01);
  EXPECT_EQ(d.heel_strikes(), 0u);
  EXPECT_EQ(d.toe_offs(), 0u);
}

TEST(FootContact, SwingingFootIsNotStill) {
  FootContactDetector d{FootContactSettings{}};
  d.update(0.0, kDt, Vec3(0, 0, 2.0), Vec3(3.0, 12.0, 0.0));
  for (double t = kDt; t < 0.3; t += kDt) d.update(t, kDt, Vec3(0, 0, 2.0), Vec3(3.0, 12.0, 0.0));
  EXPECT_FALSE(d.still());
  EXPECT_GT(d.statistic(), 4.0);
}

/// Two feet through the policy: right from `right`, left from `left`.
struct PolicyRun {
  std::vector<ContactDecision> d;
  std::vector<std::array<bool, 2>> truth;
  std::vector<double> t;
};

PolicyRun run_policy(ImuStancePolicy& pol, const FootStride& right, const FootStride& left,
                     double seconds) {
  PolicyRun r;
  const std::array<double, 2> loads{kMissing, kMissing};
  for (double t = 0.0; t < seconds; t += kDt) {
    const test::FootSample a = foot_sample(right, t), b = foot_sample(left, t);
    const std::array<CandidateMotion, 2> m{CandidateMotion{a.gyr, a.acc},
                                           CandidateMotion{b.gyr, b.acc}};
    r.d.push_back(pol.update_contacts(t, kDt, loads, m));
    r.truth.push_back({a.contact, b.contact});
    r.t.push_back(t);
  }
  return r;
}

TEST(ImuStancePolicy, RootIsAFootOnTheGroundAndMovesAtTheRearFootsToeOff) {
  ImuStancePolicy pol(policy_params());
  pol.configure({"r_foot", "l_foot"}, kMissing);
  const std::array<std::uint8_t, 2> no_load{0, 0}, imu{1, 1};
  pol.configure_sources(no_load, imu);
  const FootStride right{1.2, 0.72, 0.5}, left{1.2, 0.72, 1.1};
  const PolicyRun r = run_policy(pol, right, left, 12.0);
  int switches = 0;
  double changed = 0.0;  // the last time a foot's true contact changed
  for (std::size_t i = 0; i < r.d.size(); ++i) {
    const ContactDecision& d = r.d[i];
    if (i > 0 && r.truth[i] != r.truth[i - 1]) changed = r.t[i];
    ASSERT_TRUE(d.root.root == 0 || d.root.root == 1);
    EXPECT_FALSE(d.free_base) << "t = " << r.t[i];
    EXPECT_FALSE(d.root.no_load) << "t = " << r.t[i];
    EXPECT_TRUE(std::isfinite(d.contact.x())) << "t = " << r.t[i];
    if (d.root.switched) {
      ++switches;
      // at the rear foot's toe-off: the new root is the foot that struck 0.6 s after the other
      const FootStride& rear = d.root.root == 0 ? left : right;
      double u = std::fmod(r.t[i] - rear.offset, rear.stride);
      if (u < 0.0) u += rear.stride;
      EXPECT_NEAR(u, rear.stance, 0.06) << "switch at t = " << r.t[i];
    }
    // away from the events (the detector's latency), the root is a foot truly on the ground
    if (r.t[i] > 2.0 && r.t[i] - changed > 0.05 &&
        !r.truth[i][static_cast<std::size_t>(d.root.root)]) {
      ADD_FAILURE() << "root " << d.root.root << " in the air at t = " << r.t[i];
    }
  }
  EXPECT_GE(switches, 19);  // at every toe-off: 10 of each foot in 12 s
  EXPECT_LE(switches, 21);
}

TEST(ImuStancePolicy, FlightPhaseOfRunningIsAFreeBaseWithNoLoad) {
  ImuStancePolicy pol(policy_params());
  pol.configure({"r_foot", "l_foot"}, kMissing);
  const std::array<std::uint8_t, 2> no_load{0, 0}, imu{1, 1};
  pol.configure_sources(no_load, imu);
  // Running: stride 0.8 s, stance 0.25 s, the feet half a stride apart: flights of 0.15 s.
  const FootStride right{0.8, 0.25, 0.5}, left{0.8, 0.25, 0.9};
  const PolicyRun r = run_policy(pol, right, left, 8.0);
  int flights = 0, grounded = 0;
  for (std::size_t i = 0; i < r.d.size(); ++i) {
    if (r.t[i] < 2.0) continue;
    const double ur = std::fmod(r.t[i] - right.offset, 0.4);  // either foot's cycle position
    const ContactDecision& d = r.d[i];
    if (ur > 0.29 && ur < 0.39) {  // both feet in the air (detector latency left out)
      EXPECT_TRUE(d.free_base) << "t = " << r.t[i];
      EXPECT_TRUE(d.root.no_load) << "t = " << r.t[i];
      ++flights;
    } else if (ur > 0.1 && ur < 0.2) {  // one foot on the ground: it is the root
      EXPECT_FALSE(d.free_base) << "t = " << r.t[i];
      EXPECT_TRUE(r.truth[i][static_cast<std::size_t>(d.root.root)]) << "t = " << r.t[i];
      ++grounded;
    }
  }
  EXPECT_GT(flights, 100);
  EXPECT_GT(grounded, 100);
}

TEST(ImuStancePolicy, WithInsolesOnEveryFootItDecidesExactlyAsToeOff) {
  ImuStancePolicy pol(policy_params());
  ToeOffPolicy ref(policy_params());
  pol.configure({"r_foot", "l_foot"}, 735.0);
  ref.configure({"r_foot", "l_foot"}, 735.0);
  const std::array<std::uint8_t, 2> load{1, 1}, imu{1, 1};
  pol.configure_sources(load, imu);
  const std::array<CandidateMotion, 2> m{};
  for (int k = 0; k < 1000; ++k) {
    const double t = k * kDt, p = std::fmod(t, 1.0), pl = std::fmod(p + 0.5, 1.0);
    const std::array<double, 2> loads{p < 0.62 ? 700.0 * std::sin(M_PI * p / 0.62) : 0.0,
                                      pl < 0.62 ? 700.0 * std::sin(M_PI * pl / 0.62) : kMissing};
    const ContactDecision d = pol.update_contacts(t, kDt, loads, m);
    const RootDecision e = ref.update(t, loads);
    ASSERT_EQ(d.root.root, e.root) << "t = " << t;
    ASSERT_EQ(d.root.switched, e.switched) << "t = " << t;
    ASSERT_EQ(d.root.no_load, e.no_load) << "t = " << t;
    ASSERT_FALSE(d.free_base);
    ASSERT_TRUE(std::isnan(d.contact.x()));  // the insole's centre of pressure
    ASSERT_FALSE(pol.contact(0).from_imu);
  }
}

TEST(ImuStancePolicy, IgnoringInsolesTakesContactsFromTheImus) {
  ImuStancePolicy pol(policy_params({{"insoles", "ignore"}}));
  pol.configure({"r_foot", "l_foot"}, 735.0);
  const std::array<std::uint8_t, 2> load{1, 1}, imu{1, 1};
  pol.configure_sources(load, imu);
  EXPECT_TRUE(pol.contact(0).from_imu);
  EXPECT_TRUE(pol.contact(1).from_imu);
}

TEST(ImuStancePolicy, CandidateWithoutInsoleOrImuIsAParameterErrorNamingIt) {
  ImuStancePolicy pol(policy_params());
  pol.configure({"r_foot", "l_foot"}, kMissing);
  const std::array<std::uint8_t, 2> load{1, 0}, imu{1, 0};
  try {
    pol.configure_sources(load, imu);
    FAIL() << "no error";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("'l_foot'"), std::string::npos) << e.what();
  }
}

TEST(ImuStancePolicy, UpdateContactsDoesNotAllocate) {
  ImuStancePolicy pol(policy_params());
  pol.configure({"r_foot", "l_foot"}, kMissing);
  const std::array<std::uint8_t, 2> no_load{0, 0}, imu{1, 1};
  pol.configure_sources(no_load, imu);
  const FootStride right{1.2, 0.72, 0.5}, left{1.2, 0.72, 1.1};
  const std::array<double, 2> loads{kMissing, kMissing};
  const long before = kinfuse::testing::allocation_count();
  int sum = 0;
  for (double t = 0.0; t < 5.0; t += kDt) {
    const test::FootSample a = foot_sample(right, t), b = foot_sample(left, t);
    const std::array<CandidateMotion, 2> m{CandidateMotion{a.gyr, a.acc},
                                           CandidateMotion{b.gyr, b.acc}};
    sum += pol.update_contacts(t, kDt, loads, m).root.root;
  }
  EXPECT_EQ(kinfuse::testing::allocation_count() - before, 0) << "root sum " << sum;
}

}  // namespace
}  // namespace kinfuse::switching
