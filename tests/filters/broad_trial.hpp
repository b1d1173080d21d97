// Test and evaluation support: a BROAD single-IMU trial (../shared/data/broad, wide CSV with
// optical reference) run through one Filter exactly as the chain runs a free segment
// (configs/single_segment.yaml: still-period means over the first second for eqs 12-13, every
// sample stepped from the first, a1 unknown, r1 = 0), scored as `kinfuse compare` scores it:
// one constant world rotation removed (quaternion average of q_ref q_est* after the first 2 s),
// then the median angle between reference and aligned estimate over every sample with a valid
// reference, and the median inclination error (angle between the reference and the aligned
// estimated vertical, in the sensor frame).
#pragma once

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>
#include "kinfuse/filter.hpp"
#include "kinfuse/kinematics.hpp"

namespace kinfuse::filters::testing {

/// One BROAD recording: time, IMU samples and the optical reference (q_WS, ENU world).
struct BroadTrial {
  std::vector<double> t;
  std::vector<Vec3> gyr, acc, mag;
  std::vector<Quat> ref;  ///< NaN coefficients where the optical reference is missing
};

/// Reads `path` (the CSV columns of ../shared/data/broad/README.md); throws on a missing column.
inline BroadTrial load_broad_trial(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  std::string line;
  std::getline(in, line);
  std::map<std::string, int> col;
  {
    std::stringstream ss(line);
    std::string name;
    int i = 0;
    while (std::getline(ss, name, ',')) col[name] = i++;
  }
  auto index = [&](const std::string& n) {
    const auto it = col.find(n);
    if (it == col.end()) throw std::runtime_error(path + ": no column " + n);
    return it->second;
  };
  const int it = index("t_s");
  const int ig = index("imu_gyr_x_rad_s"), ia = index("imu_acc_x_m_s2"), im = index("imu_mag_x_uT");
  const int iq = index("imu_ref_qw");
  BroadTrial trial;
  std::vector<double> v;
  while (std::getline(in, line)) {
    v.clear();
    const char* p = line.c_str();
    while (*p != '\0') {
      char* end = nullptr;
      const double x = std::strtod(p, &end);
      v.push_back(end == p ? std::nan("") : x);
      p = end;
      while (*p != '\0' && *p != ',') ++p;
      if (*p == ',') ++p;
    }
    if (v.size() < col.size()) continue;
    trial.t.push_back(v[it]);
    trial.gyr.emplace_back(v[ig], v[ig + 1], v[ig + 2]);
    trial.acc.emplace_back(v[ia], v[ia + 1], v[ia + 2]);
    trial.mag.emplace_back(v[im], v[im + 1], v[im + 2]);
    trial.ref.emplace_back(v[iq], v[iq + 1], v[iq + 2], v[iq + 3]);
  }
  return trial;
}

/// The path of a shared BROAD trial by file stem ("07_undisturbed_fast_rotation_B").
inline std::string broad_path(const std::string& stem) {
  return std::string(KINFUSE_SHARED_DIR) + "/data/broad/" + stem + ".csv";
}

/// The four shared BROAD trials.
inline const std::vector<std::string>& broad_trials() {
  static const std::vector<std::string> t = {
      "02_undisturbed_slow_rotation_B", "07_undisturbed_fast_rotation_B",
      "16_undisturbed_fast_translation_B", "30_disturbed_stationary_magnet_C"};
  return t;
}

/// Scores of one filter on one trial, degrees.
struct BroadScore {
  double median_deg = 0.0;              ///< whole orientation, after the world alignment
  double inclination_median_deg = 0.0;  ///< vertical direction only
  FilterFlags flags_seen;               ///< union of the diagnostics flags over the run
};

/// Runs `filter` over `trial` the way the chain runs a free segment and scores it.
inline BroadScore run_broad(Filter& filter, const BroadTrial& trial) {
  const std::size_t n = trial.t.size();
  StillPeriod still;
  Vec3 sa = Vec3::Zero(), sm = Vec3::Zero(), sg = Vec3::Zero();
  int count = 0;
  for (std::size_t i = 0; i < n && (i == 0 || trial.t[i] - trial.t[0] < 1.0); ++i) {
    sa += trial.acc[i];
    sm += trial.mag[i];
    sg += trial.gyr[i];
    ++count;
  }
  still.acc = sa / count;
  still.mag = sm / count;
  still.gyr = sg / count;
  still.duration = trial.t[static_cast<std::size_t>(count - 1)] - trial.t[0];
  filter.initialise(still);
  const double dt0 = (trial.t[static_cast<std::size_t>(count - 1)] - trial.t[0]) / (count - 1);
  std::vector<Quat> est(n);
  BroadScore score;
  for (std::size_t i = 0; i < n; ++i) {
    FilterInput in;
    in.dt = i == 0 ? dt0 : trial.t[i] - trial.t[i - 1];
    in.gyr = trial.gyr[i];
    in.acc = trial.acc[i];
    in.mag = trial.mag[i];
    in.a1_known = false;
    in.r1 = Vec3::Zero();
    const SegmentEstimate& e = filter.step(in);
    score.flags_seen |= e.diagnostics.flags;
    est[i] = e.q;
  }
  auto valid = [](const Quat& q) { return q.coeffs().allFinite() && q.coeffs().norm() > 1e-9; };
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    if (trial.t[i] < trial.t[0] + 2.0 || !valid(trial.ref[i])) continue;
    const Quat d = trial.ref[i].normalized() * est[i].normalized().conjugate();
    const Eigen::Vector4d v(d.w(), d.x(), d.y(), d.z());
    m += v * v.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(m);
  const Eigen::Vector4d a = eig.eigenvectors().col(3);
  const Quat q_we = Quat(a[0], a[1], a[2], a[3]).normalized();
  std::vector<double> err, inc;
  for (std::size_t i = 0; i < n; ++i) {
    if (!valid(trial.ref[i])) continue;
    const Quat qr = trial.ref[i].normalized();
    const Quat qe = q_we * est[i].normalized();
    err.push_back(angle_between(qr, qe) * 180.0 / M_PI);
    const Vec3 up_r = rotate_inverse(qr, Vec3::UnitZ());
    const Vec3 up_e = rotate_inverse(qe, Vec3::UnitZ());
    inc.push_back(std::acos(std::clamp(up_r.dot(up_e), -1.0, 1.0)) * 180.0 / M_PI);
  }
  auto med = [](std::vector<double> v) {
    const auto mid = v.begin() + static_cast<long>(v.size() / 2);
    std::nth_element(v.begin(), mid, v.end());
    return *mid;
  };
  score.median_deg = med(err);
  score.inclination_median_deg = med(inc);
  return score;
}

}  // namespace kinfuse::filters::testing
