// QuatRateEkf's OrientationCorrectable capability (kinfuse/orientation_correction.hpp): an
// Earth-frame orientation pseudo-measurement fused as one more update of eqs 22-24.
#include <cmath>

#include "kinfuse_filters/correction_rows.hpp"
#include "kinfuse_filters/quat_rate_ekf.hpp"

namespace kinfuse::filters {
namespace {

/// phi = H dq: the Earth-frame rotation vector of a q-space perturbation dq at q. With
/// exp(phi) ⊗ q ≈ q + ½ [0, phi] ⊗ q = q + ½ R(q)[:, xyz] phi and R(q̂) orthogonal,
/// H = 2 R(q̂)[:, xyz]^T / |q| (rows orthogonal to q: |q| is not observed).
Eigen::Matrix<double, 3, 4> rotation_rows(const Vec4& q) {
  const double n = q.norm();
  const Mat4 Rq = right_matrix(q / n);
  return (2.0 / n) * Rq.rightCols<3>().transpose();
}

}  // namespace

// N, the q block of the last consistency projection's Jacobian, (I - q̂ q̂^T) / |q| at the q it
// projected (the same arithmetic as project_into(), without forming the rest of G).
Mat4 QuatRateEkf::last_projection_q_block() const {
  const Vec4& q = q_before_projection_;
  const double n = q.norm();
  const Vec4 qn = q / n;
  return (Mat4::Identity() - qn * qn.transpose()) / n;
}

Mat3 QuatRateEkf::orientation_covariance() const {
  if (!initialised_) return Mat3::Zero();
  // The covariance of q after the consistency projection is N P_qq N^T (N = G's q block).
  const Eigen::Matrix<double, 3, 4> HN =
      rotation_rows(x_.segment<4>(kQuat)) * last_projection_q_block();
  const Mat3 S = HN * P_core_.block<4, 4>(kQuat, kQuat) * HN.transpose();
  return 0.5 * (S + S.transpose());
}

bool QuatRateEkf::correct_orientation(const OrientationCorrection& c) {
  if (!initialised_) return false;
  CorrectionRows rows;
  if (!correction_rows(c, &rows)) return false;
  release_heading_gauge();  // the chain observes the heading: it is no longer a gauge
  // The posterior core covariance (projected, G_core P_core G_core^T; G_core = diag(I, I, N)).
  const Mat4 N = last_projection_q_block();
  CoreCov C = P_core_;
  C.middleRows<4>(kQuat) = (N * C.middleRows<4>(kQuat)).eval();
  C.middleCols<4>(kQuat) = (C.middleCols<4>(kQuat) * N.transpose()).eval();
  const Eigen::Matrix<double, 3, 4> H = rotation_rows(x_.segment<4>(kQuat));
  CoreVec dx = CoreVec::Zero();
  for (int i = 0; i < rows.count; ++i) {
    CoreRow h = CoreRow::Zero();
    h.segment<4>(kQuat) = rows.H.row(i) * H;  // row in q-space (whitened)
    const CoreVec pb = C * h.transpose();
    const double s = h.dot(pb) + 1.0;  // whitened: unit measurement variance
    if (!(s > 0.0)) continue;
    const CoreVec k = pb / s;
    dx += k * (rows.y[i] - h.dot(dx));
    C.noalias() -= k * pb.transpose();
  }
  P_core_ = 0.5 * (C + C.transpose());
  x_.head<kCore>() += dx;
  motion_bias_.note_heading_observed();  // a heading observation for the bias in motion
  project_in_place();
  estimate_.q = to_quat(x_.segment<4>(kQuat));
  estimate_.omega = x_.segment<3>(kOmega);
  estimate_.omega_dot = x_.segment<3>(kOmegaDot);
  estimate_.diagnostics.covariance_trace = covariance_trace();
  return true;
}

bool QuatRateEkf::shift_heading(double psi) {
  if (!initialised_ || !std::isfinite(psi)) return false;
  const Vec4 r(std::cos(0.5 * psi), 0.0, std::sin(0.5 * psi), 0.0);  // exp(psi e_Y), w x y z
  const Mat4 L = left_matrix(r);
  // q and its derivatives (q_dot = ½ q ⊗ [0, w], q_ddot: eq 17) turn together; the predict
  // integrates q with them.
  x_.segment<4>(kQuat) = (L * x_.segment<4>(kQuat)).eval();
  x_.segment<4>(kQuatDot) = (L * x_.segment<4>(kQuatDot)).eval();
  x_.segment<4>(kQuatDdot) = (L * x_.segment<4>(kQuatDdot)).eval();
  q_before_projection_ = (L * q_before_projection_).eval();  // N(Lq) = L N(q) L^T
  P_core_.middleRows<4>(kQuat) = (L * P_core_.middleRows<4>(kQuat)).eval();
  P_core_.middleCols<4>(kQuat) = (P_core_.middleCols<4>(kQuat) * L.transpose()).eval();
  P_stale_ = true;
  const Mat3 R = to_quat(r).toRotationMatrix();
  if (all_finite(field_earth_)) {
    field_earth_ = R * field_earth_;
    field_dir_earth_ = field_earth_.normalized();
  }
  model_acc_mean_ = R * model_acc_mean_;
  motion_bias_.turn_earth(r);
  estimate_.q = to_quat(x_.segment<4>(kQuat));
  return true;
}

}  // namespace kinfuse::filters
