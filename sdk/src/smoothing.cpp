// The smoothing capability's helpers (smoothing.hpp): the dynamic_cast and the two-filter fusion.
#include "kinfuse/smoothing.hpp"

#include <Eigen/Cholesky>
#include <cmath>

namespace kinfuse {

Smoothable::~Smoothable() = default;

Smoothable* smoothing(Filter& filter) {
  return dynamic_cast<Smoothable*>(&filter);
}

namespace {

bool usable(const OrientationEstimate& e) {
  return e.q.coeffs().allFinite() && e.q.norm() > 0.5 && e.covariance.allFinite();
}

/// log(q) as a rotation vector (rad), the shorter way round.
Vec3 rotation_log(Quat q) {
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const Vec3 v = q.vec();
  const double s = v.norm();
  if (s < 1e-12) return 2.0 * v;
  return (2.0 * std::atan2(s, q.w()) / s) * v;
}

/// exp of a rotation vector (rad).
Quat rotation_exp(const Vec3& phi) {
  const double a = phi.norm();
  if (a < 1e-12) return Quat(1.0, 0.5 * phi.x(), 0.5 * phi.y(), 0.5 * phi.z()).normalized();
  const Vec3 v = std::sin(0.5 * a) / a * phi;
  return Quat(std::cos(0.5 * a), v.x(), v.y(), v.z());
}

}  // namespace

OrientationEstimate fuse_two_filter(const OrientationEstimate& forward,
                                    const OrientationEstimate& backward) {
  const bool f_ok = usable(forward), b_ok = usable(backward);
  if (!b_ok) return forward;
  if (!f_ok) return backward;
  // A floor far below any physical variance: a direction neither side has variance in (both
  // treat it as the same convention) is averaged half and half instead of dividing 0 by 0.
  constexpr double kFloor = 1e-12;
  const Mat3 Pf =
      0.5 * (forward.covariance + forward.covariance.transpose()) + kFloor * Mat3::Identity();
  const Mat3 Pb =
      0.5 * (backward.covariance + backward.covariance.transpose()) + kFloor * Mat3::Identity();
  const Quat qf = forward.q.normalized();
  const Vec3 phi = rotation_log(backward.q.normalized() * qf.conjugate());
  const Eigen::LDLT<Mat3> S(Pf + Pb);
  // K = Pf S^-1; S symmetric, so K^T = S^-1 Pf.
  const Mat3 Kt = S.solve(Pf);
  const Mat3 K = Kt.transpose();
  OrientationEstimate out;
  out.q = (rotation_exp(K * phi) * qf).normalized();
  Mat3 P = Pf - K * Pf;
  P = 0.5 * (P + P.transpose()).eval();
  out.covariance = P;
  if (!out.q.coeffs().allFinite() || !out.covariance.allFinite()) return forward;
  return out;
}

}  // namespace kinfuse
