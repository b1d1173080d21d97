// Constant world-rotation removal for orientation errors; see alignment.hpp.
//
// g++ 12 at -O2 reports false "may be used uninitialized" positives inside Eigen's
// self-adjoint eigensolver (its 4x4 instantiation); they are silenced for this file only.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include "kinfuse_core/eval/alignment.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <string>

#include "kinfuse/errors.hpp"
#include "kinfuse/kinematics.hpp"

namespace kinfuse::core::eval {

bool valid_quat(const Quat& q) {
  return q.coeffs().allFinite() && q.coeffs().norm() > 1e-9;
}

void WorldAlignmentAccumulator::add(const Quat& q_ref, const Quat& q_est) {
  if (!valid_quat(q_ref) || !valid_quat(q_est)) return;
  const Quat d = q_ref.normalized() * q_est.normalized().conjugate();
  const Eigen::Vector4d v(d.w(), d.x(), d.y(), d.z());
  m_.noalias() += v * v.transpose();  // sum q q^T: the sign of q cancels
  ++used_;
}

WorldAlignment WorldAlignmentAccumulator::result(double skip_seconds) const {
  if (used_ == 0)
    throw DataError(
        "eval: no sample has both a valid reference and a valid estimate orientation"
        " (after skipping the first " +
        std::to_string(skip_seconds) + " s)");
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(m_);
  const Eigen::Vector4d v = eig.eigenvectors().col(3);  // eigenvalues ascend: last is largest
  Quat q(v[0], v[1], v[2], v[3]);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  return {q, used_};
}

WorldAlignment estimate_world_alignment(std::span<const Quat> q_ref, std::span<const Quat> q_est,
                                        std::span<const double> t_s, double skip_seconds) {
  if (q_ref.size() != q_est.size() || q_ref.size() != t_s.size())
    throw UsageError("eval::estimate_world_alignment: inputs differ in length");
  WorldAlignmentAccumulator acc;
  const double t_start = t_s.empty() ? 0.0 : t_s[0] + skip_seconds;
  for (std::size_t i = 0; i < q_ref.size(); ++i)
    if (t_s[i] >= t_start) acc.add(q_ref[i], q_est[i]);
  return acc.result(skip_seconds);
}

std::vector<double> orientation_errors_deg(std::span<const Quat> q_ref, std::span<const Quat> q_est,
                                           const Quat& q_we) {
  if (q_ref.size() != q_est.size())
    throw UsageError("eval::orientation_errors_deg: inputs differ in length");
  std::vector<double> out(q_ref.size(), std::numeric_limits<double>::quiet_NaN());
  constexpr double kDeg = 180.0 / 3.14159265358979323846;
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (!valid_quat(q_ref[i]) || !valid_quat(q_est[i])) continue;
    out[i] = kDeg * angle_between(q_ref[i].normalized(), q_we * q_est[i].normalized());
  }
  return out;
}

}  // namespace kinfuse::core::eval

#pragma GCC diagnostic pop
