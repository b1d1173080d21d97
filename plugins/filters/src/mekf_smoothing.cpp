// Mekf's Smoothable capability (kinfuse/smoothing.hpp): the start of a time-reversed pass.
#include "kinfuse/errors.hpp"
#include "kinfuse/kinematics.hpp"
#include "kinfuse_filters/mekf.hpp"

namespace kinfuse::filters {

Mat3 Mekf::smoothing_covariance() const {
  return orientation_covariance();
}

StillPeriod Mekf::reversed_start() const {
  if (!initialised_) throw UsageError("mekf: reversed_start() called before initialise()");
  StillPeriod p;
  p.q0 = q_;
  p.acc = rotate_inverse(q_, -gravity_earth());
  if (settings_.use_mag && all_finite(field_earth_)) p.mag = rotate_inverse(q_, field_earth_);
  p.gyr = -(startup_bias_ + bias_);
  p.duration = 1.0;
  return p;
}

bool Mekf::continue_reversed(const Filter& forward) {
  const auto* f = dynamic_cast<const Mekf*>(&forward);
  if (f == nullptr || !f->initialised_ || !initialised_) return false;
  startup_bias_ = -f->startup_bias_;
  bias_ = -f->bias_;
  last_gyr_ = -f->last_gyr_;
  have_last_gyr_ = f->have_last_gyr_;
  heading_free_ = f->heading_free_;
  P_ = f->P_;
  P_.block<3, 3>(kAtt, kBias) *= -1.0;
  P_.block<3, 3>(kBias, kAtt) *= -1.0;
  rest_.reset(Vec3::Zero());
  return true;
}

}  // namespace kinfuse::filters
