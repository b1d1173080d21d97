// calibrate(): still period, hinge axes (Seel, Schauer, Raisch 2012), IMU places from the joint
// centres' accelerations (Seel 2012; Crabolu et al. 2017). See calibrate.hpp and
// docs/calibration.md.
#include "kinfuse_core/calibrate.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "../common/median.hpp"
#include "kinfuse/errors.hpp"
#include "kinfuse/kinematics.hpp"

namespace kinfuse::core::calib {

namespace {

constexpr double kRad2Deg = 180.0 / std::numbers::pi;

bool finite(const Vec3& v) {
  return v.allFinite();
}

std::string range_text(std::size_t a, std::size_t b) {
  return b > a ? std::to_string(a) + "-" + std::to_string(b - 1) : "none";
}

Mat3 skew(const Vec3& v) {
  Mat3 m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

/// An orthonormal pair spanning the plane normal to unit j.
void tangent_basis(const Vec3& j, Vec3& t1, Vec3& t2) {
  const Vec3 a = std::abs(j.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  t1 = j.cross(a).normalized();
  t2 = j.cross(t1);
}

/// The hinge fit of one joint: axes in the proximal and distal IMU frames.
struct HingeFit {
  bool ok = false;
  Vec3 jp = Vec3::UnitZ(), jd = Vec3::UnitZ();
  double residual = kMissing;  ///< rms of |wp x jp| - |wd x jd|, rad/s
  double flexion = kMissing;   ///< rms of the relative rate about the axis, rad/s
  double condition = kMissing;
};

/// Seel, Schauer, Raisch 2012: minimise sum (|wp x jp| - |wd x jd|)^2 over unit jp, jd
/// (Gauss-Newton on tangent-plane steps, renormalised).
HingeFit fit_hinge(const std::vector<Vec3>& wp, const std::vector<Vec3>& wd,
                   const std::vector<std::size_t>& use, Vec3 jp, Vec3 jd) {
  HingeFit f;
  jp.normalize();
  jd.normalize();
  double cond = kMissing;
  for (int it = 0; it < 30; ++it) {
    Vec3 p1, p2, d1, d2;
    tangent_basis(jp, p1, p2);
    tangent_basis(jd, d1, d2);
    Eigen::Matrix4d H = Eigen::Matrix4d::Zero();
    Eigen::Vector4d g = Eigen::Vector4d::Zero();
    for (std::size_t i : use) {
      const Vec3 cp = wp[i].cross(jp), cd = wd[i].cross(jd);
      const double np = cp.norm(), nd = cd.norm();
      if (np < 1e-9 || nd < 1e-9) continue;
      const double e = np - nd;
      const Vec3 gp = (cp / np).cross(wp[i]), gd = (cd / nd).cross(wd[i]);
      Eigen::Vector4d J(gp.dot(p1), gp.dot(p2), -gd.dot(d1), -gd.dot(d2));
      H += J * J.transpose();
      g += J * e;
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> es(H);
    const double lmax = es.eigenvalues().maxCoeff();
    if (!(lmax > 0.0)) return f;
    cond = std::sqrt(std::max(0.0, es.eigenvalues().minCoeff()) / lmax);
    const Eigen::Vector4d step = -(H + 1e-9 * lmax * Eigen::Matrix4d::Identity()).ldlt().solve(g);
    jp = (jp + step(0) * p1 + step(1) * p2).normalized();
    jd = (jd + step(2) * d1 + step(3) * d2).normalized();
    if (step.norm() < 1e-7) break;
  }
  // Relative sign: the two segments rotate together about the axis (positive correlation).
  double corr = 0.0;
  for (std::size_t i : use) corr += wp[i].dot(jp) * wd[i].dot(jd);
  if (corr < 0.0) jd = -jd;
  double se = 0.0, sf = 0.0;
  std::size_t n = 0;
  for (std::size_t i : use) {
    const double e = wp[i].cross(jp).norm() - wd[i].cross(jd).norm();
    const double r = wd[i].dot(jd) - wp[i].dot(jp);
    se += e * e;
    sf += r * r;
    ++n;
  }
  if (n == 0) return f;
  f.ok = true;
  f.jp = jp;
  f.jd = jd;
  f.residual = std::sqrt(se / n);
  f.flexion = std::sqrt(sf / n);
  f.condition = cond;
  return f;
}

/// The principal axis of a segment's angular rate over `use` (its dominant flexion axis), the
/// sign nearest `ref`; with a unit `normal_to`, of the rates projected normal to it.
Vec3 principal_rate_axis(const std::vector<Vec3>& w, const std::vector<std::size_t>& use,
                         const Vec3& ref, const Vec3& normal_to = Vec3::Zero()) {
  Mat3 C = Mat3::Zero();
  for (std::size_t i : use) {
    const Vec3 v = w[i] - w[i].dot(normal_to) * normal_to;
    C += v * v.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Mat3> es(C);
  const Vec3 a = es.eigenvectors().col(2);
  return a.dot(ref) < 0.0 ? Vec3(-a) : a;
}

/// The Seel cost has local minima: from the nominal axes of a mounting 10 deg off, seed 4's
/// left ankle (noiseless, an exact hinge) converged with both axes 5.7-5.9 deg away at 7.6x the
/// cost of the true axes. Gauss-Newton therefore also starts from the principal axes of the two
/// segments' own rates and from the nominal axes tilted by 20 deg towards eight directions
/// around them; these starts run on every 4th sample (the basin, not the digits), and the one
/// with the lowest residual is refined on all samples if it beats the nominal start's fit.
HingeFit fit_hinge_multistart(const std::vector<Vec3>& wp, const std::vector<Vec3>& wd,
                              const std::vector<std::size_t>& use, const Vec3& jp0,
                              const Vec3& jd0) {
  const Vec3 jp = jp0.normalized(), jd = jd0.normalized();
  std::vector<std::size_t> sparse;
  sparse.reserve(use.size() / 4 + 1);
  for (std::size_t k = 0; k < use.size(); k += 4) sparse.push_back(use[k]);
  HingeFit coarse = fit_hinge(wp, wd, sparse, jp, jd);
  const double nominal_residual = coarse.residual;
  const auto keep = [&](const HingeFit& f) {
    if (f.ok && (!coarse.ok || f.residual < coarse.residual)) coarse = f;
  };
  keep(fit_hinge(wp, wd, sparse, principal_rate_axis(wp, use, jp),
                 principal_rate_axis(wd, use, jd)));
  Vec3 p1, p2, d1, d2;
  tangent_basis(jp, p1, p2);
  tangent_basis(jd, d1, d2);
  const double tilt = 20.0 / kRad2Deg;
  for (int k = 0; k < 8; ++k) {
    const double a = k * std::numbers::pi / 4.0;
    const Vec3 tp = std::cos(a) * p1 + std::sin(a) * p2, td = std::cos(a) * d1 + std::sin(a) * d2;
    keep(fit_hinge(wp, wd, sparse, std::cos(tilt) * jp + std::sin(tilt) * tp,
                   std::cos(tilt) * jd + std::sin(tilt) * td));
  }
  HingeFit best = fit_hinge(wp, wd, use, jp, jd);
  if (coarse.ok && coarse.residual < nominal_residual) {
    const HingeFit refined = fit_hinge(wp, wd, use, coarse.jp, coarse.jd);
    if (refined.ok && (!best.ok || refined.residual < best.residual)) best = refined;
  }
  return best;
}

/// Two passes of a centred moving average of `box` samples over the valid samples (invalid
/// ones are bridged by the neighbours; their output stays as it was).
std::vector<Vec3> smooth(const std::vector<Vec3>& x, const std::vector<char>& valid, int box) {
  std::vector<Vec3> a = x, b = x;
  if (box <= 1) return a;
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(x.size()), h = box / 2;
  for (int pass = 0; pass < 2; ++pass) {
    const std::vector<Vec3>& src = pass == 0 ? x : a;
    std::vector<Vec3>& dst = pass == 0 ? b : a;
    // Prefix sums over valid samples.
    std::vector<Vec3> cs(static_cast<std::size_t>(n) + 1, Vec3::Zero());
    std::vector<std::ptrdiff_t> cn(static_cast<std::size_t>(n) + 1, 0);
    for (std::ptrdiff_t i = 0; i < n; ++i) {
      const bool ok =
          valid[static_cast<std::size_t>(i)] && src[static_cast<std::size_t>(i)].allFinite();
      cs[i + 1] = cs[i] + (ok ? src[static_cast<std::size_t>(i)] : Vec3::Zero());
      cn[i + 1] = cn[i] + (ok ? 1 : 0);
    }
    for (std::ptrdiff_t i = 0; i < n; ++i) {
      if (!valid[static_cast<std::size_t>(i)]) continue;
      const std::ptrdiff_t lo = std::max<std::ptrdiff_t>(0, i - h), hi = std::min(n, i + h + 1);
      const std::ptrdiff_t c = cn[hi] - cn[lo];
      if (c > 0) dst[static_cast<std::size_t>(i)] = (cs[hi] - cs[lo]) / static_cast<double>(c);
    }
    if (pass == 0) a = b;
  }
  return a;
}

/// The lever-arm fit's displacement `d` of one IMU combined with its nominal place (displacement
/// 0, sd `prior_sd` per axis), direction by direction in the eigenbasis `es` of the segment's
/// block of the fit's information (sum over `n` samples): the fit's sd along eigenvector k is the
/// rms mismatch left after the fit over the excitation sqrt(lambda_k / n). The samples are not
/// independent under a mismatch that repeats with the gait (soft tissue), so the fit's own
/// information, which counts every sample, would trust it far too much; this is the scale a
/// systematic mismatch biases the place by. Each direction keeps prior_sd^2 / (prior_sd^2 +
/// sd_k^2) of the fit: nearly all where the fit is well determined (rigid mounting, measured
/// within 3 mm of the fit for a nominal place 3 cm off, 1.1 cm for 8 cm), the nominal where
/// soft tissue leaves it undetermined.
Vec3 geometric_place(const Vec3& d, const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>& es,
                     std::size_t n, double mismatch, double prior_sd) {
  Vec3 out = Vec3::Zero();
  for (int k = 0; k < 3; ++k) {
    const double lambda = std::max(0.0, es.eigenvalues()(k)) / static_cast<double>(n);
    if (!(lambda > 0.0)) continue;
    const double sd2 = mismatch * mismatch / lambda;
    const Vec3 u = es.eigenvectors().col(k);
    out += prior_sd * prior_sd / (prior_sd * prior_sd + sd2) * u * u.dot(d);
  }
  return out;
}

enum class JointKind { kHinge, kBall, kUnknown };

JointKind joint_kind(AnglePreset p) {
  switch (p) {
    case AnglePreset::kKneeRight:
    case AnglePreset::kKneeLeft:
    case AnglePreset::kAnkleRight:
    case AnglePreset::kAnkleLeft:
      return JointKind::kHinge;
    case AnglePreset::kHipRight:
    case AnglePreset::kHipLeft:
      return JointKind::kBall;
    default:
      return JointKind::kUnknown;
  }
}

const Vec3* find_point(const NominalSegment& s, const std::string& name) {
  for (const auto& [n, v] : s.points)
    if (n == name) return &v;
  return nullptr;
}

Mat3 rotation_from_axes(const Vec3& y_in_imu, const Vec3& z_in_imu) {
  const Vec3 y = y_in_imu.normalized();
  const Vec3 z = (z_in_imu - z_in_imu.dot(y) * y).normalized();
  const Vec3 x = y.cross(z);
  Mat3 R;  // IMU -> segment: rows are the segment axes in IMU coordinates
  R.row(0) = x.transpose();
  R.row(1) = y.transpose();
  R.row(2) = z.transpose();
  return R;
}

/// An IMU's orientation (IMU -> its own tilt-only Earth frame) over samples [begin, end):
/// E0 at begin, then the bias-corrected angular rate integrated sample by sample. A sample with
/// a missing IMU value (valid 0) takes the rate interpolated linearly in time between the valid
/// samples around it (held at the window's ends), so a gap does not stop the rotation.
std::vector<Mat3> integrate_attitude(const std::vector<Vec3>& w, const std::vector<char>& valid,
                                     const std::vector<double>& t, std::size_t begin,
                                     std::size_t end, const Mat3& E0) {
  std::vector<Mat3> R;
  R.reserve(end - begin);
  Mat3 r = E0;
  std::size_t prev = end, next = begin;  // the valid samples around i (end: none yet)
  for (std::size_t i = begin; i < end; ++i) {
    R.push_back(r);
    Vec3 wi = w[i];
    if (!valid[i]) {
      if (next <= i) {
        next = i + 1;
        while (next < end && !valid[next]) ++next;
      }
      if (prev != end && next < end)
        wi = w[prev] + (w[next] - w[prev]) * ((t[i] - t[prev]) / (t[next] - t[prev]));
      else if (prev != end)
        wi = w[prev];
      else if (next < end)
        wi = w[next];
    } else {
      prev = i;
    }
    const double dt = i + 1 < t.size() ? t[i + 1] - t[i] : 0.0;
    const Vec3 v = wi * (dt > 0.0 && dt < 0.5 ? dt : 0.0);
    const double th = v.norm();
    if (th > 0.0) r = r * Eigen::AngleAxisd(th, v / th).toRotationMatrix();
  }
  return R;
}

/// The relative heading of two IMUs that share a joint centre, at the end of the still period.
/// The centre's specific force f = a + G o (eq 1) seen from each IMU, rotated into that IMU's
/// own tilt-only Earth frame (integrate_attitude), agrees with the other's up to a rotation
/// about the vertical: F_a = Ry(psi + drift tau) F_b, tau the time since the still period.
/// Crabolu et al. (2017) use this vector form for joint centres; here it also gives the
/// heading. The drift term takes up the relative heading drift of the two integrations: 2-5
/// deg/min measured on simulated thighs and pelvis with 0.5 % scale and 0.3 deg misalignment
/// errors (gyroscope biases removed), which over 20 s moved psi by up to 0.6 deg.
struct HeadingTransfer {
  bool ok = false;
  double psi = 0.0;              ///< rad, at the end of the still period
  double drift = 0.0;            ///< rad/s
  double residual = kMissing;    ///< rms horizontal mismatch after the fit, m/s^2
  double excitation = kMissing;  ///< rms horizontal specific force of the centre, m/s^2
  double coherence = kMissing;   ///< |sum F_a . Ry F_b| / sum |F_a||F_b| over horizontals, 0..1
};

/// Ry(psi) v: rotation about the vertical (Y) of an Earth-frame vector.
Vec3 rotate_about_y(double psi, const Vec3& v) {
  const double c = std::cos(psi), s = std::sin(psi);
  return Vec3(c * v.x() + s * v.z(), v.y(), -s * v.x() + c * v.z());
}

/// psi and its drift from the Earth-frame forces of the two sides over the used samples: a 2-D
/// Procrustes fit for psi, then Gauss-Newton on (psi, drift). tau[k]: time of sample k.
HeadingTransfer fit_heading_transfer(const std::vector<Vec3>& Fa, const std::vector<Vec3>& Fb,
                                     const std::vector<char>& use, const std::vector<double>& tau) {
  HeadingTransfer h;
  double sc = 0.0, ss = 0.0, na = 0.0, nb = 0.0, nab = 0.0;
  std::size_t n = 0;
  for (std::size_t k = 0; k < Fa.size(); ++k) {
    if (!use[k]) continue;
    const Eigen::Vector2d ha(Fa[k].x(), Fa[k].z()), hb(Fb[k].x(), Fb[k].z());
    sc += ha.dot(hb);
    ss += ha.x() * hb.y() - ha.y() * hb.x();
    na += ha.squaredNorm();
    nb += hb.squaredNorm();
    nab += ha.norm() * hb.norm();
    ++n;
  }
  if (n < 100 || !(nab > 0.0)) return h;
  h.psi = std::atan2(ss, sc);
  for (int it = 0; it < 5; ++it) {
    Eigen::Matrix2d H = Eigen::Matrix2d::Zero();
    Eigen::Vector2d g = Eigen::Vector2d::Zero();
    for (std::size_t k = 0; k < Fa.size(); ++k) {
      if (!use[k]) continue;
      const Vec3 rb = rotate_about_y(h.psi + h.drift * tau[k], Fb[k]);
      // d(Ry b)/dpsi = (z', 0, -x'); residual Fa - Ry b
      const Eigen::Vector2d r(Fa[k].x() - rb.x(), Fa[k].z() - rb.z());
      const Eigen::Vector2d j(-rb.z(), rb.x());
      const Eigen::Vector2d jt = j * tau[k];
      H(0, 0) += j.dot(j);
      H(0, 1) += j.dot(jt);
      H(1, 1) += jt.dot(jt);
      g(0) += j.dot(r);
      g(1) += jt.dot(r);
    }
    H(1, 0) = H(0, 1);
    const Eigen::Vector2d step = -H.ldlt().solve(g);
    if (!step.allFinite()) break;
    h.psi += step(0);
    h.drift += step(1);
    if (step.norm() < 1e-9) break;
  }
  double se = 0.0;
  for (std::size_t k = 0; k < Fa.size(); ++k)
    if (use[k]) {
      const Vec3 r = Fa[k] - rotate_about_y(h.psi + h.drift * tau[k], Fb[k]);
      se += r.x() * r.x() + r.z() * r.z();
    }
  h.ok = true;
  h.residual = std::sqrt(se / n);
  h.excitation = std::sqrt(0.5 * (na + nb) / n);
  h.coherence = std::hypot(sc, ss) / nab;
  return h;
}

/// The Earth-frame specific force of the point o (IMU frame) over the window: Rw (a + G o).
std::vector<Vec3> point_force_earth(const std::vector<Mat3>& Rw, const std::vector<Vec3>& acc,
                                    const std::vector<Mat3>& G, const Vec3& o, std::size_t begin) {
  std::vector<Vec3> F(Rw.size());
  for (std::size_t k = 0; k < Rw.size(); ++k) F[k] = Rw[k] * (acc[begin + k] + G[begin + k] * o);
  return F;
}

double angle_deg(const Quat& a, const Quat& b) {
  return kRad2Deg * a.angularDistance(b);
}

}  // namespace

std::size_t CalibrationResult::estimated_count() const {
  std::size_t n = 0;
  for (const auto& r : reports) n += r.estimated ? 1 : 0;
  return n;
}

CalibrationResult calibrate(const CalibrationInput& in, const CalibrationOptions& opt) {
  const std::size_t ns = in.topology.segments.size();
  const std::size_t N = in.t.size();
  if (ns == 0) throw DataError("calibrate: the topology has no segments");
  if (in.gyr.size() != ns || in.acc.size() != ns || in.nominal.size() != ns)
    throw UsageError("calibrate: input sized for another topology");
  CalibrationResult res;
  res.segments = in.nominal;

  // Valid samples: every segment's IMU finite.
  std::vector<char> valid(N, 1);
  std::size_t missing = 0;
  for (std::size_t i = 0; i < N; ++i) {
    for (std::size_t s = 0; s < ns; ++s)
      if (!finite(in.gyr[s][i]) || !finite(in.acc[s][i])) valid[i] = 0;
    missing += valid[i] ? 0 : 1;
  }
  if (missing == N)
    throw DataError(in.recording + ": every sample has a missing IMU value (NaN or stale)");
  if (missing > 0)
    res.notes.push_back(std::to_string(missing) + " of " + std::to_string(N) +
                        " samples have a missing IMU value (NaN or stale) and were skipped");
  const double duration = in.t.back() - in.t.front();

  // 1. The still period at the start.
  std::size_t i0 = 0;
  while (i0 < N && !valid[i0]) ++i0;
  std::size_t still_end = i0;
  {
    std::vector<Vec3> a_ref(ns);
    for (std::size_t s = 0; s < ns; ++s) a_ref[s] = in.acc[s][i0];
    for (std::size_t i = i0; i < N; ++i) {
      if (in.t[i] - in.t[i0] > opt.max_still_s) break;
      if (!valid[i]) continue;
      bool quiet = true;
      for (std::size_t s = 0; s < ns && quiet; ++s)
        quiet =
            in.gyr[s][i].norm() < opt.still_gyr && (in.acc[s][i] - a_ref[s]).norm() < opt.still_acc;
      if (!quiet) break;
      still_end = i + 1;
    }
    // Drop the last 0.25 s: the onset of motion starts below the thresholds.
    if (still_end > i0) {
      const double t_cut = in.t[still_end - 1] - 0.25;
      while (still_end > i0 + 1 && in.t[still_end - 1] > t_cut) --still_end;
    }
  }
  const double still_s = still_end > i0 ? in.t[still_end - 1] - in.t[i0] : 0.0;
  const bool have_still = still_s >= opt.min_still_s;
  res.still_begin = i0;
  res.still_end = have_still ? still_end : i0;
  std::vector<Vec3> bias(ns, Vec3::Zero()), up(ns), mag(ns, Vec3::Constant(kMissing));
  std::vector<double> up_spread(ns, kMissing);
  for (std::size_t s = 0; s < ns; ++s) {
    const Mat3 Rn = in.nominal[s].q_si.toRotationMatrix();  // IMU -> segment
    up[s] = Rn.transpose() * Vec3::UnitY();
    if (!have_still) continue;
    Vec3 w = Vec3::Zero(), a = Vec3::Zero();
    std::size_t n = 0;
    for (std::size_t i = i0; i < still_end; ++i)
      if (valid[i]) {
        w += in.gyr[s][i];
        a += in.acc[s][i];
        ++n;
      }
    bias[s] = w / n;
    up[s] = (a / n).normalized();
    if (s < in.mag.size() && in.mag[s].size() == N) {
      Vec3 m = Vec3::Zero();
      std::size_t nm = 0;
      for (std::size_t i = i0; i < still_end; ++i)
        if (valid[i] && finite(in.mag[s][i])) {
          m += in.mag[s][i];
          ++nm;
        }
      if (nm * 2 > n) mag[s] = m / nm;
    }
    double ss = 0.0;
    for (std::size_t i = i0; i < still_end; ++i)
      if (valid[i]) ss += (in.acc[s][i] - a / n).squaredNorm();
    up_spread[s] = std::sqrt(ss / n);
  }
  if (!have_still)
    res.notes.push_back("no still period at the start (" + std::to_string(still_s) +
                        " s quiet, at least " + std::to_string(opt.min_still_s) +
                        " s needed): gyroscope biases not removed");

  // 2. The motion part: everything after the still period.
  res.motion_begin = have_still ? still_end : i0;
  res.motion_end = N;
  std::vector<std::size_t> motion;
  for (std::size_t i = res.motion_begin + 1; i + 1 < N; ++i)
    if (valid[i] && valid[i - 1] && valid[i + 1]) motion.push_back(i);
  const double motion_s = res.motion_begin < N ? in.t.back() - in.t[res.motion_begin] : 0.0;
  const bool long_enough = motion_s >= opt.min_motion_s;
  if (!long_enough)
    res.notes.push_back("only " + std::to_string(motion_s) + " s after the still period (" +
                        std::to_string(opt.min_motion_s) + " s of walking needed; recording " +
                        std::to_string(duration) + " s)");
  // Low-pass (two passes of a centred box of 80 ms: zero phase, first null at 12.5 Hz) against
  // soft-tissue wobble and impacts; the gait itself is below about 6 Hz.
  double mean_dt = N > 1 ? (in.t.back() - in.t.front()) / static_cast<double>(N - 1) : 0.01;
  if (!(mean_dt > 0.0)) mean_dt = 0.01;
  const int box = std::max(1, static_cast<int>(std::lround(opt.lowpass_s / mean_dt)));
  std::vector<std::vector<Vec3>> w(ns), wdot(ns), acc_f(ns);
  std::vector<std::vector<Mat3>> gam(ns);
  std::vector<std::vector<Vec3>> wf(ns);  // low-passed rates for the hinge fits
  for (std::size_t s = 0; s < ns; ++s) {
    w[s].assign(N, Vec3::Zero());
    wdot[s].assign(N, Vec3::Zero());
    for (std::size_t i = 0; i < N; ++i)
      if (valid[i]) w[s][i] = in.gyr[s][i] - bias[s];
    for (std::size_t i : motion)
      wdot[s][i] = (w[s][i + 1] - w[s][i - 1]) / (in.t[i + 1] - in.t[i - 1]);
    // The transfer matrix G = [w]x^2 + [wdot]x (eq 1) from the raw rates.
    std::array<std::vector<Vec3>, 3> cols;
    for (auto& c : cols) c.assign(N, Vec3::Zero());
    for (std::size_t i : motion) {
      const Mat3 G = skew(w[s][i]) * skew(w[s][i]) + skew(wdot[s][i]);
      for (int k = 0; k < 3; ++k) cols[k][i] = G.col(k);
    }
    std::vector<char> mv(N, 0);
    for (std::size_t i : motion) mv[i] = 1;
    (void)mv;
    gam[s].assign(N, Mat3::Zero());
    for (std::size_t i : motion)
      for (int k = 0; k < 3; ++k) gam[s][i].col(k) = cols[k][i];
    acc_f[s] = in.acc[s];
    wf[s] = smooth(w[s], valid, box);
  }
  const auto& acc = acc_f;
  // Motion energy per segment (rms angular rate over the motion part).
  std::vector<double> w_rms(ns, 0.0);
  for (std::size_t s = 0; s < ns; ++s) {
    double ss = 0.0;
    for (std::size_t i : motion) ss += w[s][i].squaredNorm();
    w_rms[s] = motion.empty() ? 0.0 : std::sqrt(ss / motion.size());
  }

  bool walking = false;
  for (std::size_t s = 0; s < ns; ++s) walking = walking || w_rms[s] >= 0.3;
  if (long_enough && !walking)
    res.notes.push_back(
        "no walking after the still period (rms angular rate below 0.3 rad/s on "
        "every IMU: standing only)");
  // Hinge axes per joint.
  struct AxisVote {
    Vec3 axis;
    double weight;
    std::string from;
    const HingeFit* fit;
  };
  const auto& joints = in.topology.joints;
  std::vector<HingeFit> fits(joints.size());
  std::vector<JointKind> kinds(joints.size());
  std::vector<std::vector<AxisVote>> hinge_votes(ns), ball_votes(ns);
  std::vector<std::string> heading_why(ns);
  for (std::size_t j = 0; j < joints.size(); ++j) {
    const int p = in.topology.find_segment(joints[j].proximal);
    const int d = in.topology.find_segment(joints[j].distal);
    if (p < 0 || d < 0) continue;
    kinds[j] = joint_kind(joints[j].angles);
    if (!long_enough || !walking || motion.size() < 10) continue;
    if (w_rms[p] < 0.3 || w_rms[d] < 0.3) {
      std::ostringstream why;
      why.precision(3);
      const int still = w_rms[p] < 0.3 ? p : d;
      why << joints[j].name << ": no flexion (" << in.topology.segments[still].name
          << " does not move: rms angular rate " << w_rms[still] << " rad/s)";
      for (int seg : {p, d})
        if (heading_why[seg].empty()) heading_why[seg] = why.str();
      continue;
    }
    const Vec3 zp = in.nominal[p].q_si.toRotationMatrix().transpose() * Vec3::UnitZ();
    const Vec3 zd = in.nominal[d].q_si.toRotationMatrix().transpose() * Vec3::UnitZ();
    HingeFit f = fit_hinge_multistart(wf[p], wf[d], motion, zp - zp.dot(up[p]) * up[p],
                                      zd - zd.dot(up[d]) * up[d]);
    fits[j] = f;
    if (!f.ok) continue;
    const double ratio = f.residual / f.flexion;
    const bool flexes = f.flexion >= opt.min_flexion_rms;
    const bool hinge_like = ratio <= opt.max_hinge_residual;
    std::ostringstream why;
    why.precision(3);
    if (!flexes)
      why << joints[j].name << ": no flexion (relative rate about the axis " << f.flexion
          << " rad/s rms, " << opt.min_flexion_rms << " needed)";
    else if (!hinge_like && kinds[j] != JointKind::kBall)
      why << joints[j].name << ": not a hinge in this motion (fit residual " << ratio
          << " of the flexion rate, " << opt.max_hinge_residual << " allowed)";
    for (int side = 0; side < 2; ++side) {
      const int seg = side == 0 ? p : d;
      Vec3 axis = side == 0 ? f.jp : f.jd;
      const Vec3 zn = in.nominal[seg].q_si.toRotationMatrix().transpose() * Vec3::UnitZ();
      if (axis.dot(zn) < 0.0) axis = -axis;  // the nominal mounting resolves the sign
      if (!why.str().empty()) {
        if (heading_why[seg].empty()) heading_why[seg] = why.str();
        continue;
      }
      const double weight = f.flexion / std::max(f.residual, 1e-3);
      if (kinds[j] == JointKind::kBall || (kinds[j] == JointKind::kUnknown && !hinge_like))
        ball_votes[seg].push_back({axis, weight, joints[j].name, &fits[j]});
      else
        hinge_votes[seg].push_back({axis, weight, joints[j].name, &fits[j]});
    }
  }

  // q_SI per segment.
  std::vector<Mat3> R(ns);
  std::vector<char> by_hinge(ns, 0);
  std::vector<std::size_t> head_report(ns, 0);
  for (std::size_t s = 0; s < ns; ++s) {
    const std::string& name = in.topology.segments[s].name;
    const Mat3 Rn = in.nominal[s].q_si.toRotationMatrix();
    QuantityReport inc{name,     "inclination", have_still,
                       "",       kMissing,      kMissing,
                       kMissing, kMissing,      range_text(res.still_begin, res.still_end)};
    if (have_still) {
      inc.method = "mean specific force of the still period = segment Y (upright stance)";
      inc.residual = up_spread[s];
      Vec3 mean = Vec3::Zero();
      for (std::size_t i = i0; i < still_end; ++i)
        if (valid[i]) mean += in.acc[s][i];
      inc.excitation = (mean / static_cast<double>(still_end - i0)).norm();
      inc.condition = 1.0;
      inc.change =
          kRad2Deg * std::acos(std::clamp(up[s].dot(Rn.transpose() * Vec3::UnitY()), -1.0, 1.0));
    } else {
      inc.method = "refused: no still period at the start (" + std::to_string(still_s) +
                   " s quiet, " + std::to_string(opt.min_still_s) +
                   " s needed); nominal inclination kept";
      inc.samples = "none";
    }
    const auto& votes = !hinge_votes[s].empty() ? hinge_votes[s] : ball_votes[s];
    QuantityReport head{name,     "heading", false,
                        "",       kMissing,  kMissing,
                        kMissing, kMissing,  range_text(res.motion_begin, res.motion_end)};
    Vec3 z = Rn.transpose() * Vec3::UnitZ();
    if (opt.heading_pca && !hinge_votes[s].empty()) {
      // Principal axis of the segment's own angular rate, normal to Y.
      const Vec3 a = principal_rate_axis(wf[s], motion, z, up[s]);
      for (AxisVote& v : hinge_votes[s]) v.axis = a;
    }
    if (!votes.empty()) {
      Vec3 sum = Vec3::Zero();
      double wsum = 0.0, res_sum = 0.0, flex_sum = 0.0, cond = 1.0;
      std::string from;
      for (const AxisVote& v : votes) {
        const Vec3 pz = v.axis - v.axis.dot(up[s]) * up[s];
        sum += v.weight * pz;
        wsum += v.weight;
        res_sum += v.weight * v.fit->residual;
        flex_sum += v.weight * v.fit->flexion;
        cond = std::min(cond, v.fit->condition);
        from += (from.empty() ? "" : " + ") + v.from;
      }
      const double tilt = std::abs(votes.front().axis.dot(up[s]));
      if (sum.norm() < 0.3 * wsum || tilt > std::cos(30.0 / kRad2Deg)) {
        head.method = "refused: the flexion axis (" + from +
                      ") lies within 30 deg of the segment's long axis; nominal heading kept";
      } else {
        z = sum.normalized();
        head.estimated = true;
        head.method = (hinge_votes[s].empty() ? "dominant flexion axis of " : "hinge axis of ") +
                      from + " (Seel et al. 2012), projected normal to Y";
        head.residual = res_sum / wsum;
        head.excitation = flex_sum / wsum;
        head.condition = cond;
      }
    } else if (!long_enough) {
      head.method = "refused: too short (" + std::to_string(motion_s) +
                    " s of motion after the still period, " + std::to_string(opt.min_motion_s) +
                    " s needed); nominal heading kept";
      head.samples = "none";
    } else if (!walking) {
      head.method =
          "refused: no walking after the still period (standing only); nominal heading kept";
      head.samples = "none";
    } else {
      head.method = "refused: " +
                    (heading_why[s].empty() ? std::string("no joint of this segment flexes")
                                            : heading_why[s]) +
                    "; nominal heading kept";
      head.samples = "none";
    }
    by_hinge[s] = head.estimated && !hinge_votes[s].empty();
    R[s] = rotation_from_axes(up[s], z);
    const Quat q(R[s]);
    // Heading change: the rotation about Y between nominal-with-new-inclination and the result.
    const Quat q_tilt_only(rotation_from_axes(up[s], Rn.transpose() * Vec3::UnitZ()));
    if (head.estimated) head.change = angle_deg(q_tilt_only, q);
    res.segments[s].q_si = q.normalized();
    res.reports.push_back(inc);
    head_report[s] = res.reports.size();
    res.reports.push_back(head);
  }

  // The standing magnetic field: the segments face the same way in the upright stance, so
  // each segment's horizontal field direction in its own frame is the body's common heading
  // (Roetenberg et al. 2009, Xsens MVN's pose calibration). Trusted only where the field is the
  // field at the HAT (the lower back, above the floor's disturbance): same norm and dip within
  // field_norm_tol / field_dip_tol_deg. The common heading is the median of the hinge-calibrated
  // segments' headings relative to that field (their functional-axis errors are independent).
  std::vector<char> has_hinge(ns, 0);
  for (std::size_t j = 0; j < joints.size(); ++j)
    if (kinds[j] == JointKind::kHinge) {
      const int p = in.topology.find_segment(joints[j].proximal),
                d = in.topology.find_segment(joints[j].distal);
      if (p >= 0) has_hinge[p] = 1;
      if (d >= 0) has_hinge[d] = 1;
    }
  std::vector<char> field_ok(ns, 0);
  std::vector<double> field_norm(ns, kMissing), field_dip(ns, kMissing);
  for (std::size_t s = 0; s < ns; ++s) {
    if (!finite(mag[s]) || !(mag[s].norm() > 0.0)) continue;
    field_norm[s] = mag[s].norm();
    field_dip[s] = kRad2Deg * std::asin(std::clamp(-mag[s].dot(up[s]) / field_norm[s], -1.0, 1.0));
  }
  {
    // Reference: the segments without a hinge joint (the HAT); else the median over all.
    std::vector<double> rn, rd;
    for (std::size_t s = 0; s < ns; ++s)
      if (!has_hinge[s] && std::isfinite(field_norm[s])) {
        rn.push_back(field_norm[s]);
        rd.push_back(field_dip[s]);
      }
    if (rn.empty())
      for (std::size_t s = 0; s < ns; ++s)
        if (std::isfinite(field_norm[s])) {
          rn.push_back(field_norm[s]);
          rd.push_back(field_dip[s]);
        }
    if (!rn.empty()) {
      const double n0 = median_of(rn), d0 = median_of(rd);
      for (std::size_t s = 0; s < ns; ++s)
        field_ok[s] = std::isfinite(field_norm[s]) &&
                      std::abs(field_norm[s] / n0 - 1.0) <= opt.field_norm_tol &&
                      std::abs(field_dip[s] - d0) <= opt.field_dip_tol_deg;
    }
  }
  // The heading of segment s's Z axis for a body heading phi in the standing field.
  const auto field_z = [&](std::size_t s, double phi, Vec3& z) {
    const Vec3 hz = mag[s] - mag[s].dot(up[s]) * up[s];
    if (hz.norm() < 0.2 * mag[s].norm()) return false;
    const Vec3 h = hz.normalized(), k = up[s].cross(h);
    z = std::sin(phi) * h - std::cos(phi) * k;
    return true;
  };
  // 3. IMU places: displacement d_s of each IMU from its nominal place (segment frame).
  // Residual per joint and sample: |a_p + G_p o_p| - |a_d + G_d o_d|, o = R^T (n - d).
  std::vector<int> jp_idx, jd_idx;
  std::vector<const Vec3*> np_pt, nd_pt;
  for (const JointSpec& j : joints) {
    const int p = in.topology.find_segment(j.proximal), d = in.topology.find_segment(j.distal);
    if (p < 0 || d < 0) continue;
    const Vec3* a = find_point(in.nominal[p], j.name);
    const Vec3* b = find_point(in.nominal[d], j.name);
    if (!a || !b) continue;
    // A joint one of whose segments does not move says nothing about either IMU's place (and
    // its mismatch would bias the other's): left out.
    if (w_rms[p] < 0.3 || w_rms[d] < 0.3) continue;
    jp_idx.push_back(p);
    jd_idx.push_back(d);
    np_pt.push_back(a);
    nd_pt.push_back(b);
  }
  const std::size_t nj = jp_idx.size();
  const int P = static_cast<int>(3 * ns);
  Eigen::VectorXd delta = Eigen::VectorXd::Zero(P);
  Eigen::MatrixXd Hdata = Eigen::MatrixXd::Zero(P, P);
  std::vector<double> seg_res(ns, kMissing);
  // Samples used: motion, not saturated or impact-clipped.
  std::vector<std::size_t> lever_use;
  if (long_enough) {
    for (std::size_t i : motion) {
      bool ok = true;
      for (std::size_t s = 0; s < ns && ok; ++s)
        ok = in.acc[s][i].cwiseAbs().maxCoeff() < 3.5 * 9.81 && in.gyr[s][i].norm() < 8.0;
      if (ok) lever_use.push_back(i);
    }
  }
  const double sigma_e = 0.5, sigma_p = opt.lever_prior_sd;  // m/s^2 residual, m prior scale
  // The prior of each displacement: weight and centre (5 cm towards the nominal place; a place
  // found otherwise, the HAT's from the centre-acceleration vectors below, is held to 5 mm).
  Eigen::VectorXd prior_w = Eigen::VectorXd::Constant(P, sigma_e * sigma_e / (sigma_p * sigma_p));
  Eigen::VectorXd prior_c = Eigen::VectorXd::Zero(P);
  const auto fit_levers = [&]() {
    double huber = 1e9;
    delta.setZero();
    Hdata.setZero();
    std::fill(seg_res.begin(), seg_res.end(), kMissing);
    if (!lever_use.empty() && nj > 0) {
      for (int it = 0; it < 12; ++it) {
        Eigen::MatrixXd H = Eigen::MatrixXd::Zero(P, P);
        Eigen::VectorXd g = Eigen::VectorXd::Zero(P);
        std::vector<double> abs_e;
        abs_e.reserve(lever_use.size() * nj);
        std::vector<double> ss(ns, 0.0);
        std::vector<std::size_t> cnt(ns, 0);
        for (std::size_t k = 0; k < nj; ++k) {
          const int p = jp_idx[k], d = jd_idx[k];
          const Vec3 op = R[p].transpose() * (*np_pt[k] - delta.segment<3>(3 * p));
          const Vec3 od = R[d].transpose() * (*nd_pt[k] - delta.segment<3>(3 * d));
          for (std::size_t i : lever_use) {
            const Mat3& Gp = gam[p][i];
            const Mat3& Gd = gam[d][i];
            const Vec3 Ap = acc[p][i] + Gp * op, Ad = acc[d][i] + Gd * od;
            const double np = Ap.norm(), nd = Ad.norm();
            if (np < 1e-6 || nd < 1e-6) continue;
            const double e = np - nd;
            abs_e.push_back(std::abs(e));
            ss[p] += e * e;
            ss[d] += e * e;
            ++cnt[p];
            ++cnt[d];
            const double wgt = std::abs(e) <= huber ? 1.0 : huber / std::abs(e);
            const Eigen::RowVector3d Jp = -(Ap / np).transpose() * Gp * R[p].transpose();
            const Eigen::RowVector3d Jd = (Ad / nd).transpose() * Gd * R[d].transpose();
            H.block<3, 3>(3 * p, 3 * p) += wgt * Jp.transpose() * Jp;
            H.block<3, 3>(3 * d, 3 * d) += wgt * Jd.transpose() * Jd;
            H.block<3, 3>(3 * p, 3 * d) += wgt * Jp.transpose() * Jd;
            H.block<3, 3>(3 * d, 3 * p) += wgt * Jd.transpose() * Jp;
            g.segment<3>(3 * p) += wgt * Jp.transpose() * e;
            g.segment<3>(3 * d) += wgt * Jd.transpose() * e;
          }
        }
        if (abs_e.empty()) break;
        std::nth_element(abs_e.begin(), abs_e.begin() + abs_e.size() / 2, abs_e.end());
        huber = std::max(0.05, 2.0 * 1.4826 * abs_e[abs_e.size() / 2]);
        for (std::size_t s = 0; s < ns; ++s)
          seg_res[s] = cnt[s] ? std::sqrt(ss[s] / cnt[s]) : kMissing;
        Hdata = H;
        const Eigen::MatrixXd A = H + Eigen::MatrixXd(prior_w.asDiagonal());
        const Eigen::VectorXd b = g + prior_w.cwiseProduct(delta - prior_c);
        const Eigen::VectorXd step = -A.ldlt().solve(b);
        delta += step;
        if (step.norm() < 1e-6) break;
      }
    }
  };
  fit_levers();
  // Excitation of a segment's weakest direction and the mismatch it leaves, as IMU displacement.
  const auto weakest_excitation = [&](std::size_t s) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(Hdata.block<3, 3>(3 * s, 3 * s));
    const double lmin = std::max(0.0, es.eigenvalues().minCoeff());
    return lever_use.empty() ? 0.0 : std::sqrt(lmin / lever_use.size());
  };
  const auto lever_inconsistency = [&](std::size_t s) {
    const double excitation = weakest_excitation(s);
    return excitation >= opt.min_lever_excitation && std::isfinite(seg_res[s])
               ? seg_res[s] / excitation
               : kMissing;
  };
  std::vector<char> nonrigid(ns, 0);
  for (std::size_t s = 0; s < ns; ++s) {
    const double incons = lever_inconsistency(s);
    nonrigid[s] = std::isfinite(incons) && incons > opt.rigid_lever_inconsistency;
  }
  bool changed = false;
  bool have_phi = false;
  double phi_body = 0.0, phi_mad = kMissing;
  std::size_t phi_n = 0;
  std::string phi_from;  // the segments the body heading came from
  // Segments standing in a field unlike the HAT's (norm or dip): the field is bent near them.
  std::size_t n_disturbed = 0;
  for (std::size_t s = 0; s < ns; ++s) n_disturbed += std::isfinite(field_norm[s]) && !field_ok[s];
  if (have_still && walking) {
    // A field that bends only horizontally changes neither norm nor dip (to first order), so
    // the segments nearest the reference are preferred: the hinge-calibrated neighbours of the
    // segments without a hinge (the thighs next to the HAT), those that qualify, if their
    // mountings are rigid (else their hinge headings carry the soft tissue's bias, which the
    // median over more segments reduces).
    std::vector<char> near(ns, 0);
    for (const JointSpec& j : joints) {
      const int p = in.topology.find_segment(j.proximal), d = in.topology.find_segment(j.distal);
      if (p < 0 || d < 0) continue;
      if (!has_hinge[p]) near[d] = 1;
      if (!has_hinge[d]) near[p] = 1;
    }
    // Some segment standing in a field unlike the HAT's shows the field bent near the floor;
    // a field bent only horizontally passes the norm and dip check, so the lower segments that
    // pass it are not trusted either: the neighbours keep the body heading even when their
    // mounting is not rigid (soft tissue; their hinge headings' artefact tilt is the smaller
    // error there: 15-minute gait-lab stairs walk, worst hip rotation 3.39 -> 1.85 deg).
    const bool inhomogeneous = n_disturbed > 0;
    const auto collect = [&](bool near_only) {
      std::vector<double> v;
      phi_from.clear();
      for (std::size_t s = 0; s < ns; ++s) {
        const bool neighbour = near[s] && (!nonrigid[s] || inhomogeneous);
        if (!by_hinge[s] || !field_ok[s] || (near_only && !neighbour)) continue;
        const Vec3 m = R[s] * mag[s];  // segment frame; Y is vertical while standing
        if (std::hypot(m.x(), m.z()) < 0.2 * m.norm()) continue;
        v.push_back(std::atan2(m.z(), m.x()));
        phi_from += (phi_from.empty() ? "" : ", ") + in.topology.segments[s].name;
      }
      return v;
    };
    // A neighbour whose field is not the HAT's drops out, and the others keep the body heading
    // (one suffices): the farther segments stand nearer the floor, and the fallback below them
    // (the hips' dominant flexion axis, biased by pelvic rotation) erred 5.8 deg on clean walks
    // where one thigh's field failed the dip check (seed 11) and 13 deg with soft tissue.
    std::vector<double> phi = collect(opt.body_heading_from_neighbours);
    bool near_nonrigid = false;
    for (std::size_t s = 0; s < ns; ++s)
      near_nonrigid = near_nonrigid || (near[s] && by_hinge[s] && nonrigid[s]);
    if (phi.empty() || (near_nonrigid && !inhomogeneous) || !opt.body_heading_from_neighbours)
      phi = collect(false);
    if (!phi.empty()) {
      // Circular median: unwrap around the first value.
      for (double& p : phi)
        p = phi.front() + std::remainder(p - phi.front(), 2.0 * std::numbers::pi);
      const double med = median_of(phi);
      std::vector<double> dev;
      for (double p : phi) dev.push_back(std::abs(p - med));
      phi_mad = kRad2Deg * median_of(dev);
      phi_n = phi.size();
      if (phi_mad > opt.max_mag_spread_deg) {
        res.notes.push_back(
            "standing magnetic headings of the hinge-calibrated segments spread by " +
            std::to_string(phi_mad) + " deg (inhomogeneous field): the standing field is not used");
      } else {
        have_phi = true;
        phi_body = med;
      }
    }
  }
  if (n_disturbed > 0)
    res.notes.push_back(std::to_string(n_disturbed) +
                        " segment(s) stand in a field unlike the HAT's (norm or dip differ): "
                        "their standing field is not used");
  // Segments without a hinge (the HAT): the body heading through their own standing field.
  std::vector<char> field_heading(ns, 0);
  if (have_phi)
    for (std::size_t s = 0; s < ns; ++s) {
      if (has_hinge[s] || !field_ok[s]) continue;
      QuantityReport& head = res.reports[head_report[s]];
      Vec3 z;
      if (!field_z(s, phi_body, z)) continue;
      const Mat3 Rn = in.nominal[s].q_si.toRotationMatrix();
      const Mat3 Rm = rotation_from_axes(up[s], z);
      const Quat q_tilt_only(rotation_from_axes(up[s], Rn.transpose() * Vec3::UnitZ()));
      if (angle_deg(q_tilt_only, Quat(Rm)) > 60.0) continue;  // implausible: keep the above
      R[s] = Rm;
      changed = true;
      res.segments[s].q_si = Quat(Rm).normalized();
      field_heading[s] = 1;
      head.estimated = true;
      head.method = "standing heading of " + std::to_string(phi_n) +
                    " hinge-calibrated segment(s) (" + phi_from +
                    ") relative to the horizontal magnetic field "
                    "(median over those whose standing field agrees with this segment's in norm "
                    "and dip; segments parallel in the upright stance)";
      const Vec3 hz = mag[s] - mag[s].dot(up[s]) * up[s];
      head.residual = phi_mad;
      head.excitation = hz.norm();
      head.condition = hz.norm() / mag[s].norm();
      head.change = angle_deg(q_tilt_only, Quat(Rm));
      head.samples = range_text(res.still_begin, res.still_end);
    }

  // A segment whose joint accelerations show a mounting that is not rigid (soft tissue): its
  // IMU moves on the bone with the joint angles, which tilts the functional (hinge) axes by
  // degrees, while the upright stance is free of it. Its heading comes from the standing field
  // (the body heading above) where that field is the HAT's.
  // All or none: a hinge's two segments with headings from different sources would put the
  // artefact's tilt of the one into the joint's rotation (thigh from the field, shank from the
  // knee axis): where a non-rigid segment's field is not the HAT's (a shank near a gait lab's
  // floor), every segment keeps its hinge axes.
  bool stance_all = true;
  for (std::size_t s = 0; s < ns; ++s)
    if (by_hinge[s] && (opt.stance_heading == StanceHeading::kAlways || nonrigid[s]) &&
        !field_ok[s])
      stance_all = false;
  if (have_phi && opt.stance_heading != StanceHeading::kNever && !stance_all)
    res.notes.push_back(
        "headings kept from the hinge axes: a segment whose mounting is not rigid (soft tissue?) "
        "stands in a field unlike the HAT's, and a joint's two segments must take their headings "
        "from one source");
  if (have_phi && opt.stance_heading != StanceHeading::kNever && stance_all) {
    for (std::size_t s = 0; s < ns; ++s) {
      if (!by_hinge[s] || !field_ok[s]) continue;
      const double incons = lever_inconsistency(s);
      if (opt.stance_heading == StanceHeading::kNonRigid && !nonrigid[s]) continue;
      Vec3 z;
      if (!field_z(s, phi_body, z)) continue;
      const Mat3 Rn = in.nominal[s].q_si.toRotationMatrix();
      const Mat3 Rm = rotation_from_axes(up[s], z);
      const Quat q_tilt_only(rotation_from_axes(up[s], Rn.transpose() * Vec3::UnitZ()));
      QuantityReport& head = res.reports[head_report[s]];
      std::ostringstream m;
      m.precision(3);
      m << "standing heading relative to the horizontal magnetic field (body heading: median of "
        << phi_n
        << " hinge-calibrated segment(s) whose standing field agrees with the HAT's: " << phi_from
        << "); ";
      if (nonrigid[s])
        m << "the mounting is not rigid (joint accelerations mismatch as for " << incons
          << " m of IMU motion, above " << opt.rigid_lever_inconsistency
          << "): soft tissue tilts the hinge axis (" << head.method << ", "
          << kRad2Deg * std::acos(std::clamp((R[s].transpose() * Vec3::UnitZ()).dot(z), -1.0, 1.0))
          << " deg away)";
      else
        m << "instead of the " << head.method;
      head.method = m.str();
      head.residual = phi_mad;
      head.change = angle_deg(q_tilt_only, Quat(Rm));
      head.samples = range_text(res.still_begin, res.still_end);
      R[s] = Rm;
      res.segments[s].q_si = Quat(Rm).normalized();
      changed = true;
    }
  }
  // A segment without a hinge (the HAT) takes its heading from its ball joints (the hips)
  // where the other side's heading is a rigid mounting's hinge heading: the joint centre's
  // acceleration seen from both IMUs fixes their relative heading at the still period
  // (fit_heading_transfer), where segments are parallel. Measured on 2-minute walks, seeds
  // 4-11: HAT q_SI within 1.1 deg (the standing field: 2.3; the hips' flexion axis, the fallback
  // without a usable field: 2.6-28.6). A thigh whose mounting is not rigid (soft tissue) is
  // used only where the HAT has no field heading (its artefact biases the transfer by up to
  // 11 deg against the field's 4). The same vectors place the HAT's IMU, which the norms of
  // the lever-arm fit above cannot (the pelvis rotates too little): F_a is linear in its
  // displacement, least squares with the same 5 cm prior, alternated with psi.
  std::vector<char> vec_placed(ns, 0);
  std::vector<Vec3> vec_delta(ns, Vec3::Zero());
  std::vector<double> vec_res(ns, kMissing), vec_exc(ns, kMissing), vec_cond(ns, kMissing);
  std::vector<std::string> vec_from(ns), vec_samples(ns);
  if (opt.hip_heading_window_s > 0.0 && have_still && long_enough && walking &&
      !lever_use.empty()) {  // the still period gives the tilt, the bias and the parallel pose
    // The window starts where walking does (the first sample at which a hinge segment turns
    // faster than 1 rad/s: a long still start would leave the hip centres nothing but gravity);
    // the integration starts at the still period, where the segments are parallel.
    const std::size_t begin = res.motion_begin;
    std::size_t onset = begin;
    const auto turning = [&](std::size_t i) {
      for (std::size_t s = 0; s < ns; ++s)
        if (has_hinge[s] && valid[i] && w[s][i].norm() > 1.0) return true;
      return false;
    };
    while (onset < N && !turning(onset)) ++onset;
    std::size_t end = onset;
    while (end < N && in.t[end] - in.t[onset] < opt.hip_heading_window_s) ++end;
    if (onset < N && in.t[onset] - in.t[begin] > opt.hip_heading_max_delay_s) {
      std::ostringstream m;
      m.precision(3);
      m << "the hips' centre accelerations were not used for the HAT's heading: walking starts "
        << in.t[onset] - in.t[begin] << " s after the still period (at most "
        << opt.hip_heading_max_delay_s << " s of integration allowed)";
      res.notes.push_back(m.str());
      end = begin;
    }
    std::vector<char> use(end - begin, 0);
    for (std::size_t i : lever_use)
      if (i >= onset && i < end) use[i - begin] = 1;
    std::vector<double> tau(end - begin);
    for (std::size_t k = 0; k < tau.size(); ++k) tau[k] = in.t[begin + k] - in.t[begin];
    // The fitted displacement where the data place the IMU (the report below refuses the
    // others), else the nominal place.
    const auto placed = [&](std::size_t s) -> Vec3 {
      return weakest_excitation(s) >= opt.min_lever_excitation ? Vec3(delta.segment<3>(3 * s))
                                                               : Vec3::Zero();
    };
    const auto attitude = [&](std::size_t s) {
      return integrate_attitude(w[s], valid, in.t, begin, end,
                                rotation_from_axes(up[s], R[s].transpose() * Vec3::UnitZ()));
    };
    for (std::size_t s = 0; s < ns; ++s) {
      if (has_hinge[s]) continue;
      QuantityReport& head = res.reports[head_report[s]];
      const bool from_field = field_heading[s];
      struct Side {
        std::size_t k, other;
        std::vector<Vec3> Fb;
        Vec3 x_other;  // the other segment's X at the still period, its Earth frame
      };
      std::vector<Side> sides;
      bool all_rigid = true;
      for (std::size_t k = 0; k < nj; ++k) {
        const int other = jp_idx[k] == static_cast<int>(s)   ? jd_idx[k]
                          : jd_idx[k] == static_cast<int>(s) ? jp_idx[k]
                                                             : -1;
        if (other < 0 || !by_hinge[other] || (nonrigid[other] && from_field)) continue;
        const std::size_t o = static_cast<std::size_t>(other);
        all_rigid = all_rigid && !nonrigid[o];
        const Vec3& po = jp_idx[k] == static_cast<int>(s) ? *nd_pt[k] : *np_pt[k];
        const std::vector<Mat3> Rw = attitude(o);
        sides.push_back(
            {k, o,
             point_force_earth(Rw, acc[o], gam[o], R[o].transpose() * (po - placed(o)), begin),
             Rw.front() * (R[o].transpose() * Vec3::UnitX())});
      }
      if (sides.empty()) continue;
      const Mat3 R_before = R[s];
      Vec3 d = Vec3::Zero();
      double wsum = 0.0, rsum = 0.0, esum = 0.0, csum = 1.0;
      Eigen::Matrix3d AtA = Eigen::Matrix3d::Zero();
      double se = 0.0;
      std::size_t n_vec = 0;
      std::vector<char> used(sides.size(), 0);
      // The Earth frame's heading is arbitrary (psi is fitted in it and x goes back through it),
      // so the attitude is integrated once, in the frame of the heading before the transfer.
      const std::vector<Mat3> Rw = attitude(s);
      for (int pass = 0; pass < 6; ++pass) {  // psi, then the IMU place, which o turns with
        Vec3 xsum = Vec3::Zero();
        Eigen::Vector3d Atb = Eigen::Vector3d::Zero();
        AtA.setZero();
        wsum = rsum = esum = se = 0.0;
        csum = 1.0;
        n_vec = 0;
        std::fill(used.begin(), used.end(), 0);
        for (std::size_t si = 0; si < sides.size(); ++si) {
          const Side& side = sides[si];
          const Vec3& ps = jp_idx[side.k] == static_cast<int>(s) ? *np_pt[side.k] : *nd_pt[side.k];
          const std::vector<Vec3> Fa =
              point_force_earth(Rw, acc[s], gam[s], R[s].transpose() * (ps - d), begin);
          const HeadingTransfer h = fit_heading_transfer(Fa, side.Fb, use, tau);
          if (!h.ok || !(h.residual > 0.0)) continue;
          used[si] = 1;
          const double wgt = 1.0 / (h.residual * h.residual);
          xsum += wgt * (Rw.front().transpose() * rotate_about_y(h.psi, side.x_other));
          wsum += wgt;
          rsum += wgt * h.residual;
          esum += wgt * h.excitation;
          csum = std::min(csum, h.coherence);
          for (std::size_t k = 0; k < Fa.size(); ++k) {
            if (!use[k]) continue;
            const Mat3 M = -Rw[k] * gam[s][begin + k] * R[s].transpose();  // dFa / dd
            const Vec3 r = rotate_about_y(h.psi + h.drift * tau[k], side.Fb[k]) - Fa[k];
            AtA += M.transpose() * M;
            Atb += M.transpose() * r;
            se += r.squaredNorm();
            ++n_vec;
          }
        }
        if (wsum <= 0.0) break;
        const Vec3 x = (xsum - xsum.dot(up[s]) * up[s]).normalized();
        R[s] = rotation_from_axes(up[s], x.cross(up[s]));
        const double prior = n_vec > 0 ? sigma_e * sigma_e / (sigma_p * sigma_p) : 0.0;
        d += (AtA + prior * Eigen::Matrix3d::Identity()).ldlt().solve(Atb - prior * d);
      }
      if (wsum <= 0.0) {
        R[s] = R_before;
        continue;
      }
      if (esum / wsum < opt.hip_heading_min_force || csum < opt.hip_heading_min_coherence) {
        // Too little horizontal acceleration, or the two sides do not agree: not a heading.
        R[s] = R_before;
        std::ostringstream m;
        m.precision(3);
        m << in.topology.segments[s].name
          << " heading: the hips' centre accelerations were not used (rms horizontal force "
          << esum / wsum << " m/s^2, " << opt.hip_heading_min_force << " needed; coherence " << csum
          << ", " << opt.hip_heading_min_coherence << " needed)";
        res.notes.push_back(m.str());
        continue;
      }
      std::string from;
      for (std::size_t si = 0; si < sides.size(); ++si)
        if (used[si]) from += (from.empty() ? "" : " + ") + joints[sides[si].k].name;
      const Mat3 Rn = in.nominal[s].q_si.toRotationMatrix();
      const Quat q_tilt_only(rotation_from_axes(up[s], Rn.transpose() * Vec3::UnitZ()));
      std::ostringstream m;
      m.precision(3);
      m << "centre acceleration of " << from << " seen from both IMUs over the first "
        << opt.hip_heading_window_s
        << " s of walking (vector form of Crabolu et al. 2017), from the neighbour's heading; "
           "segments parallel in the upright stance";
      if (!all_rigid) m << "; the neighbour's mounting is not rigid (soft tissue?)";
      if (!head.method.empty()) m << " (instead of: " << head.method << ")";
      head.estimated = true;
      head.method = m.str();
      head.residual = rsum / wsum;
      head.excitation = esum / wsum;
      head.condition = csum;
      head.change = angle_deg(q_tilt_only, Quat(R[s]));
      head.samples = range_text(onset, end);
      res.segments[s].q_si = Quat(R[s]).normalized();
      changed = true;
      if (n_vec > 0 && all_rigid) {
        const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(AtA);
        const double lmin = std::max(0.0, es.eigenvalues().minCoeff());
        const double lmax = es.eigenvalues().maxCoeff();
        vec_placed[s] = 1;
        vec_delta[s] = d;
        vec_exc[s] = std::sqrt(lmin / n_vec);
        vec_res[s] = std::sqrt(se / n_vec);
        vec_cond[s] = lmax > 0.0 ? std::sqrt(lmin / lmax) : 0.0;
        vec_from[s] = from;
        vec_samples[s] = range_text(onset, end);
      }
    }
  }
  // The lever arms again with the final headings (o = R^T (n - d) turns with them), the
  // places found from the vectors held.
  for (std::size_t s = 0; s < ns; ++s)
    if (vec_placed[s] && vec_exc[s] >= opt.min_vector_excitation &&
        vec_delta[s].norm() <= opt.max_lever_shift) {
      prior_w.segment<3>(3 * s).setConstant(sigma_e * sigma_e / (0.005 * 0.005));
      prior_c.segment<3>(3 * s) = vec_delta[s];
      changed = true;
    }
  if (changed) fit_levers();
  for (std::size_t s = 0; s < ns; ++s) {
    const std::string& name = in.topology.segments[s].name;
    QuantityReport lev{name,     "lever_arms", false,
                       "",       kMissing,     kMissing,
                       kMissing, kMissing,     range_text(res.motion_begin, res.motion_end)};
    bool in_joint = false;
    for (std::size_t k = 0; k < nj; ++k)
      in_joint = in_joint || jp_idx[k] == static_cast<int>(s) || jd_idx[k] == static_cast<int>(s);
    const Eigen::Matrix3d Hs = Hdata.block<3, 3>(3 * s, 3 * s);
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(Hs);
    const double lmin = std::max(0.0, es.eigenvalues().minCoeff());
    const double lmax = es.eigenvalues().maxCoeff();
    const double excitation = lever_use.empty() ? 0.0 : std::sqrt(lmin / lever_use.size());
    const Vec3 d = delta.segment<3>(3 * s);
    if (long_enough && !walking) {
      lev.method =
          "refused: no walking after the still period (standing only); nominal lever arms kept";
      lev.samples = "none";
    } else if (!in_joint && long_enough) {
      lev.method =
          "refused: no joint centre shared with a segment while both move (a segment "
          "at rest, one leg not moving, or no joint in the topology); nominal kept";
      lev.samples = "none";
    } else if (!long_enough || lever_use.empty()) {
      lev.method = "refused: too short (" + std::to_string(motion_s) +
                   " s of motion after the still period); nominal lever arms kept";
      lev.samples = "none";
    } else if (vec_placed[s] && excitation < opt.min_lever_excitation) {
      // Placed from the centre-acceleration vectors of the heading transfer above.
      std::ostringstream m;
      m.precision(3);
      lev.excitation = vec_exc[s];
      lev.residual = vec_res[s];
      lev.condition = vec_cond[s];
      lev.samples = vec_samples[s];
      if (vec_exc[s] < opt.min_vector_excitation) {
        m << "refused: too little motion to place the IMU, also from the centre-acceleration "
             "vectors of "
          << vec_from[s] << " (weakest direction excited " << vec_exc[s] << " 1/s^2, "
          << opt.min_vector_excitation << " needed); nominal lever arms kept";
      } else if (vec_delta[s].norm() > opt.max_lever_shift) {
        m << "refused: the centre-acceleration vectors put the IMU " << vec_delta[s].norm()
          << " m from its nominal place (more than " << opt.max_lever_shift << " m); nominal kept";
      } else {
        lev.estimated = true;
        m << "centre-acceleration vectors of " << vec_from[s]
          << " seen from both IMUs over the first " << opt.hip_heading_window_s
          << " s of walking agree (vector form, Crabolu et al. 2017; the norms of the joint fit "
             "excite this IMU too little: "
          << excitation << " 1/s^2), IMU displacement from its nominal place";
        lev.change = vec_delta[s].norm();
        NominalSegment& out = res.segments[s];
        for (auto& [pname, v] : out.points) v -= vec_delta[s];
        if (std::isfinite(out.imu_height)) out.imu_height += vec_delta[s].y();
      }
      lev.method = m.str();
    } else if (excitation < opt.min_lever_excitation) {
      std::ostringstream m;
      m.precision(3);
      m << "refused: too little motion to place the IMU (weakest direction excited " << excitation
        << " 1/s^2, " << opt.min_lever_excitation
        << " needed: the segment rotates too little, e.g. the pelvis in walking, or does not "
           "move); "
           "nominal lever arms kept";
      lev.method = m.str();
      lev.excitation = excitation;
    } else if (excitation > 0.0 && seg_res[s] / excitation > opt.max_lever_inconsistency) {
      std::ostringstream m;
      m.precision(3);
      m << "refused: the joint accelerations do not agree at all (rms mismatch " << seg_res[s]
        << " m/s^2 after the fit, as much as moving the IMU " << seg_res[s] / excitation
        << " m in its weakest direction; " << opt.max_lever_inconsistency
        << " m allowed: a loose strap or wrong topology?); nominal lever arms kept";
      lev.method = m.str();
      lev.residual = seg_res[s];
      lev.excitation = excitation;
    } else if (lmin > 0.0 && seg_res[s] / std::sqrt(lmin) > opt.max_lever_sd) {
      std::ostringstream m;
      m.precision(3);
      m << "refused: the IMU place is determined to " << seg_res[s] / std::sqrt(lmin)
        << " m (sd, weakest direction), " << opt.max_lever_sd << " m needed; nominal kept";
      lev.method = m.str();
      lev.excitation = excitation;
    } else {
      const bool rigid =
          !(excitation > 0.0 && seg_res[s] / excitation > opt.rigid_lever_inconsistency);
      const bool geometric = opt.lever_arm_place == LeverArmPlace::kGeometric;
      const Vec3 placed =
          geometric ? geometric_place(d, es, lever_use.size(), seg_res[s], sigma_p) : d;
      std::ostringstream m;
      m.precision(3);
      if (d.norm() > opt.max_lever_shift) {  // the fit itself: the data against the geometry
        m << "refused: the fit puts the IMU " << d.norm() << " m from its nominal place (more than "
          << opt.max_lever_shift
          << " m: data inconsistent with the nominal geometry); nominal kept";
        lev.method = m.str();
        lev.excitation = excitation;
        res.reports.push_back(lev);
        continue;
      }
      lev.estimated = true;
      if (rigid) {
        m << "joint-centre accelerations of both segments agree (Seel 2012), Gauss-Newton over "
             "all joints, IMU displacement from its nominal place";
      } else {
        // Random errors average out over the samples (max_lever_sd above); a mismatch that
        // repeats with the gait (soft tissue moving the IMU on the bone) does not, and biases
        // the fit by up to the displacement it amounts to.
        m << "IMU displacement from its nominal place by the joint-centre accelerations of both "
             "segments (Seel 2012, Gauss-Newton over all joints), which do not agree as for a "
             "rigidly mounted IMU (rms mismatch "
          << seg_res[s] << " m/s^2 after the fit, as much as moving the IMU "
          << seg_res[s] / excitation << " m in its weakest direction; above "
          << opt.rigid_lever_inconsistency << " m: soft tissue or a loose strap), ";
        if (geometric) {
          m << "so each direction of the fit (" << d.norm()
            << " m from the nominal place) is weighted by that uncertainty against the "
               "nominal place's (sd "
            << sigma_p << " m): GEOMETRIC place " << placed.norm()
            << " m from the nominal (`--lever-arms effective` keeps the fit)";
        } else {
          // The biased fit is still what makes the joint accelerations of eqs 1-2 agree best,
          // which is all the filters use the lever arms for (docs/calibration.md).
          m << "EFFECTIVE lever arms: the fitted place is the one that makes the joint "
               "accelerations agree best, not the IMU's geometric place (off by several cm)";
        }
      }
      lev.method = m.str();
      lev.change = placed.norm();
      lev.residual = seg_res[s];
      lev.excitation = excitation;
      lev.condition = lmax > 0.0 ? std::sqrt(lmin / lmax) : 0.0;
      NominalSegment& out = res.segments[s];
      for (auto& [pname, v] : out.points) v -= placed;
      if (std::isfinite(out.imu_height)) out.imu_height += placed.y();
    }
    res.reports.push_back(lev);
  }
  return res;
}

}  // namespace kinfuse::core::calib
