// Engine-level filter health: range screening and restart after divergence (filter_guard.hpp).
#include "filter_guard.hpp"

#include "kinfuse/kinematics.hpp"
#include "kinfuse_core/chain.hpp"
#include "mag_gate.hpp"

#include <cmath>

namespace kinfuse::core {
namespace {

bool finite3(const Vec3& v) {
  return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}

}  // namespace

FilterFlags FilterGuard::screen(FilterInput& in) {
  bool any = false;
  if (out_of_range(in.gyr, ranges_.gyr_rad_s)) {
    in.gyr.setConstant(kMissing);
    any = true;
  }
  if (out_of_range(in.acc, ranges_.acc_m_s2)) {
    in.acc.setConstant(kMissing);
    any = true;
  }
  if (out_of_range(in.mag, ranges_.mag_ut)) {
    in.mag.setConstant(kMissing);
    any = true;
  }
  if (!any) return {};
  ++out_of_range_steps_;
  return FilterFlag::kOutOfRange;
}

bool FilterGuard::diverged(const SegmentEstimate& est) {
  const double qn = est.q.coeffs().squaredNorm();
  if (!std::isfinite(qn) || std::abs(qn - 1.0) > 1e-3) return true;
  if (!finite3(est.omega) || !finite3(est.omega_dot) || !finite3(est.specific_force)) return true;
  const double trace = est.diagnostics.covariance_trace;
  return !std::isfinite(trace) || trace > kAbsurdTrace;
}

bool FilterGuard::check(Filter& filter, SegmentEstimate& est, const FilterInput& in,
                        FilterFlags screened) {
  if (!restarting_ && !diverged(est)) {
    last_good_ = est;
    have_good_ = true;
    est.diagnostics.flags |= screened;
    return screened.any();
  }
  if (!restarting_) ++reinitialisations_;
  restarting_ = true;
  // Restart from this sample if its accelerometer can give the tilt (eq 13).
  if (finite3(in.acc) && in.acc.norm() > 1e-3) {
    StillPeriod still;
    still.acc = in.acc;
    still.mag = filter.uses_magnetometer() && finite3(in.mag) ? in.mag : Vec3::Constant(kMissing);
    still.gyr = Vec3::Zero();
    still.duration = in.dt;
    if (finite3(still.mag) && finite3(earth_field_) && still.mag.cross(in.acc).norm() > 0.0) {
      // eq 13 from this sample, turned about Earth Y into the chain's frame.
      const Quat own = startup_orientation(in.acc, still.mag);
      const double psi = horizontal_turn(rotate(own, still.mag), earth_field_);
      const Quat q0 = (Quat(Eigen::AngleAxisd(psi, Vec3::UnitY())) * own).normalized();
      still.q0 = q0;
      still.mag = rotate_inverse(q0, earth_field_);
    }
    try {
      filter.initialise(still);
      const SegmentEstimate& fresh = filter.estimate();
      if (!diverged(fresh)) {
        restarting_ = false;
        est = fresh;
        last_good_ = fresh;
        have_good_ = true;
      }
    } catch (const Error&) {
      // An unusable sample: wait for the next one.
    }
  }
  if (restarting_) {
    if (have_good_) {
      est = last_good_;
    } else {
      est = SegmentEstimate{};
    }
  }
  est.diagnostics.flags |= screened;
  est.diagnostics.flags |= FilterFlag::kReinitialised;
  return true;
}

void HealthTally::add(const ChainOutput& out) {
  bool out_of_range = false, reinitialised = false;
  for (std::size_t s = 0; s < out.segments.size() && s < touched_.size(); ++s) {
    const FilterFlags f = out.segments[s].diagnostics.flags;
    const bool oor = f.has(FilterFlag::kOutOfRange), re = f.has(FilterFlag::kReinitialised);
    if (re && !restarting_[s]) ++reinitialisations_;
    restarting_[s] = re ? 1 : 0;
    if (oor || re) touched_[s] = 1;
    out_of_range = out_of_range || oor;
    reinitialised = reinitialised || re;
  }
  if (out_of_range) ++out_of_range_samples_;
  if (reinitialised) ++reinitialised_samples_;
}

void HealthTally::fill(RunSummary& summary) const {
  summary.out_of_range_samples = out_of_range_samples_;
  summary.reinitialised_samples = reinitialised_samples_;
  summary.reinitialisations = reinitialisations_;
  summary.affected_segments = 0;
  for (unsigned char t : touched_) summary.affected_segments += t;
}

}  // namespace kinfuse::core
