// Second-order time jets: a value together with its first and second time derivatives, so the
// simulator gets exact velocities and accelerations of every body point (the accelerometer's
// specific force, eq 6) and exact angular rates, without numerical differentiation.
#pragma once

#include <array>
#include <cmath>

#include "kinfuse/types.hpp"

namespace kinfuse::sim {

/// x(t) with dx/dt and d2x/dt2.
struct Jet {
  double v = 0.0;   ///< value
  double d1 = 0.0;  ///< first time derivative
  double d2 = 0.0;  ///< second time derivative

  /// A constant (zero derivatives).
  static Jet constant(double value) { return {value, 0.0, 0.0}; }
};

inline Jet operator+(const Jet& a, const Jet& b) {
  return {a.v + b.v, a.d1 + b.d1, a.d2 + b.d2};
}
inline Jet operator-(const Jet& a, const Jet& b) {
  return {a.v - b.v, a.d1 - b.d1, a.d2 - b.d2};
}
inline Jet operator-(const Jet& a) {
  return {-a.v, -a.d1, -a.d2};
}
inline Jet operator*(const Jet& a, const Jet& b) {
  return {a.v * b.v, a.d1 * b.v + a.v * b.d1, a.d2 * b.v + 2.0 * a.d1 * b.d1 + a.v * b.d2};
}
inline Jet operator*(double s, const Jet& a) {
  return {s * a.v, s * a.d1, s * a.d2};
}
inline Jet operator+(const Jet& a, double s) {
  return {a.v + s, a.d1, a.d2};
}

/// g(x(t)) from g, g' and g'' at x: the chain rule to second order.
inline Jet compose(double g, double dg, double ddg, const Jet& x) {
  return {g, dg * x.d1, ddg * x.d1 * x.d1 + dg * x.d2};
}
inline Jet sin(const Jet& a) {
  const double s = std::sin(a.v), c = std::cos(a.v);
  return compose(s, c, -s, a);
}
inline Jet cos(const Jet& a) {
  const double s = std::sin(a.v), c = std::cos(a.v);
  return compose(c, -s, -c, a);
}

/// A 3-vector of jets: a point's position, velocity and acceleration.
struct JVec3 {
  std::array<Jet, 3> c{};

  /// A constant vector.
  static JVec3 constant(const Vec3& p) {
    return {{Jet::constant(p.x()), Jet::constant(p.y()), Jet::constant(p.z())}};
  }
  Vec3 value() const { return {c[0].v, c[1].v, c[2].v}; }
  Vec3 d1() const { return {c[0].d1, c[1].d1, c[2].d1}; }
  Vec3 d2() const { return {c[0].d2, c[1].d2, c[2].d2}; }
};

inline JVec3 operator+(const JVec3& a, const JVec3& b) {
  return {{a.c[0] + b.c[0], a.c[1] + b.c[1], a.c[2] + b.c[2]}};
}
inline JVec3 operator-(const JVec3& a, const JVec3& b) {
  return {{a.c[0] - b.c[0], a.c[1] - b.c[1], a.c[2] - b.c[2]}};
}
inline JVec3 operator*(const Jet& s, const JVec3& a) {
  return {{s * a.c[0], s * a.c[1], s * a.c[2]}};
}

/// A 3x3 matrix of jets (row major): a rotation R(t) with dR/dt and d2R/dt2.
struct JMat3 {
  std::array<Jet, 9> m{};

  Jet& operator()(int r, int c) { return m[3 * r + c]; }
  const Jet& operator()(int r, int c) const { return m[3 * r + c]; }
  static JMat3 identity() {
    JMat3 I;
    for (int i = 0; i < 3; ++i) I(i, i) = Jet::constant(1.0);
    return I;
  }
  Mat3 value() const { return part(0); }
  Mat3 d1() const { return part(1); }
  Mat3 d2() const { return part(2); }

 private:
  Mat3 part(int k) const {
    Mat3 out;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        const Jet& j = m[3 * r + c];
        out(r, c) = k == 0 ? j.v : (k == 1 ? j.d1 : j.d2);
      }
    return out;
  }
};

inline JMat3 operator*(const JMat3& a, const JMat3& b) {
  JMat3 out;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      Jet s;
      for (int k = 0; k < 3; ++k) s = s + a(r, k) * b(k, c);
      out(r, c) = s;
    }
  return out;
}
inline JVec3 operator*(const JMat3& a, const JVec3& v) {
  JVec3 out;
  for (int r = 0; r < 3; ++r) {
    Jet s;
    for (int k = 0; k < 3; ++k) s = s + a(r, k) * v.c[k];
    out.c[r] = s;
  }
  return out;
}
/// R(t) applied to a constant body-fixed vector.
inline JVec3 operator*(const JMat3& a, const Vec3& v) {
  return a * JVec3::constant(v);
}

/// Elementary rotations about the X, Y, Z axes by a jet angle (right hand, active).
inline JMat3 rot_x(const Jet& a) {
  JMat3 R = JMat3::identity();
  const Jet c = cos(a), s = sin(a);
  R(1, 1) = c;
  R(1, 2) = -s;
  R(2, 1) = s;
  R(2, 2) = c;
  return R;
}
inline JMat3 rot_y(const Jet& a) {
  JMat3 R = JMat3::identity();
  const Jet c = cos(a), s = sin(a);
  R(0, 0) = c;
  R(0, 2) = s;
  R(2, 0) = -s;
  R(2, 2) = c;
  return R;
}
inline JMat3 rot_z(const Jet& a) {
  JMat3 R = JMat3::identity();
  const Jet c = cos(a), s = sin(a);
  R(0, 0) = c;
  R(0, 1) = -s;
  R(1, 0) = s;
  R(1, 1) = c;
  return R;
}
/// Cardan Z-X-Y: Rz(a) Rx(b) Ry(c), the inverse of kinfuse::cardan_zxy().
inline JMat3 cardan_zxy(const Jet& a, const Jet& b, const Jet& c) {
  return rot_z(a) * rot_x(b) * rot_y(c);
}

/// Body angular velocity S_omega = vee(R^T dR/dt) of a rotation jet (segment frame).
inline Vec3 body_angular_velocity(const JMat3& R) {
  const Mat3 W = R.value().transpose() * R.d1();
  return {0.5 * (W(2, 1) - W(1, 2)), 0.5 * (W(0, 2) - W(2, 0)), 0.5 * (W(1, 0) - W(0, 1))};
}
/// Body angular acceleration: vee(d/dt (R^T dR/dt)) = vee(dR^T dR + R^T d2R).
inline Vec3 body_angular_acceleration(const JMat3& R) {
  const Mat3 W = R.d1().transpose() * R.d1() + R.value().transpose() * R.d2();
  return {0.5 * (W(2, 1) - W(1, 2)), 0.5 * (W(0, 2) - W(2, 0)), 0.5 * (W(1, 0) - W(0, 1))};
}

}  // namespace kinfuse::sim
