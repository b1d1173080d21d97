// Orientation error after removing one constant rotation between the reference world W (the
// optical system's frame, e.g. z up) and the estimator's Earth frame E (Y up, magnetic heading).
//
// Model: q_ref(t) ~= q_WE q_est(t), with q_ref segment -> W and q_est segment -> E. Each valid
// sample gives one estimate q_ref(t) q_est(t)* of q_WE; q_WE is their quaternion average, the
// eigenvector of the largest eigenvalue of M = sum q q^T (4x4; insensitive to the sign of each
// q, so no sign bookkeeping is needed), returned with w >= 0. It minimises the sum of squared
// chordal distances, i.e. sum sin^2(theta_i / 2) over samples. The error is then
// theta(t) = angle(q_ref(t), q_WE q_est(t)) in degrees.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "kinfuse/types.hpp"

namespace kinfuse::core::eval {

/// True when every coefficient of q is finite and its norm is not zero (a usable sample).
bool valid_quat(const Quat& q);

/// The result of estimating the constant world rotation.
struct WorldAlignment {
  Quat q_we = Quat::Identity();  ///< Earth frame E -> reference world W
  std::size_t samples = 0;       ///< number of sample pairs used
};

/// The quaternion average of pairs added one at a time (the 4x4 sum M of the file comment):
/// streaming, fixed memory; result() equals estimate_world_alignment() on the same pairs.
class WorldAlignmentAccumulator {
 public:
  /// Adds one pair (skipped unless both are valid_quat()).
  void add(const Quat& q_ref, const Quat& q_est);
  std::size_t samples() const { return used_; }
  /// The average; throws DataError (mentioning `skip_seconds`) if no pair was added.
  WorldAlignment result(double skip_seconds = 0.0) const;

 private:
  Eigen::Matrix4d m_ = Eigen::Matrix4d::Zero();
  std::size_t used_ = 0;
};

/// Estimates q_WE from pairs (q_ref, q_est) at times t_s, skipping pairs where either is not
/// valid_quat() and samples earlier than t_s[0] + skip_seconds (e.g. the filter's settling).
/// Throws DataError if no pair is usable. All spans have one length.
WorldAlignment estimate_world_alignment(std::span<const Quat> q_ref, std::span<const Quat> q_est,
                                        std::span<const double> t_s, double skip_seconds = 0.0);

/// theta(t) = angle(q_ref(t), q_we q_est(t)) in degrees, NaN where either is not valid.
std::vector<double> orientation_errors_deg(std::span<const Quat> q_ref, std::span<const Quat> q_est,
                                           const Quat& q_we);

}  // namespace kinfuse::core::eval
