// The joint-centre check of the input check (input_check.hpp): two IMUs on the segments either
// side of a joint see one joint centre, so the specific force moved from each IMU to the centre,
// s = f + K o with K = [dw/dt]x + [w]x[w]x and o the IMU -> centre vector in the IMU frame, has
// the same norm from both sides at every instant (the constraint Seel, Raisch & Schauer 2014 use
// to identify joint positions: |s_p| - |s_d| = 0, frame-free). Over blocks of 0.05 s (the block
// means of f, dw/dt and w w^T) a Gauss-Newton step from the described lever arms fits both
// vectors and a scale of dw/dt, and the cost left after the fit is the evidence:
//  * handedness: one axis of an accelerometer or gyroscope negated (the sign flipped) moves the
//    cross term between f and K o, which no lever arm absorbs. Each hypothesis (as recorded; each
//    axis of an IMU's accelerometer or gyroscope negated back) has its own fit; a flipped axis
//    leaves several times more of the residual than the same data with that axis negated back;
//  * the time column: dw/dt comes from the time column while the centripetal term w x (w x o)
//    and the accelerometer do not, so a time column c times the data's steps makes the fitted
//    scale of dw/dt c (the tangential term's share against the centripetal one); the scale is
//    shared by every joint (each joint's lever arms eliminated first).
// Fixed memory, sized at construction; no allocation per frame.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "kinfuse/types.hpp"

namespace kinfuse::core::eval {

class JointCentreCheck {
 public:
  /// A joint seen by two IMUs: layout indices of the IMUs of its proximal and distal segments and
  /// each IMU -> joint-centre vector in that IMU's frame, m (the description's `points` rotated by
  /// the segment's q_si^-1).
  struct JointIn {
    std::string name;
    std::size_t proximal_imu = 0, distal_imu = 0;
    Vec3 o_proximal = Vec3::Zero(), o_distal = Vec3::Zero();
  };
  /// Hypotheses of an IMU's axes: 0 as recorded, 1-3 the accelerometer's x, y, z negated back,
  /// 4-6 the gyroscope's x, y, z negated back.
  static constexpr int kHypotheses = 7;
  /// Blocks a joint needs (0.05 s each while one of its segments moves) before it is judged.
  static constexpr std::size_t kMinBlocks = 400;

  JointCentreCheck(std::vector<JointIn> joints, std::size_t imus);

  /// One frame, in time order (Frame::imus in layout order). No allocation.
  void add(const Frame& frame);

  std::size_t joints() const { return joints_.size(); }
  const JointIn& joint(std::size_t j) const { return joints_[j].in; }
  /// Blocks joint j has summed (both IMUs complete, a segment moving).
  std::size_t blocks(std::size_t j) const { return joints_[j].combos[0].n; }
  /// The mean squared residual of |s_p| - |s_d| per block, (m/s^2)^2, left after the fit with
  /// hypothesis h applied to the IMU's data, summed over the judged joints of layout IMU `imu`;
  /// NaN when none of its joints has kMinBlocks.
  double cost(std::size_t imu, int h) const;
  /// The joints of layout IMU `imu` that are judged, comma-separated.
  std::string joints_of(std::size_t imu) const;
  /// The blocks summed over those joints.
  std::size_t blocks_of(std::size_t imu) const;
  /// The fitted scale of dw/dt of joint j (the time column's steps over the data's, 1 when
  /// right), NaN when not judged.
  double time_scale(std::size_t j) const;
  /// The scale shared by every judged joint; NaN when fewer than two are judged.
  double time_scale() const;

 private:
  using Vec7 = Eigen::Matrix<double, 7, 1>;
  using Mat7 = Eigen::Matrix<double, 7, 7>;
  /// The normal equations of the linearized residual e + J d, d = (do_p, do_d, ds).
  struct Normal {
    Mat7 h = Mat7::Zero();
    Vec7 g = Vec7::Zero();
    double ee = 0.0;
    std::size_t n = 0;
    double cost() const;  // mean residual left after the fit (ridge on the lever arms)
  };
  /// Combination c: 0 as recorded; 1-6 hypothesis c on the proximal IMU; 7-12 c - 6 on the distal.
  static constexpr int kCombos = 13;
  struct Joint {
    JointIn in;
    std::array<Normal, kCombos> combos{};
  };
  struct Imu {
    Vec3 sum_acc = Vec3::Zero();
    Mat3 sum_ww = Mat3::Zero();
    std::size_t n = 0;
    bool complete = true;  // no missing sample in the block
    Vec3 w_first = Vec3::Zero(), w_last = Vec3::Zero();
    double t_first = 0.0, t_last = 0.0;
    // the block's means: specific force, dw/dt, [w]x[w]x = mean(w w^T) - mean|w|^2 I
    bool valid = false;
    Vec3 f = Vec3::Zero(), alpha = Vec3::Zero();
    Mat3 ww = Mat3::Zero();
  };
  void close_block();
  void add_joint(Joint& j) const;

  std::vector<Joint> joints_;
  std::vector<Imu> imus_;
  double block_start_ = 0.0, t_prev_ = 0.0;
  bool first_ = true;
};

}  // namespace kinfuse::core::eval
