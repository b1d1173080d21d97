// The chain's heading gauge (heading_gauge.hpp).
#include "heading_gauge.hpp"

#include <cmath>

namespace kinfuse::core {

double heading_excess(const Quat& q_prev, const Quat& q_now, const Vec3& w, double dt) {
  const Vec3 phi = w * dt;
  const double angle = phi.norm();
  const Quat step = angle > 0.0 ? Quat(Eigen::AngleAxisd(angle, phi / angle)) : Quat::Identity();
  const Quat d = q_now * (q_prev * step).conjugate();  // Earth frame: what the gyro did not do
  return (d.w() < 0.0 ? -2.0 : 2.0) * d.y();
}

void HeadingGaugeState::reset(const std::vector<Quat>& q0, const std::vector<Vec3>& startup_gyr) {
  q_last = q0;
  bias.assign(q0.size(), Vec3::Zero());
  for (std::size_t s = 0; s < q0.size() && s < startup_gyr.size(); ++s) {
    if (all_finite(startup_gyr[s])) bias[s] = startup_gyr[s];
  }
  gyr_last.assign(q0.size(), Vec3(kMissing, kMissing, kMissing));
  excess.assign(q0.size(), 0.0);
  elapsed = 0.0;
}

void HeadingGaugeState::add(std::size_t s, const Quat& q_now, const Vec3& gyr, const Vec3& omega,
                            bool at_rest, double dt) {
  if (at_rest && all_finite(gyr)) bias[s] += (1.0 - std::exp(-dt / kRestBiasTau)) * (gyr - bias[s]);
  const Vec3 g = all_finite(gyr) ? Vec3(gyr - bias[s]) : omega;
  const Vec3 w = all_finite(gyr_last[s]) ? Vec3(0.5 * (g + gyr_last[s])) : g;
  excess[s] += heading_excess(q_last[s], q_now, w, dt);
  q_last[s] = q_now;
  gyr_last[s] = g;
}

void HeadingGaugeState::restart(std::size_t s, const Quat& q) {
  q_last[s] = q;
  gyr_last[s] = Vec3(kMissing, kMissing, kMissing);
}

double HeadingGaugeState::mean_excess() const {
  if (excess.empty()) return 0.0;
  double sum = 0.0;
  for (double e : excess) sum += e;
  return sum / static_cast<double>(excess.size());
}

void HeadingGaugeState::turned_back(double m) {
  for (double& e : excess) e -= m;
  elapsed = 0.0;
}

}  // namespace kinfuse::core
