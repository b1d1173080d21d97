// `magnetometer: auto`: the per-segment field consistency gate (mag_gate.hpp).
#include "mag_gate.hpp"

#include <algorithm>
#include <cmath>

#include "kinfuse/kinematics.hpp"

namespace kinfuse::core {

MagReference mag_reference(const Vec3& field_earth) {
  MagReference r;
  const double n = field_earth.norm();
  const double h = std::hypot(field_earth.x(), field_earth.z());
  if (!all_finite(field_earth) || !(n > 0.0) || !(h > 1e-3 * n)) return r;
  r.valid = true;
  r.field = field_earth;
  r.norm = n;
  r.dip = -std::asin(std::clamp(field_earth.y() / n, -1.0, 1.0));
  r.hx = field_earth.x() / h;
  r.hz = field_earth.z() / h;
  r.horizontal = h / n;
  return r;
}

Quat advance(const Quat& q, const Vec3& gyr, double dt) {
  if (!all_finite(gyr)) return q;
  const Vec3 h = 0.5 * dt * gyr;
  return (q * Quat(1.0, h.x(), h.y(), h.z())).normalized();
}

namespace {

struct Deviations {
  double heading = 0.0, dip = 0.0, norm = 0.0;
};

/// The field `b` (Earth frame) against the reference; false for a zero or non-finite field.
bool deviations(const MagReference& ref, const Vec3& b, Deviations* d) {
  const double n = b.norm();
  if (!(n > 0.0) || !std::isfinite(n)) return false;
  const double h = std::sqrt(b.x() * b.x() + b.z() * b.z());
  // Heading about Earth Y from the reference's horizontal direction, dip, relative norm.
  d->heading =
      h > 0.0 ? std::atan2(ref.hz * b.x() - ref.hx * b.z(), ref.hx * b.x() + ref.hz * b.z()) : M_PI;
  d->dip = -std::asin(std::clamp(b.y() / n, -1.0, 1.0)) - ref.dip;
  d->norm = n / ref.norm - 1.0;
  return true;
}

/// The gates for the variances (the filter's heading and tilt, the sensor noise relative to |B|
/// after any smoothing, and the model's), before gate_max bounds the two angles.
struct Gates {
  double heading = 0.0, dip = 0.0, norm = 0.0;
};

Gates gates(const MagGateSettings& s, const MagReference& ref, double var_heading, double var_tilt,
            double v_noise) {
  const double v_model = s.model_std * s.model_std;
  const double k = s.gate_sigmas;
  Gates g;
  g.heading = k * std::sqrt(var_heading + v_model + v_noise / (ref.horizontal * ref.horizontal));
  g.dip = k * std::sqrt(var_tilt + v_model + v_noise);
  g.norm = k * std::sqrt(s.scale_std * s.scale_std + v_noise);
  return g;
}

/// Whether deviations `d` are inside the gates `g` (the angles bounded by gate_max).
bool inside(const MagGateSettings& s, const Gates& g, const Deviations& d) {
  return std::abs(d.heading) <= std::min(s.gate_max, g.heading) &&
         std::abs(d.dip) <= std::min(s.gate_max, g.dip) && std::abs(d.norm) <= g.norm;
}

}  // namespace

bool mag_startup_consistent(const MagGateSettings& s, const MagReference& ref,
                            const Vec3& field_earth) {
  Deviations d;
  if (!ref.valid || !deviations(ref, field_earth, &d)) return false;
  const double tol = s.gate_sigmas * s.scale_std;
  return std::abs(d.heading) <= tol && std::abs(d.dip) <= tol && std::abs(d.norm) <= tol;
}

bool mag_gate_update(const MagGateSettings& s, const MagReference& ref, const Vec3& field_earth,
                     double dt, MagGateState* st) {
  if (!ref.valid || !all_finite(field_earth)) return false;
  Deviations d;
  if (!deviations(ref, field_earth, &d)) return false;
  const double a = std::min(1.0, dt / s.smooth_time);
  // Sensor noise after the smoothing: variance share a / (2 - a) of a first-order filter.
  const double v_noise = s.noise_rel * s.noise_rel * a / (2.0 - a);
  const Gates g = gates(s, ref, st->var_heading, st->var_tilt, v_noise);
  // The orientation is too uncertain for the heading and dip tests to judge the field.
  if (!st->lost && (g.heading > s.gate_max || g.dip > s.gate_max)) mag_gate_lose(st);
  if (!st->started) {
    st->heading = d.heading;
    st->dip = d.dip;
    st->norm = d.norm;
    st->started = true;
  } else {
    st->heading += a * (d.heading - st->heading);
    st->dip += a * (d.dip - st->dip);
    st->norm += a * (d.norm - st->norm);
  }
  const Deviations smoothed{st->heading, st->dip, st->norm};
  if (st->lost) {
    // Re-acquisition: the norm alone (the one test the orientation does not enter), until the
    // deviations are back inside the gates or reacquire_time of use has passed.
    st->used = std::abs(smoothed.norm) <= g.norm;
    if (st->used) st->lost_used += dt;
    if (st->used && (inside(s, g, smoothed) || st->lost_used + 1e-9 >= s.reacquire_time)) {
      st->lost = false;
      st->consistent = true;  // the consistency test starts again with the next sample
      st->drift = st->drift_smoothed = 0.0;
    }
    return st->used;
  }
  if (!st->consistent || !inside(s, g, smoothed)) {
    st->used = false;
    st->consistent_time = 0.0;
  } else if (!st->used) {
    st->consistent_time += dt;
    if (st->consistent_time + 1e-9 >= s.clear_time) st->used = true;
  }
  return st->used;
}

void mag_gate_lose(MagGateState* st) {
  st->lost = true;
  st->lost_used = 0.0;
  st->consistent_time = 0.0;
  st->started = false;  // the deviations are smoothed afresh from the next sample
  ++st->losses;
}

double horizontal_turn(const Vec3& a, const Vec3& b) {
  return std::atan2(a.z() * b.x() - a.x() * b.z(), a.x() * b.x() + a.z() * b.z());
}

bool mag_consistency_update(const MagGateSettings& s, const MagReference& ref, const Quat& q_post,
                            const Vec3& field_earth, const Vec3& mag, double dt, MagGateState* st) {
  if (!ref.valid) return st->consistent;
  if (!all_finite(mag)) {  // a gap: the test starts again with the next sample
    st->last_mag = Vec3(kMissing, kMissing, kMissing);
    st->drift = st->drift_smoothed = 0.0;
    return st->consistent;
  }
  if (all_finite(st->last_mag)) {
    // What the gyroscope does not explain of the field's heading change over this step.
    const Vec3 before = rotate(q_post, st->last_mag);
    const double step = horizontal_turn(before, field_earth);
    const double w = std::max(dt, s.consistency_window);
    const double a = std::min(1.0, dt / s.smooth_time);
    st->drift = (1.0 - dt / w) * st->drift + step;
    st->drift_smoothed += a * (st->drift - st->drift_smoothed);
    // Its variance in a homogeneous field: gyro white noise summed over the window (variance
    // sigma^2 dt^2 per step, 1 / (2 dt / W) steps), the residual bias over the window, the
    // field noise in heading after the smoothing, and the posterior's tilt error seen through
    // the dip as the segment turns (tan(dip)^2 var_tilt), beside a floor for model error.
    // Tested smoothed (slow changes) and as it is (a step is caught at once).
    const double h2 = ref.horizontal * ref.horizontal;
    const double v_sample = s.noise_rel * s.noise_rel / h2;
    const double tan_dip2 = (1.0 - h2) / h2;
    const double v = s.gyro_noise * s.gyro_noise * dt * w / 2.0 +
                     s.gyro_bias_std * s.gyro_bias_std * w * w + tan_dip2 * st->var_tilt +
                     s.consistency_floor * s.consistency_floor;
    st->drift_sigma = std::sqrt(v + v_sample * a / (2.0 - a));
    const double k = s.consistency_sigmas;
    st->consistent = std::abs(st->drift_smoothed) <= k * st->drift_sigma &&
                     std::abs(st->drift) <= k * std::sqrt(v + 2.0 * v_sample);
  }
  st->last_mag = mag;
  return st->consistent;
}

}  // namespace kinfuse::core
