// Foot contact from a foot IMU alone: a zero-velocity detector and the rocker phases of stance.
//
// Inputs per sample, in the foot segment frame (ISB: X anterior, Y up, Z to the right on both
// feet, so +omega_Z turns the toes up): the angular rate S_omega and the specific force S_a.
//
// Zero velocity (foot flat): the SHOE detector of Skog, Handel, Nilsson and Rantakokko (2010),
//   T = 1/W sum_window ( |a_k - g a_mean/|a_mean||^2 / sigma_a^2 + |omega_k|^2 / sigma_w^2 ),
// still when T < gamma. A walking foot flat on the floor is not at rest to the sensor's noise
// (the shoe rolls, the foot pronates, the shank pulls), so sigma_a and sigma_w are the motion a
// flat foot allows, `zv_acc` and `zv_rate`, combined with the sensor noise; gamma = `zv_threshold`.
//
// The stance phases (the rockers of Perry's gait phases) from the sagittal rate omega_Z:
// - swing: the foot swings forward, omega_Z > `swing_rate`, for at least `min_swing` since the
//   foot left the ground;
// - heel strike: after a swing the foot reaches its greatest pitch (omega_Z falls through 0) and
//   the heel rocker plantarflexes it onto the floor (omega_Z down to a peak below -`rocker_rate`);
//   heel strike is the instant omega_Z passes half that peak (the half-maximum onset of the
//   heel-rocker rotation), found once omega_Z is back above half the peak (tens of ms later);
// - foot flat: zero velocity; the contact point rolls from the heel to the forefoot over the foot
//   flat's expected length (the previous one of this foot);
// - heel off: zero velocity ends with the foot plantarflexing (omega_Z < -`rocker_rate`): the
//   forefoot rocker, contact at the forefoot;
// - toe off: the push-off rotation peaks and the foot swings; the toe leaves the ground at the
//   largest specific force |S_a| (the toe's last thrust) between the push-off's peak rate and
//   the return of omega_Z through 0. The foot is no longer in contact once the push-off's rate
//   has fallen back to half its peak (the root must not stay on a foot that is leaving).
// A foot that comes to rest (zero velocity for `zv_window`) after at least `min_swing` of swing
// without a heel rocker (a flat-footed step, standing down) is in contact from the start of that
// rest. Contacts shorter than `min_stance` give no toe-off event.
// update() allocates nothing (fixed-size buffers).
#pragma once

#include <array>
#include <cstddef>

#include "kinfuse/params.hpp"
#include "kinfuse/types.hpp"

namespace kinfuse::switching {

/// The detector's settings (physical units; see the file comment).
struct FootContactSettings {
  double zv_window = 0.05;     ///< SHOE window W, s
  double zv_acc = 1.5;         ///< specific-force deviation a flat foot allows, m/s^2
  double zv_rate = 1.0;        ///< angular rate a flat foot allows, rad/s
  double zv_threshold = 1.0;   ///< gamma: still when T < gamma
  double acc_noise = 0.05;     ///< accelerometer white noise, m/s^2
  double gyr_noise = 0.01;     ///< gyroscope white noise, rad/s
  double swing_rate = 1.5;     ///< forward pitch rate that marks a swing, rad/s
  double rocker_rate = 0.8;    ///< pitch rate of the heel rocker and the push-off, rad/s
  double min_swing = 0.2;      ///< shortest swing, s
  double min_stance = 0.15;    ///< shortest contact that gives a toe-off, s
  Vec3 heel{-0.03, 0.0, 0.0};  ///< contact point at heel strike, foot frame (as a COP), m
  Vec3 ball{0.14, 0.0, 0.0};   ///< contact point at heel off (forefoot), foot frame, m
};

/// The settings' parameter declarations (shared by the policy) and reading them back.
std::vector<ParamSpec> foot_contact_parameters();
FootContactSettings foot_contact_settings(const Params& params, const char* owner);

/// Where the foot is in its cycle.
enum class FootPhase { kSwing, kHeelRocker, kFootFlat, kForefoot };

/// The detector of one foot.
class FootContactDetector {
 public:
  FootContactDetector() = default;
  explicit FootContactDetector(const FootContactSettings& settings) : s_(settings) {}
  /// Back to the start: the foot standing (in contact, foot flat), no events.
  void reset();
  /// One sample at time t (dt since the previous one, s); NaN samples keep the state.
  void update(double t, double dt, const Vec3& gyr, const Vec3& acc);

  /// On the ground (heel strike to the push-off's rate peak).
  bool in_contact() const { return phase_ != FootPhase::kSwing; }
  FootPhase phase() const { return phase_; }
  /// The SHOE test of the last sample (foot flat).
  bool still() const { return still_; }
  /// The SHOE statistic T of the last sample (NaN until the window is full).
  double statistic() const { return statistic_; }
  /// Times of the latest heel strike and toe-off, s (NaN: none yet).
  double heel_strike_t() const { return heel_strike_t_; }
  double toe_off_t() const { return toe_off_t_; }
  /// Heel strikes and toe-offs found so far.
  std::size_t heel_strikes() const { return heel_strikes_; }
  std::size_t toe_offs() const { return toe_offs_; }
  /// The contact point now (foot frame, as a COP; meaningful in contact).
  Vec3 contact_point() const;

 private:
  static constexpr std::size_t kRing = 256;  // samples of the SHOE window / heel-rocker search
  void start_contact(double t_event, FootPhase phase);
  void end_contact(double t);
  void emit_toe_off(double t_event);
  bool shoe(const Vec3& gyr, const Vec3& acc);

  FootContactSettings s_;
  FootPhase phase_ = FootPhase::kFootFlat;
  // SHOE window (ring of the last samples)
  std::array<Vec3, kRing> win_gyr_{}, win_acc_{};
  std::size_t win_count_ = 0, win_next_ = 0;
  double dt_mean_ = 0.0;
  bool still_ = false;
  double still_since_ = kMissing;  // first time of the current still run
  double statistic_ = kMissing;
  double t_ = kMissing;
  // swing
  double left_ground_t_ = kMissing;  // when contact ended
  bool swing_seen_ = false;
  bool pitch_fell_ = false;                    // omega_Z fell through 0 after the swing
  double rocker_peak_ = 0.0;                   // most negative omega_Z of the heel rocker
  std::array<double, kRing> hr_t_{}, hr_w_{};  // omega_Z since the fall through 0
  std::size_t hr_count_ = 0;
  // contact
  double contact_since_ = kMissing;
  double flat_since_ = kMissing;
  double flat_expected_ = 0.3;
  double push_peak_ = 0.0;    // most negative omega_Z in the forefoot rocker
  bool rocker_done_ = false;  // the heel rocker's rate has settled (towards foot flat)
  bool to_pending_ = false;   // left the ground, the toe-off instant not yet placed
  double push_acc_max_ = 0.0, push_acc_t_ = kMissing;
  bool long_enough_ = false;  // the contact lasted min_stance
  // events
  double heel_strike_t_ = kMissing, toe_off_t_ = kMissing;
  std::size_t heel_strikes_ = 0, toe_offs_ = 0;
};

}  // namespace kinfuse::switching
