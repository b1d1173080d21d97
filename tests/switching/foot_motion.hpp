// Analytic foot IMU signals of walking and running strides, in the foot segment frame (X
// anterior, Y up, Z right: +omega_Z lifts the toes), with the gait events they are built
// around. Per stride from heel strike (u = 0) with stance S:
//   heel rocker  u in [0, R):          omega_Z = -3 sin(pi u / R), R = min(0.1, S / 3)
//   foot flat    u in [R, S - 0.8 P):  at rest, specific force +9.81 up
//   push-off     u in [S - 0.8 P, S + 0.2 P): omega_Z = -5 sin(pi (u - S + 0.8 P) / P),
//                                      P = min(0.3, S / 2), |a| peaks at u = S (toe-off)
//   swing        up to the stride's end: omega_Z = +5 sin(...) (forward swing), a off gravity
// The detector's event definitions then give heel strike at u = R / 6 (half the rocker's peak)
// and toe-off at u = S (the push-off's largest specific force).
#pragma once

#include <cmath>

#include "kinfuse/types.hpp"

namespace kinfuse::test {

struct FootStride {
  double stride = 1.2;   ///< s
  double stance = 0.72;  ///< s
  double offset = 0.0;   ///< a heel strike, s (the pattern is periodic from t = 0)
};

struct FootSample {
  Vec3 gyr, acc;
  bool contact;  ///< true on the ground (heel strike to toe-off)
};

inline FootSample foot_sample(const FootStride& p, double t) {
  FootSample s;
  s.gyr = Vec3::Zero();
  s.acc = Vec3(0.0, kGravity, 0.0);
  double u = std::fmod(t - p.offset, p.stride);
  if (u < 0.0) u += p.stride;
  const double S = p.stance, R = std::min(0.1, S / 3.0), P = std::min(0.3, S / 2.0);
  const double push = S - 0.8 * P, swing = S + 0.2 * P;
  s.contact = u < S;
  if (u < R) {
    const double x = std::sin(M_PI * u / R);
    s.gyr.z() = -3.0 * x;
    s.acc += Vec3(-2.0, 4.0, 0.0) * x;
  } else if (u >= push && u < swing) {
    s.gyr.z() = -5.0 * std::sin(M_PI * (u - push) / P);
    const double d = (u - S) / 0.02;
    s.acc += Vec3(1.0, 1.0 + 8.0 * std::exp(-d * d), 0.0);
  } else if (u >= swing) {
    const double len = p.stride - swing - 0.05;
    s.gyr.z() = u < swing + len ? 5.0 * std::sin(M_PI * (u - swing) / len) : 0.0;
    s.gyr.x() = 0.3 * s.gyr.z();
    s.acc += Vec3(4.0, 3.0, 1.0);
  }
  return s;
}

/// The heel strike the detector's definition gives for the stride starting at `hs`.
inline double expected_heel_strike(const FootStride& p, double hs) {
  return hs + std::min(0.1, p.stance / 3.0) / 6.0;
}

}  // namespace kinfuse::test
