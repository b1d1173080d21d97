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
  const double h = std::hypot(b.x(), b.z());
  // Heading about Earth Y from the reference's horizontal direction, dip, relative norm.
  d->heading =
      h > 0.0 ? std::atan2(ref.hz * b.x() - ref.hx * b.z(), ref.hx * b.x() + ref.hz * b.z()) : M_PI;
  d->dip = -std::asin(std::clamp(b.y() / n, -1.0, 1.0)) - ref.dip;
  d->norm = n / ref.norm - 1.0;
  return true;
}

/// Whether deviations `d` are inside the gates: the filter's heading and tilt variances, the
/// sensor noise variance (relative to |B|, after any smoothing) and the model's.
bool inside(const MagGateSettings& s, const MagReference& ref, const Deviations& d,
            double var_heading, double var_tilt, double v_noise) {
  const double v_model = s.model_std * s.model_std;
  const double k = s.gate_sigmas;
  const double gate_heading =
      std::min(s.gate_max,
               k * std::sqrt(var_heading + v_model + v_noise / (ref.horizontal * ref.horizontal)));
  const double gate_dip = std::min(s.gate_max, k * std::sqrt(var_tilt + v_model + v_noise));
  const double gate_norm = k * std::sqrt(s.scale_std * s.scale_std + v_noise);
  return std::abs(d.heading) <= gate_heading && std::abs(d.dip) <= gate_dip &&
         std::abs(d.norm) <= gate_norm;
}

}  // namespace

bool mag_startup_consistent(const MagGateSettings& s, const MagReference& ref,
                            const Vec3& field_earth) {
  Deviations d;
  if (!ref.valid || !deviations(ref, field_earth, &d)) return false;
  const double tol = s.gate_sigmas * s.scale_std;
  return std::abs(d.heading) <= tol && std::abs(d.dip) <= tol && std::abs(d.norm) <= tol;
}

bool mag_gate_update(const MagGateSettings& s, const MagReference& ref, const Quat& q_prior,
                     const Vec3& mag, double dt, MagGateState* st) {
  if (!ref.valid || !all_finite(mag)) return false;
  Deviations d;
  if (!deviations(ref, rotate(q_prior, mag), &d)) return false;  // the field in Earth
  const double a = std::min(1.0, dt / s.smooth_time);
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
  // Sensor noise after the smoothing: variance share a / (2 - a) of a first-order filter.
  const Deviations smoothed{st->heading, st->dip, st->norm};
  const double v_noise = s.noise_rel * s.noise_rel * a / (2.0 - a);
  if (!inside(s, ref, smoothed, st->var_heading, st->var_tilt, v_noise)) {
    st->used = false;
    st->consistent_time = 0.0;
  } else if (!st->used) {
    st->consistent_time += dt;
    if (st->consistent_time + 1e-9 >= s.clear_time) st->used = true;
  }
  return st->used;
}

}  // namespace kinfuse::core
