// `magnetometer: auto` (docs/joint_constraints.md): the engine decides
// per segment and sample whether the segment's field is handed to its filter. The field measured
// in the segment frame is rotated to Earth with the segment's prior orientation (the previous
// posterior advanced by this sample's gyroscope) and compared with the Earth field that the
// chain's trusted segments saw at start-up: its horizontal direction (the heading test, the one
// the filters' own norm/dip detector lacks), its dip and its norm. A field off by more than the
// gate is withheld at once; it is handed on again only after it has been consistent for
// `clear_time`. While withheld the segment's heading comes from the constraints and the
// acceleration hand-on, so the test does not depend on the field it judges.
//
// The heading-consistency test (mag_consistency_update) comes on top: a field whose heading
// changes in Earth while the gyroscope says the segment did not turn by as much (steel in walls
// and floors turns the horizontal field by 10-30 deg over a few metres, norm and dip unchanged)
// is not trusted. Each sample the field's heading in Earth is compared before and after the
// step's gyroscope propagation from the last posterior; the changes are summed over an
// exponential window of `consistency_window`, and the sum must stay within
// `consistency_sigmas` of what gyro noise, the residual gyro bias, field noise and the
// posterior's tilt error can produce (docs/design/magnetometer-body-heading.md gives the
// variance and the false-alarm rate).
//
// Re-acquisition: the reference tests judge the field with the segment's own orientation, so
// they only mean something while that orientation is known to better than the gates. When the
// filter's own heading or tilt uncertainty (3 sigma) exceeds `gate_max` (a sensor that stopped
// and came back, a filter restarted, a heading propagated by the gyroscope alone for long), or
// the engine marks the segment lost (mag_gate_lose()), the segment is lost: its field is then
// handed on whenever its norm agrees with the reference (the one test that does not depend on
// the orientation), so the filter takes heading and inclination from it again, until its
// deviations from the reference are back inside the gates or `reacquire_time` of use has
// passed. The normal tests, and a fresh consistency test, take over from there.
#pragma once

#include <cstddef>

#include "kinfuse/types.hpp"

namespace kinfuse::core {

/// The gate's constants. Every gate is `gate_sigmas` standard deviations of what a consistent
/// field may differ by: the filter's own orientation uncertainty (its orientation_covariance(),
/// or `filter_std` for a filter without it), the sensor noise after the smoothing, and
/// `model_std` for what the reference itself carries (the trusted segments' heading error, the
/// relative heading error between segments the hinges leave, mounting).
struct MagGateSettings {
  double gate_sigmas = 3.0;  ///< gates in standard deviations
  double noise_rel = 0.01;   ///< per-sample field noise / |B| (MEMS: 0.1-0.5 uT of ~50 uT)
  double scale_std = 0.02;   ///< relative norm mismatch between calibrated magnetometers
  double model_std = 2.0 * M_PI / 180;   ///< rad: reference and relative-heading error, 1 sigma
  double filter_std = 2.0 * M_PI / 180;  ///< rad: heading/tilt sigma of a filter without covariance
  double gate_max = 20.0 * M_PI / 180;   ///< rad: the angle gates never open wider
  double smooth_time = 0.1;              ///< s: first-order smoothing of the deviations
  double clear_time = 3.0;               ///< s: consistent this long before the field is used again
  double covariance_interval = 0.1;      ///< s: the filter's covariance is read this often
  // The heading-consistency test.
  double consistency_window = 1.0;              ///< s: exponential window of the heading changes
  double consistency_sigmas = 4.0;              ///< gate in standard deviations
  double gyro_noise = 0.3 * M_PI / 180;         ///< rad/s per sample: gyroscope white noise
  double gyro_bias_std = 0.3 * M_PI / 180;      ///< rad/s: residual bias after the start-up mean
  double consistency_floor = 0.5 * M_PI / 180;  ///< rad: smallest sigma (model error)
  // Re-acquisition.
  double reacquire_time = 3.0;  ///< s: the longest a lost segment's field is used untested
};

/// The Earth field the trusted segments saw at start-up (in the chain's common Earth frame).
struct MagReference {
  bool valid = false;
  Vec3 field = Vec3::Zero();  ///< E_B, unit of the samples
  double norm = 0.0;          ///< |E_B|
  double dip = 0.0;           ///< rad, below the horizontal (positive downwards, Earth Y up)
  double hx = 0.0, hz = 0.0;  ///< unit horizontal direction (Earth X, Z)
  double horizontal = 0.0;    ///< |horizontal part| / |E_B|
};

/// The reference from a field E_B (invalid for a zero or non-finite one, or a vertical field).
MagReference mag_reference(const Vec3& field_earth);

/// One auto segment's running state.
struct MagGateState {
  bool used = false;               ///< decision of the last sample
  double consistent_time = 0.0;    ///< s the field has been consistent while withheld
  double heading = 0.0;            ///< smoothed heading deviation from the reference, rad
  double dip = 0.0;                ///< smoothed dip deviation, rad
  double norm = 0.0;               ///< smoothed relative norm deviation, 1
  double var_heading = 0.0;        ///< the filter's heading variance (Earth Y), rad^2
  double var_tilt = 0.0;           ///< the filter's mean tilt variance (Earth X, Z), rad^2
  double since_covariance = -1.0;  ///< s until the covariance is read (<0: read now)
  bool started = false;            ///< the smoothing has its first sample
  // The heading-consistency test.
  Vec3 last_mag = Vec3(kMissing, kMissing, kMissing);  ///< the last finite field sample, S_B
  double drift = 0.0;           ///< windowed sum of the field's heading changes, rad
  double drift_smoothed = 0.0;  ///< the same smoothed over smooth_time, rad
  double drift_sigma = 0.0;     ///< its standard deviation for a homogeneous field, rad
  bool consistent = true;       ///< the last decision of the consistency test
  // Re-acquisition.
  bool lost = false;       ///< the orientation is too uncertain for the reference tests
  double lost_used = 0.0;  ///< s the field has been used while lost
  std::size_t losses = 0;  ///< times the segment was lost (diagnostics, tests)
};

/// Marks the segment lost (its filter restarted, its sensor came back after a gap): the field
/// is re-acquired as described in the header comment. No allocation.
void mag_gate_lose(MagGateState* state);

/// Tests one field sample, `field_earth` = the segment-frame sample rotated to Earth with the
/// prior orientation E_q (the last posterior advanced by this sample's rate, advance()), and
/// updates `state`; returns whether the sample may be handed to the filter: inside the gates
/// and consistent (state->consistent, from mag_consistency_update() of the same sample), or,
/// while the segment is lost (re-acquisition, header comment), with a norm inside the norm gate.
/// A non-finite sample leaves the state unchanged (returns false: there is nothing to hand on).
/// No allocation.
bool mag_gate_update(const MagGateSettings& s, const MagReference& ref, const Vec3& field_earth,
                     double dt, MagGateState* state);

/// The heading-consistency test of one sample: `q_post` is the segment's last posterior (after
/// the constraints and any heading shift), `field_earth` this sample `mag` (segment frame)
/// rotated to Earth with q_post advanced by this sample's rate without the bias (the prior of
/// mag_gate_update()). The heading change of the field in Earth from the last sample (seen with
/// q_post) to this one is what the gyroscope does not explain; its windowed sum is tested
/// against its standard deviation, with the filter's tilt variance state->var_tilt. Sets and
/// returns state->consistent (true while there is no history yet). No allocation.
bool mag_consistency_update(const MagGateSettings& s, const MagReference& ref, const Quat& q_post,
                            const Vec3& field_earth, const Vec3& mag, double dt,
                            MagGateState* state);

/// The angle about Earth +Y that turns the horizontal part of `a` onto that of `b`, rad.
double horizontal_turn(const Vec3& a, const Vec3& b);

/// Whether a start-up field `field_earth` (Earth frame, rotated with the start-up orientation)
/// agrees with the reference to the level of the sensors' calibration (`gate_sigmas` x
/// `scale_std` in heading, dip and relative norm: 3.4 deg, 6 %). Such a field is kept as the
/// filter's Earth field (it carries the segment's own sensor errors); one farther off was bent
/// where the segment stood, or the segment's start-up heading is not the common one (toe-out),
/// and the reference replaces it.
bool mag_startup_consistent(const MagGateSettings& s, const MagReference& ref,
                            const Vec3& field_earth);

/// The prior orientation: E_q advanced by the segment-frame rate `gyr` over dt (first order).
Quat advance(const Quat& q, const Vec3& gyr, double dt);

}  // namespace kinfuse::core
