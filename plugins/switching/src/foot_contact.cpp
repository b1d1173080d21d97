// Foot contact from a foot IMU (foot_contact.hpp).
#include "kinfuse_switching/foot_contact.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "kinfuse/errors.hpp"

namespace kinfuse::switching {

std::vector<ParamSpec> foot_contact_parameters() {
  const FootContactSettings d;
  return {
      param_double("zv_window", d.zv_window, "s", 0.005, 1.0,
                   "window of the zero-velocity (SHOE) test of each foot"),
      param_double("zv_acc", d.zv_acc, "m/s^2", 0.01, 20.0,
                   "specific-force deviation from gravity a foot flat on the floor allows"),
      param_double("zv_rate", d.zv_rate, "rad/s", 0.01, 20.0,
                   "angular rate a foot flat on the floor allows"),
      param_double("zv_threshold", d.zv_threshold, "1", 0.01, 100.0,
                   "SHOE threshold gamma: the foot is flat while the statistic is below it"),
      param_double("acc_noise", d.acc_noise, "m/s^2", 0.0, 5.0,
                   "accelerometer white noise (added to zv_acc in quadrature)"),
      param_double("gyr_noise", d.gyr_noise, "rad/s", 0.0, 1.0,
                   "gyroscope white noise (added to zv_rate in quadrature)"),
      param_double("swing_rate", d.swing_rate, "rad/s", 0.1, 20.0,
                   "forward pitch rate (toes up, +Z) that marks a swinging foot"),
      param_double("rocker_rate", d.rocker_rate, "rad/s", 0.05, 20.0,
                   "plantarflexion rate of the heel rocker and of the push-off"),
      param_double("min_swing", d.min_swing, "s", 0.0, 2.0,
                   "shortest swing: no heel strike sooner after leaving the ground"),
      param_double("min_stance", d.min_stance, "s", 0.0, 2.0,
                   "shortest contact that counts as a stance (gives a toe-off event)"),
      param_vec3("heel_point", d.heel, "m",
                 "contact point at heel strike, foot frame as an insole COP (X and Z used)"),
      param_vec3("ball_point", d.ball, "m",
                 "contact point from heel off to toe off (forefoot), foot frame as a COP"),
  };
}

FootContactSettings foot_contact_settings(const Params& params, const char* owner) {
  FootContactSettings s;
  s.zv_window = params.get_double("zv_window");
  s.zv_acc = params.get_double("zv_acc");
  s.zv_rate = params.get_double("zv_rate");
  s.zv_threshold = params.get_double("zv_threshold");
  s.acc_noise = params.get_double("acc_noise");
  s.gyr_noise = params.get_double("gyr_noise");
  s.swing_rate = params.get_double("swing_rate");
  s.rocker_rate = params.get_double("rocker_rate");
  s.min_swing = params.get_double("min_swing");
  s.min_stance = params.get_double("min_stance");
  s.heel = params.get_vec3("heel_point");
  s.ball = params.get_vec3("ball_point");
  if (!s.heel.allFinite() || !s.ball.allFinite()) {
    throw ParameterError("heel_point",
                         std::string(owner) + ": heel_point and ball_point must be finite");
  }
  return s;
}

void FootContactDetector::reset() {
  *this = FootContactDetector(s_);
}

bool FootContactDetector::shoe(const Vec3& gyr, const Vec3& acc) {
  win_gyr_[win_next_] = gyr;
  win_acc_[win_next_] = acc;
  win_next_ = (win_next_ + 1) % kRing;
  if (win_count_ < kRing) ++win_count_;
  const double dt = dt_mean_ > 0.0 ? dt_mean_ : 0.01;
  const auto w = static_cast<std::size_t>(
      std::clamp(std::lround(s_.zv_window / dt), 1L, static_cast<long>(kRing)));
  if (win_count_ < w) {
    statistic_ = kMissing;
    return false;
  }
  Vec3 mean = Vec3::Zero();
  for (std::size_t k = 0; k < w; ++k) mean += win_acc_[(win_next_ + kRing - 1 - k) % kRing];
  mean /= static_cast<double>(w);
  const double var_a = s_.zv_acc * s_.zv_acc + s_.acc_noise * s_.acc_noise;
  const double var_w = s_.zv_rate * s_.zv_rate + s_.gyr_noise * s_.gyr_noise;
  const Vec3 g_dir = mean.norm() > 0.0 ? Vec3(mean.normalized() * kGravity) : Vec3::Zero();
  double sum = 0.0;
  for (std::size_t k = 0; k < w; ++k) {
    const std::size_t i = (win_next_ + kRing - 1 - k) % kRing;
    sum += (win_acc_[i] - g_dir).squaredNorm() / var_a + win_gyr_[i].squaredNorm() / var_w;
  }
  statistic_ = sum / static_cast<double>(w);
  return statistic_ < s_.zv_threshold;
}

void FootContactDetector::start_contact(double t_event, FootPhase phase) {
  phase_ = phase;
  contact_since_ = t_event;
  heel_strike_t_ = t_event;
  ++heel_strikes_;
  rocker_done_ = false;
  push_peak_ = 0.0;
  if (phase == FootPhase::kFootFlat) flat_since_ = t_event;
}

void FootContactDetector::end_contact(double t) {
  long_enough_ = !std::isfinite(contact_since_) || t - contact_since_ >= s_.min_stance;
  phase_ = FootPhase::kSwing;
  left_ground_t_ = t;
  swing_seen_ = false;
  pitch_fell_ = false;
  to_pending_ = true;
}

void FootContactDetector::emit_toe_off(double t_event) {
  to_pending_ = false;
  if (!long_enough_) return;
  toe_off_t_ = t_event;
  ++toe_offs_;
}

void FootContactDetector::update(double t, double dt, const Vec3& gyr, const Vec3& acc) {
  if (!all_finite(gyr) || !all_finite(acc) || !(dt > 0.0) || !std::isfinite(t)) return;
  dt_mean_ = dt_mean_ > 0.0 ? dt_mean_ + 0.05 * (dt - dt_mean_) : dt;
  t_ = t;
  const bool was_still = still_;
  still_ = shoe(gyr, acc);
  if (still_ && !was_still) still_since_ = t;
  if (!std::isfinite(flat_since_)) flat_since_ = t;
  const double wz = gyr.z();
  const double an = acc.norm();
  switch (phase_) {
    case FootPhase::kSwing: {
      if (to_pending_) {
        if (an > push_acc_max_) {
          push_acc_max_ = an;
          push_acc_t_ = t;
        }
        if (wz >= 0.0) emit_toe_off(push_acc_t_);
      }
      const double swing_for = t - left_ground_t_;
      if (wz > s_.swing_rate) swing_seen_ = true;
      if (swing_seen_ && !to_pending_) {
        if (!pitch_fell_ && wz < 0.0) {
          pitch_fell_ = true;
          hr_count_ = 0;
          rocker_peak_ = 0.0;
        }
        if (pitch_fell_) {
          if (hr_count_ < kRing) {
            hr_t_[hr_count_] = t;
            hr_w_[hr_count_] = wz;
            ++hr_count_;
          }
          rocker_peak_ = std::min(rocker_peak_, wz);
          if (wz > 0.0) {
            pitch_fell_ = false;  // rose again without a heel rocker: wait for the next fall
          } else if (rocker_peak_ < -s_.rocker_rate && wz > 0.5 * rocker_peak_ &&
                     swing_for >= s_.min_swing) {
            // The heel rocker's peak is past: heel strike where omega_Z passed half of it.
            const double half = 0.5 * rocker_peak_;
            double t_hs = hr_t_[0];
            for (std::size_t k = 1; k < hr_count_; ++k) {
              if (hr_w_[k] > half) continue;
              const double f = (half - hr_w_[k - 1]) / (hr_w_[k] - hr_w_[k - 1]);
              t_hs = hr_t_[k - 1] + std::clamp(f, 0.0, 1.0) * (hr_t_[k] - hr_t_[k - 1]);
              break;
            }
            start_contact(std::max(t_hs, left_ground_t_), FootPhase::kHeelRocker);
            break;
          }
        }
      }
      if (still_ && swing_for >= s_.min_swing && std::isfinite(still_since_) &&
          t - still_since_ + 1e-9 >= s_.zv_window) {
        // At rest without a heel rocker (a flat-footed step, a stop): in contact since the rest
        // began.
        if (to_pending_) emit_toe_off(push_acc_t_);
        start_contact(std::max(still_since_, left_ground_t_), FootPhase::kFootFlat);
      }
      break;
    }
    case FootPhase::kHeelRocker:
      if (still_) {
        phase_ = FootPhase::kFootFlat;
        flat_since_ = t;
      } else if (wz > -0.5 * s_.rocker_rate) {
        rocker_done_ = true;
      } else if (rocker_done_ && wz < -s_.rocker_rate) {
        phase_ = FootPhase::kForefoot;  // no foot flat (a fast or forefoot stance): push-off
        push_peak_ = wz;
        push_acc_max_ = an;
        push_acc_t_ = t;
      }
      if (phase_ == FootPhase::kHeelRocker && wz > s_.swing_rate) end_contact(t);  // lifted
      break;
    case FootPhase::kFootFlat:
      if (!still_ && wz < -s_.rocker_rate) {
        phase_ = FootPhase::kForefoot;  // heel off
        const double flat = t - flat_since_;
        if (flat > 0.05 && flat < 2.0) flat_expected_ = flat;
        push_peak_ = wz;
        push_acc_max_ = an;
        push_acc_t_ = t;
      } else if (!still_ && wz > s_.swing_rate) {
        end_contact(t);  // lifted without a push-off (a step to the side, a stumble)
        emit_toe_off(t);
      }
      break;
    case FootPhase::kForefoot:
      if (wz < push_peak_) {
        // The toe leaves after the push-off's peak rate: its largest |a| from there on.
        push_peak_ = wz;
        push_acc_max_ = an;
        push_acc_t_ = t;
      } else if (an > push_acc_max_) {
        push_acc_max_ = an;
        push_acc_t_ = t;
      }
      if (still_) {
        phase_ = FootPhase::kFootFlat;  // put down again
        flat_since_ = t;
        break;
      }
      if (push_peak_ < -s_.rocker_rate && wz > 0.5 * push_peak_) {
        end_contact(t);  // the push-off's peak is past: the foot is leaving
        if (wz >= 0.0) emit_toe_off(push_acc_t_);
      }
      break;
  }
}

Vec3 FootContactDetector::contact_point() const {
  switch (phase_) {
    case FootPhase::kHeelRocker:
      return s_.heel;
    case FootPhase::kFootFlat: {
      const double f = std::isfinite(t_) && std::isfinite(flat_since_)
                           ? std::clamp((t_ - flat_since_) / flat_expected_, 0.0, 1.0)
                           : 0.5;
      return s_.heel + f * (s_.ball - s_.heel);
    }
    case FootPhase::kForefoot:
    case FootPhase::kSwing:
      return s_.ball;
  }
  return s_.ball;
}

}  // namespace kinfuse::switching
