// model_ekf's acc_heading (quat_rate_ekf.hpp): the share of the accelerometer rows' heading
// sensitivity that is kept. On the analytic swing of swing_motion.hpp (rigid segment, exact r1,
// 100 Hz, noisy) whose pivot accelerates horizontally (a1 handed on exactly, as by a parent
// segment), without magnetometer and with a constant gyro bias, the Earth-frame a1 of eq 2 is
// the only heading information: kept (1, the paper) it bounds the heading error, dropped (0)
// the heading follows the gyroscope's integration.
#include <gtest/gtest.h>

#include <cstdio>

#include "filter_factory.hpp"
#include "swing_motion.hpp"

namespace kinfuse::filters::testing {
namespace {

using Overrides = std::vector<std::pair<std::string, ParamValue>>;

/// 0.5 deg/s, in a direction with components on every segment axis.
const Vec3 kBias = 0.5 * kDeg * Vec3(0.6, -0.48, 0.64);

RunResult run_without_field(double acc_heading, double seconds) {
  ModelEkf f(
      params_of<ModelEkf>(Overrides{{"use_magnetometer", false}, {"acc_heading", acc_heading}}));
  RunOptions opt;
  opt.duration = seconds;
  opt.gyro_bias = kBias;
  SwingMotion m;
  m.pivot_acc_amp = Vec3(3.0, 0.0, 2.0);  // m/s^2, horizontal (gait: a few m/s^2)
  return run_filter(f, m, opt);
}

double last_abs(const std::vector<double>& v) {
  return std::abs(v.back());
}

TEST(ModelEkfAccHeading, DroppedTheHeadingDriftsWithTheGyroBiasKeptTheLeverArmBoundsIt) {
  const double seconds = 60.0;
  const RunResult kept = run_without_field(1.0, seconds);
  const RunResult dropped = run_without_field(0.0, seconds);
  std::printf("heading error after %.0f s: kept %.2f deg, dropped %.2f deg\n", seconds,
              last_abs(kept.heading_deg), last_abs(dropped.heading_deg));
  // The bias integrates to a heading drift of the order of |b| t (0.5 deg/s x 60 s = 30 deg):
  // dropped, it all shows (measured 38.9 deg); kept, a1's horizontal direction ends the
  // heading's gauge (no field: quat_rate_ekf.hpp) and then holds it (measured 1.5 deg; 12.7
  // deg when the gauge lasted the whole run and only the rate's uncertainty reached the heading).
  EXPECT_GT(last_abs(dropped.heading_deg), 20.0);
  EXPECT_LT(last_abs(kept.heading_deg), 3.0);
  // The inclination is still the accelerometer's in both.
  EXPECT_LT(median(kept.inclination_deg), 1.0);
  EXPECT_LT(median(dropped.inclination_deg), 1.0);
}

TEST(ModelEkfAccHeading, OneIsThePapersFilterBitForBit) {
  ModelEkf a(params_of<ModelEkf>(Overrides{}));
  ModelEkf b(params_of<ModelEkf>(Overrides{{"acc_heading", 1.0}}));
  RunOptions opt;
  opt.duration = 20.0;
  const RunResult ra = run_filter(a, SwingMotion{}, opt);
  const RunResult rb = run_filter(b, SwingMotion{}, opt);
  ASSERT_EQ(ra.q_est.size(), rb.q_est.size());
  for (std::size_t i = 0; i < ra.q_est.size(); ++i)
    ASSERT_EQ(ra.q_est[i].coeffs(), rb.q_est[i].coeffs()) << "sample " << i;
}

}  // namespace
}  // namespace kinfuse::filters::testing
