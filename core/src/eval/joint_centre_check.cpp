// The joint-centre check of the input check (joint_centre_check.hpp).
#include "kinfuse_core/eval/joint_centre_check.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>

namespace kinfuse::core::eval {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kBlockS = 0.05;  // s, the blocks' length: wobble of 12-25 Hz averages out
constexpr double kGapS = 0.5;     // s, a longer step starts afresh
constexpr double kMoving = 1.0;   // 1/s^2, |K| of a moving segment (standing: below 0.2)
constexpr double kMinNorm = 0.5;  // m/s^2, |s| below it: no direction to take the norm along
// Ridge of the fit, per block: on the lever arms (m/s^2)^2 per m^2, so a direction the motion
// does not see (along a hinge's axis) stays at the described value; on the scale of dw/dt.
constexpr double kRidgeLever = 1e-3;
constexpr double kRidgeScale = 1e-6;

Mat3 skew(const Vec3& v) {
  Mat3 m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

/// A block's means under hypothesis h (0 as recorded, 1-3 accelerometer axis negated, 4-6
/// gyroscope axis negated: dw/dt's component and the axis's row and column of w w^T).
struct Moved {
  Vec3 f;
  Mat3 a, c;  // [dw/dt]x and [w]x[w]x
};

Moved hypothesis(const Vec3& f, const Vec3& alpha, const Mat3& ww, int h) {
  Moved m{f, Mat3::Zero(), ww};
  Vec3 al = alpha;
  if (h >= 1 && h <= 3) m.f[h - 1] = -m.f[h - 1];
  if (h >= 4) {
    const int k = h - 4;
    al[k] = -al[k];
    m.c.row(k) = -m.c.row(k);
    m.c.col(k) = -m.c.col(k);  // the diagonal entry is negated twice: unchanged
  }
  m.a = skew(al);
  return m;
}

Eigen::Matrix<double, 7, 7> ridge(std::size_t n) {
  Eigen::Matrix<double, 7, 7> r = Eigen::Matrix<double, 7, 7>::Zero();
  const double dn = static_cast<double>(n);
  for (int k = 0; k < 6; ++k) r(k, k) = kRidgeLever * dn;
  r(6, 6) = kRidgeScale * dn;
  return r;
}

}  // namespace

double JointCentreCheck::Normal::cost() const {
  if (n == 0) return kNaN;
  const Vec7 x = (h + ridge(n)).ldlt().solve(g);
  return std::max(0.0, (ee - g.dot(x)) / static_cast<double>(n));
}

JointCentreCheck::JointCentreCheck(std::vector<JointIn> joints, std::size_t imus) {
  joints_.reserve(joints.size());
  for (JointIn& j : joints) {
    Joint joint;
    joint.in = std::move(j);
    joints_.push_back(std::move(joint));
  }
  imus_.resize(imus);
}

void JointCentreCheck::add(const Frame& frame) {
  const double dt = first_ ? 0.0 : frame.t - t_prev_;
  const bool gap = !first_ && !(dt > 0.0 && dt <= kGapS);
  if (first_) block_start_ = frame.t;
  if (!first_ && (gap || frame.t - block_start_ >= kBlockS)) {
    close_block();
    block_start_ = frame.t;
  }
  first_ = false;
  t_prev_ = frame.t;
  for (std::size_t i = 0; i < imus_.size() && i < frame.imus.size(); ++i) {
    const ImuSample& s = frame.imus[i];
    if (!s.fresh) continue;  // a repeated sample: nothing new
    Imu& m = imus_[i];
    if (!s.gyr.allFinite() || !s.acc.allFinite()) {
      m.complete = false;
      continue;
    }
    if (m.n == 0) m.w_first = s.gyr, m.t_first = frame.t;
    m.sum_acc += s.acc;
    m.sum_ww.noalias() += s.gyr * s.gyr.transpose();
    ++m.n;
    m.w_last = s.gyr;
    m.t_last = frame.t;
  }
}

void JointCentreCheck::close_block() {
  for (Imu& m : imus_) {
    // dw/dt from the block's first to its last sample: centred on the block like the means.
    m.valid = m.complete && m.n >= 3 && m.t_last > m.t_first;
    if (m.valid) {
      const double n = static_cast<double>(m.n);
      m.f = m.sum_acc / n;
      m.alpha = (m.w_last - m.w_first) / (m.t_last - m.t_first);
      const Mat3 mean_ww = m.sum_ww / n;
      m.ww = mean_ww - mean_ww.trace() * Mat3::Identity();
    }
    m.sum_acc.setZero();
    m.sum_ww.setZero();
    m.n = 0;
    m.complete = true;
  }
  for (Joint& j : joints_) add_joint(j);
}

void JointCentreCheck::add_joint(Joint& j) const {
  const Imu& p = imus_[j.in.proximal_imu];
  const Imu& d = imus_[j.in.distal_imu];
  if (!p.valid || !d.valid) return;
  if ((skew(p.alpha) + p.ww).norm() < kMoving && (skew(d.alpha) + d.ww).norm() < kMoving) return;
  const Vec3& op = j.in.o_proximal;
  const Vec3& od = j.in.o_distal;
  for (int c = 0; c < kCombos; ++c) {
    const int hp = c >= 1 && c <= 6 ? c : 0;
    const int hd = c >= 7 ? c - 6 : 0;
    const Moved mp = hypothesis(p.f, p.alpha, p.ww, hp);
    const Moved md = hypothesis(d.f, d.alpha, d.ww, hd);
    const Mat3 kp = mp.a + mp.c, kd = md.a + md.c;
    const Vec3 sp = mp.f + kp * op, sd = md.f + kd * od;
    const double np = sp.norm(), nd = sd.norm();
    if (np < kMinNorm || nd < kMinNorm) continue;
    const Vec3 up = sp / np, ud = sd / nd;
    const double e = np - nd;
    Vec7 jac;
    jac.head<3>() = kp.transpose() * up;
    jac.segment<3>(3) = -(kd.transpose() * ud);
    jac(6) = up.dot(mp.a * op) - ud.dot(md.a * od);
    Normal& nrm = j.combos[static_cast<std::size_t>(c)];
    nrm.h.noalias() += jac * jac.transpose();
    nrm.g += e * jac;
    nrm.ee += e * e;
    ++nrm.n;
  }
}

double JointCentreCheck::cost(std::size_t imu, int h) const {
  if (h < 0 || h >= kHypotheses) return kNaN;
  double sum = 0.0;
  bool any = false;
  for (const Joint& j : joints_) {
    if (j.combos[0].n < kMinBlocks) continue;
    int c = -1;
    if (j.in.proximal_imu == imu) c = h;
    if (j.in.distal_imu == imu) c = h == 0 ? 0 : h + 6;
    if (c < 0) continue;
    sum += j.combos[static_cast<std::size_t>(c)].cost();
    any = true;
  }
  return any ? sum : kNaN;
}

std::string JointCentreCheck::joints_of(std::size_t imu) const {
  std::string out;
  for (const Joint& j : joints_)
    if (j.combos[0].n >= kMinBlocks && (j.in.proximal_imu == imu || j.in.distal_imu == imu))
      out += (out.empty() ? "" : ", ") + j.in.name;
  return out;
}

std::size_t JointCentreCheck::blocks_of(std::size_t imu) const {
  std::size_t n = 0;
  for (const Joint& j : joints_)
    if (j.combos[0].n >= kMinBlocks && (j.in.proximal_imu == imu || j.in.distal_imu == imu))
      n += j.combos[0].n;
  return n;
}

double JointCentreCheck::time_scale(std::size_t j) const {
  const Normal& nrm = joints_[j].combos[0];
  if (nrm.n < kMinBlocks) return kNaN;
  const Vec7 x = (nrm.h + ridge(nrm.n)).ldlt().solve(nrm.g);
  return 1.0 - x(6);
}

double JointCentreCheck::time_scale() const {
  // Each joint's lever arms eliminated (Schur complement), the scale's information summed.
  double info = 0.0, grad = 0.0;
  std::size_t judged = 0;
  for (const Joint& j : joints_) {
    const Normal& nrm = j.combos[0];
    if (nrm.n < kMinBlocks) continue;
    const Mat7 h = nrm.h + ridge(nrm.n);
    const Eigen::Matrix<double, 6, 1> hos = h.block<6, 1>(0, 6);
    const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> hoo(h.block<6, 6>(0, 0));
    info += h(6, 6) - hos.dot(hoo.solve(hos));
    grad += nrm.g(6) - hos.dot(hoo.solve(nrm.g.head<6>()));
    ++judged;
  }
  return judged >= 2 && info > 0.0 ? 1.0 - grad / info : kNaN;
}

}  // namespace kinfuse::core::eval
