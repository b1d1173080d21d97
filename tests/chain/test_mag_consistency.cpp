// `magnetometer: auto`, the heading-consistency test (core/src/chain/mag_gate.hpp): a segment's
// field is trusted for heading only while the heading change it implies agrees with its
// gyroscope's. The analytic knee of test_mag_auto.cpp (shank s0 the root, thigh s1, a hinge,
// gravity_ekf filters, both segments `auto`: the thigh is the reference), here with the whole
// body turning about Earth Y where a case needs it, and three fields: one that swings in heading
// along a walkway (norm and dip unchanged, so only the heading tests can see it), a clean one,
// and one disturbed while the body turns.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <sstream>

#include "analytic_motion.hpp"
#include "kinfuse_core/chain.hpp"
#include "kinfuse_core/config.hpp"
#include "kinfuse_core/topology.hpp"

namespace kinfuse::core {
namespace {

using test::SegmentMotion;

constexpr double kDeg = M_PI / 180.0;
constexpr double kDt = 0.01;
const Vec3 kField(20.0, -40.0, 5.0);  // Earth field, uT (dip 62 deg)

/// The knee; `filter_params` (a YAML flow map) given to both filters.
std::string knee(const std::string& mag, const std::string& filter_params = "{}") {
  std::ostringstream os;
  os << "kinfuse_topology: 1\nname: knee\nstartup: {still_seconds: 0}\n"
     << "switching: {policy: test_root, params: {root: s0}}\nsegments:\n"
     << "  - {name: s0, imu: i0, root: true, model: test_rigid, filter: gravity_ekf, "
     << "filter_params: " << filter_params << ", magnetometer: " << mag
     << ",\n     model_params: {points: {J0: " << test::vec(Vec3(0.0, -0.22, 0.05))
     << ", J1: " << test::vec(Vec3(0.0, 0.22, 0.05)) << "}, contact: J0}}\n"
     << "  - {name: s1, imu: i1, model: test_rigid, filter: gravity_ekf, filter_params: "
     << filter_params << ", magnetometer: " << mag
     << ",\n     model_params: {points: {J1: " << test::vec(Vec3(0.0, -0.24, 0.07)) << "}}}\n"
     << "joints:\n  - {name: J1, proximal: s1, distal: s0, angles: generic, constraint: hinge}\n";
  return os.str();
}

/// The body's turn about Earth Y: `angle` over [start, start + duration], smooth at both ends.
struct Turn {
  double angle = 0.0, start = 1e9, duration = 2.0;
  double value(double t) const {
    const double u = std::clamp((t - start) / duration, 0.0, 1.0);
    return angle * (u - std::sin(2.0 * M_PI * u) / (2.0 * M_PI));
  }
  double rate(double t) const {
    const double u = (t - start) / duration;
    if (u <= 0.0 || u >= 1.0) return 0.0;
    return angle / duration * (1.0 - std::cos(2.0 * M_PI * u));
  }
};

/// The field's heading in Earth (rotation about Y from kField) at time t, rad.
enum class Field { kClean, kSwinging, kDisturbedInTurn, kTurnedAtTen };

struct Case {
  Field field = Field::kClean;
  Turn turn;
  bool still = false;  ///< the knee stands still (no swing, no flexion)
  std::string filter_params = "{}";
  double seconds = 60.0;
  Vec3 gyro_bias = Vec3::Zero();  ///< rad/s, not in the start-up
  double gyro_noise = 0.0;        ///< rad/s per sample
  double mag_noise = 0.0;         ///< uT per sample and axis
  double silent_from = 1e9;       ///< s: segment s0's IMU sends nothing from here ...
  double silent_until = -1.0;     ///< ... until here (a sensor that stops and comes back)
};

double field_heading(const Case& c, double t) {
  switch (c.field) {
    case Field::kSwinging:  // +-20 deg over 7 m walked at 1.1 m/s
      return 20.0 * kDeg * std::sin(2.0 * M_PI * t / 6.4);
    case Field::kDisturbedInTurn:  // turned by half the body's turn, until 2 s after it
      return t < c.turn.start + c.turn.duration + 2.0 ? 0.5 * c.turn.value(t) : 0.0;
    case Field::kClean:
    case Field::kTurnedAtTen:  // field_at()
      break;
  }
  return 0.0;
}

struct Result {
  double heading_max = 0.0;       ///< worst heading error of either segment after 5 s, rad
  double inclination_max = 0.0;   ///< worst inclination error of either segment after 5 s, rad
  double heading_last = 0.0;      ///< at the end, rad
  double inclination_last = 0.0;  ///< at the end, rad
  double used_last = 0.0;         ///< share of the segment-steps whose field was used, last 5 s
  double used = 0.0;              ///< share of the segment-steps whose field was used (after 5 s)
  double used_in_turn = 0.0;      ///< the same from the turn's start to 2 s after its end
  int withheld_runs = 0;          ///< times a used field was withheld again (after 5 s)
};

double angle_between_vectors(const Vec3& a, const Vec3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

/// |the twist about Earth Y of est truth*|, rad.
double heading_error(const Quat& est, const Quat& truth) {
  Quat e = (est * truth.conjugate()).normalized();
  if (e.w() < 0.0) e.coeffs() = -e.coeffs();
  return std::abs(2.0 * std::atan2(e.y(), e.w()));
}

/// The Earth field at time t.
Vec3 field_at(const Case& c, double t) {
  const Quat heading(Eigen::AngleAxisd(field_heading(c, t), Vec3::UnitY()));
  if (c.field != Field::kTurnedAtTen || t < 10.0) return heading * kField;
  // From 10 s: 15 deg steeper (about the horizontal axis normal to the field) and turned by
  // 15 deg in heading, norm unchanged.
  const Vec3 axis = Vec3::UnitY().cross(kField).normalized();
  return Quat(Eigen::AngleAxisd(15.0 * kDeg, Vec3::UnitY())) *
         (Quat(Eigen::AngleAxisd(-15.0 * kDeg, axis)) * kField);
}

Result run(const std::string& mag, const Case& c) {
  const Topology t = parse_topology(parse_config_text(knee(mag, c.filter_params), "knee.yaml"));
  check_topology(t);
  RecordingLayout layout;
  layout.imu_sources = {"i0", "i1"};
  PluginLoader loader{{KINFUSE_CHAIN_TEST_PLUGIN_DIR, KINFUSE_PLUGIN_OUTPUT_DIR}};
  Chain chain(t, layout, loader);
  const std::vector<SegmentMotion> m =
      c.still ? test::knee_motion(0.0, 0.0) : test::knee_motion(0.4, 0.6);
  auto turned = [&](double time) {
    return Quat(Eigen::AngleAxisd(c.turn.value(time), Vec3::UnitY()));
  };
  auto truth = [&](std::size_t k, double time) {
    return (turned(time) * test::orientation(m[k], time)).normalized();
  };
  std::mt19937 rng(7);
  std::normal_distribution<double> n01(0.0, 1.0);
  auto noise = [&](double sigma) {
    const double x = n01(rng), y = n01(rng), z = n01(rng);
    return Vec3(sigma * x, sigma * y, sigma * z);
  };
  Frame frame;
  frame.resize_for(layout);
  auto fill = [&](double time) {
    frame.t = time;
    const Vec3 b = field_at(c, time);
    for (std::size_t k = 0; k < 2; ++k) {
      const Quat q = truth(k, time);
      ImuSample& s = frame.imus[k];
      s.gyr = test::omega(m[k], time) + rotate_inverse(q, Vec3::UnitY()) * c.turn.rate(time) +
              c.gyro_bias + noise(c.gyro_noise);
      const Vec3 a = test::second_derivative(
          [&](double x) { return Vec3(turned(x) * test::imu_position(m, k, x)); }, time);
      s.acc = rotate_inverse(q, a - gravity_earth());
      s.mag = rotate_inverse(q, b) + noise(c.mag_noise);
      if (k == 0 && time >= c.silent_from && time < c.silent_until) {
        s.gyr = s.acc = s.mag = Vec3(kMissing, kMissing, kMissing);
      }
    }
  };
  fill(0.0);
  StillAccumulator still = chain.make_still_accumulator();
  still.add(frame);
  std::vector<StillPeriod> periods = still.result();
  for (std::size_t k = 0; k < 2; ++k) {
    periods[k].q0 = truth(k, 0.0);
    periods[k].gyr = Vec3::Zero();
  }
  chain.initialise(periods, -kDt);
  Result r;
  int used = 0, counted = 0, used_turn = 0, counted_turn = 0, used_last = 0, counted_last = 0;
  std::uint8_t last[2] = {0, 0};
  const int steps = static_cast<int>(c.seconds / kDt);
  for (int i = 0; i <= steps; ++i) {
    const double time = i * kDt;
    fill(time);
    const ChainOutput& out = chain.step(frame);
    for (std::size_t k = 0; k < 2; ++k) {
      const double e = heading_error(out.segments[k].q, truth(k, time));
      if (time > 5.0) {
        r.heading_max = std::max(r.heading_max, e);
        const Vec3 up = rotate_inverse(out.segments[k].q, Vec3::UnitY());
        const Vec3 up_true = rotate_inverse(truth(k, time), Vec3::UnitY());
        r.inclination_max = std::max(r.inclination_max, angle_between_vectors(up, up_true));
        used += out.mag_used[k];
        ++counted;
        if (last[k] && !out.mag_used[k]) ++r.withheld_runs;
      }
      if (time >= c.turn.start && time < c.turn.start + c.turn.duration + 2.0) {
        used_turn += out.mag_used[k];
        ++counted_turn;
      }
      last[k] = out.mag_used[k];
      if (time > c.seconds - 5.0) {
        used_last += out.mag_used[k];
        ++counted_last;
      }
      if (i == steps) {
        r.heading_last = std::max(r.heading_last, e);
        const Vec3 up = rotate_inverse(out.segments[k].q, Vec3::UnitY());
        const Vec3 up_true = rotate_inverse(truth(k, time), Vec3::UnitY());
        r.inclination_last = std::max(r.inclination_last, angle_between_vectors(up, up_true));
      }
    }
  }
  r.used = counted > 0 ? static_cast<double>(used) / counted : 0.0;
  r.used_last = counted_last > 0 ? static_cast<double>(used_last) / counted_last : 0.0;
  r.used_in_turn = counted_turn > 0 ? static_cast<double>(used_turn) / counted_turn : 0.0;
  return r;
}

TEST(MagnetometerConsistency, StraightWalkInASwingingFieldHoldsTheHeading) {
  // The field's heading swings by +-20 deg every 6.4 s (norm and dip unchanged): a segment that
  // uses it follows the swing; `auto` trusts it only where its heading change agrees with the
  // gyroscope's, i.e. hardly ever, and the heading stays the gyroscopes' and the hinge's.
  Case c;
  c.field = Field::kSwinging;
  const Result use = run("use", c);
  const Result aut = run("auto", c);
  EXPECT_GT(use.heading_max, 5.0 * kDeg);
  EXPECT_LT(aut.heading_max, 0.5 * kDeg);
  EXPECT_LT(aut.used, 0.05);
}

TEST(MagnetometerConsistency, RealTurnInACleanFieldIsFollowedWithTheField) {
  // A 90 deg turn over 2 s at t = 20 s, gyroscopes biased by 0.2 deg/s (not in the start-up):
  // the field stays trusted through the turn and keeps the heading on it.
  Case c;
  c.turn = Turn{90.0 * kDeg, 20.0, 2.0};
  c.gyro_bias = Vec3(0.2, 0.2, -0.2) * kDeg;
  const Result off = run("off", c);
  const Result use = run("use", c);
  const Result aut = run("auto", c);
  EXPECT_GT(aut.used_in_turn, 0.98);
  EXPECT_GT(aut.used, 0.98);
  EXPECT_LT(aut.heading_max, use.heading_max + 0.2 * kDeg);    // as if the field were always used
  EXPECT_GT(off.heading_last, aut.heading_last + 3.0 * kDeg);  // the field holds it
}

TEST(MagnetometerConsistency, TurnInsideADisturbanceIsFollowedByTheGyroscopesFieldRejected) {
  // The same turn, but the field turns by half of it while the body turns and stays so for 2 s
  // (norm and dip unchanged): `use` follows the field, `auto` rejects it once the disturbance
  // exceeds the test's threshold (about 4 deg, the first half second of the turn) and the
  // gyroscopes carry the turn.
  Case c;
  c.field = Field::kDisturbedInTurn;
  c.turn = Turn{90.0 * kDeg, 20.0, 2.0};
  c.seconds = 40.0;
  const Result use = run("use", c);
  const Result aut = run("auto", c);
  EXPECT_GT(use.heading_max, 10.0 * kDeg);
  EXPECT_LT(aut.used_in_turn, 0.2);
  EXPECT_LT(aut.heading_max, 3.5 * kDeg);
  EXPECT_GT(aut.used, 0.7);  // the clean field before and after is used
}

TEST(MagnetometerConsistency, StillSegmentsKeepTheirInclinationWhenTheFieldTurnsInDipAndHeading) {
  // The knee standing still; at 10 s the field turns by 15 deg in dip and 15 deg in heading. A
  // segment that uses the field (the filters' default full-vector eq 14, their own norm/dip
  // detector off here) is tilted with it;
  // `auto` withholds a field whose dip left the start-up one, and the inclination stays the
  // accelerometers'.
  Case c;
  c.still = true;
  c.field = Field::kTurnedAtTen;
  c.seconds = 40.0;
  c.filter_params = "{mag_norm_gate: 0, mag_dip_gate: 0}";  // the filters' own detector off
  const Result use = run("use", c);
  const Result aut = run("auto", c);
  EXPECT_GT(use.inclination_max, 0.5 * kDeg);
  EXPECT_LT(aut.inclination_max, 0.1 * kDeg);
}

TEST(MagnetometerConsistency, FalseAlarmsInACleanFieldAreRarerThanOneInTenMinutes) {
  // Sensor errors at the levels the test's threshold is derived from (docs/design/
  // magnetometer-auto.md): gyroscope noise 0.3 deg/s per sample, a bias of 0.17 deg/s per axis
  // left after start-up, field noise 1 % of |B| per sample and axis; 10 minutes of the swinging
  // knee with turns, two segments: at a false-alarm rate of 6e-5 per window per segment (4
  // sigma, two-sided) the field should not be withheld even once.
  Case c;
  c.seconds = 600.0;
  c.turn = Turn{180.0 * kDeg, 100.0, 3.0};
  c.gyro_bias = Vec3(0.17, -0.17, 0.17) * kDeg;
  c.gyro_noise = 0.3 * kDeg;
  c.mag_noise = 0.01 * kField.norm();
  const Result aut = run("auto", c);
  EXPECT_EQ(aut.withheld_runs, 0);
  EXPECT_GT(aut.used, 0.995);
}

TEST(MagnetometerConsistency, SensorSilentForTwoSecondsComesBackAndReacquiresItsField) {
  // The swinging knee in a clean field, the shank's IMU silent from 20 to 22 s (no gyroscope,
  // accelerometer or field): its filter only coasts through the gap, so the shank comes back
  // with an orientation that no reference test can judge. It starts again from its first sample
  // back and re-acquires its field: at the end both segments' headings and inclinations are
  // within a degree and every field is in use again.
  Case c;
  c.seconds = 40.0;
  c.silent_from = 20.0;
  c.silent_until = 22.0;
  const Result aut = run("auto", c);
  EXPECT_LT(aut.heading_last, 1.0 * kDeg);
  EXPECT_LT(aut.inclination_last, 1.0 * kDeg);
  EXPECT_GT(aut.used_last, 0.99);
}

}  // namespace
}  // namespace kinfuse::core
