// The gait drive of the synthetic walker: the normative joint angles of one averaged gait cycle
// (../shared/data/normative_gait/normal_gait.mot, OpenSim gait2392 signs) fitted by a Fourier
// series, and seeded stride-to-stride variability of cycle duration and amplitude as cubic
// B-splines over the stride index (C2, so the accelerometer signal stays continuous).
#pragma once

#include <array>
#include <cstdint>

#include "kinfuse_sim/jet.hpp"

namespace kinfuse::sim {

/// The channels of the drive: pelvis, right leg, left leg (the file's left columns, which are
/// the right ones shifted by half a cycle to within 3 deg), all on the right-heel-strike cycle.
enum Channel : int {
  kPelvisList = 0,  ///< pelvis about ground X, deg in the table
  kPelvisRotation,  ///< pelvis about ground Y
  kPelvisTilt,      ///< pelvis about ground Z
  kHipFlexion,      ///< hip flexion +
  kHipAdduction,    ///< hip adduction +
  kHipRotation,     ///< hip internal rotation +
  kKneeAngle,       ///< knee angle, flexion NEGATIVE (OpenSim sign, as in the file)
  kAnkleAngle,      ///< ankle dorsiflexion +
  kHipFlexionL,     ///< left side, same signs (adduction / internal rotation + as in OpenSim)
  kHipAdductionL,
  kHipRotationL,
  kKneeAngleL,
  kAnkleAngleL,
  kChannelCount
};

/// Rows of normal_gait.mot: time (0..1 s, one cycle, right heel strike at 0) then the channels
/// above in degrees (embedded copy; source: opensim-core, Apache-2.0).
inline constexpr int kNormativeRows = 51;
extern const double kNormativeTable[kNormativeRows][1 + kChannelCount];

/// A value and its first two derivatives with respect to the gait phase (cycles).
struct PhaseValue {
  double v = 0.0, d1 = 0.0, d2 = 0.0;
  /// The time jet of this function evaluated along phase(t).
  Jet along(const Jet& phase) const { return compose(v, d1, d2, phase); }
};

/// Least-squares Fourier series of each channel over one cycle (phase in cycles, period 1).
class FourierGait {
 public:
  /// Fits `harmonics` harmonics (1..20) to the normative table.
  explicit FourierGait(int harmonics);
  /// Channel value in rad at `phase` (any real; periodic), with phase derivatives.
  PhaseValue eval(int channel, double phase) const;
  /// Mean of the channel over a cycle, rad.
  double mean(int channel) const { return coef_[channel][0]; }
  /// Number of harmonics fitted.
  int harmonics() const { return harmonics_; }

 private:
  static constexpr int kMaxHarmonics = 20;
  int harmonics_;
  // a0, a1, b1, a2, b2, ... in rad.
  std::array<std::array<double, 1 + 2 * kMaxHarmonics>, kChannelCount> coef_{};
};

/// A standard normal number determined by (seed, stream, index) alone: counter-based, so any
/// stride's random value can be looked up in any order and runs are reproducible.
double hashed_normal(std::uint64_t seed, std::uint64_t stream, std::int64_t index);

/// A uniform cubic B-spline over integer knots with seeded N(0,1) coefficients, scaled by sigma:
/// a smooth (C2) random function of the phase, varying from stride to stride.
class StrideSpline {
 public:
  StrideSpline(std::uint64_t seed, std::uint64_t stream, double sigma)
      : seed_(seed), stream_(stream), sigma_(sigma) {}
  /// Value and phase derivatives at `phase`.
  PhaseValue eval(double phase) const;

 private:
  std::uint64_t seed_, stream_;
  double sigma_;
};

/// C2 smooth step 6u^5 - 15u^4 + 10u^3 on [0, 1] (0 below, 1 above), with u-derivatives.
PhaseValue smoothstep5(double u);

}  // namespace kinfuse::sim
