// Plausibility and provenance check of a run's input (input_check.hpp).
#include "kinfuse_core/eval/input_check.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>

#include "kinfuse_core/eval/plausibility.hpp"
#include "kinfuse_core/events.hpp"

namespace kinfuse::core::eval {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = 180.0 / kPi;
constexpr double kBlock = 0.1;              // s, the blocks of the slopes
constexpr double kFastGyr = 2000.0 / kDeg;  // rad/s, beyond every body-worn gyroscope's range
constexpr const char* kHypothesis[4] = {"", "x", "y", "z"};
constexpr std::size_t kPivotBlocks = 80;  // pairs of 0.1 s blocks at a still pivot
constexpr double kPivotRatio = 1.4;       // a flip explains the pivot's turns this much better
constexpr double kStillFoot = 1.0;  // rad/s, a foot IMU below it: the foot flat, its ankle still
// The joint centres: a flipped axis leaves this many times the residual of the axis negated back
// (clean walks with mounting errors and soft tissue: at most 1.1), and at least this much more.
constexpr double kJointRatio = 1.5;
constexpr double kJointFloor = 0.005;  // (m/s^2)^2
// The scale of dw/dt fitted at the joint centres beyond which the time column is at another rate
// (clean walks: 0.99-1.05).
constexpr double kJointRateHigh = 1.12;
constexpr double kJointRateLow = 0.9;

bool contains(std::string_view s, std::string_view what) {
  return s.find(what) != std::string_view::npos;
}

const char* level_name(int level) {
  switch (level) {
    case 0:
      return "trunk";
    case 1:
      return "thighs";
    case 2:
      return "shanks";
    case 3:
      return "feet";
    default:
      return "segments";
  }
}

std::string fmt(double v, int precision = 2) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", precision, v);
  return buf;
}

std::string where_of(const std::string& where) {
  return where.empty() ? "" : " (" + where + ")";
}

/// The q_si of a segment's raw model parameters (identity when absent or unreadable: the model
/// plugin reports a malformed one).
Quat q_si_of(const RawParams& params) {
  for (const auto& [key, value] : params) {
    if (key != "q_si" || value.kind != RawValue::Kind::kList || value.items.size() != 4) continue;
    double c[4];
    for (int i = 0; i < 4; ++i) {
      const RawValue& item = value.items[static_cast<std::size_t>(i)];
      char* end = nullptr;
      c[i] = std::strtod(item.scalar.c_str(), &end);
      if (item.kind != RawValue::Kind::kScalar || end == item.scalar.c_str())
        return Quat::Identity();
    }
    Quat q(c[0], c[1], c[2], c[3]);
    if (!(q.norm() > 1e-9)) return Quat::Identity();
    return q.normalized();
  }
  return Quat::Identity();
}

/// The point `name` of a segment's raw model parameters (`points: {name: [x, y, z]}`, IMU ->
/// point in the segment frame); nullopt when absent or unreadable.
std::optional<Vec3> point_of(const RawParams& params, const std::string& name) {
  for (const auto& [key, value] : params) {
    if (key != "points" || value.kind != RawValue::Kind::kMap) continue;
    for (const auto& [joint, p] : value.entries) {
      if (joint != name || p.kind != RawValue::Kind::kList || p.items.size() != 3) continue;
      Vec3 v;
      for (int i = 0; i < 3; ++i) {
        const RawValue& item = p.items[static_cast<std::size_t>(i)];
        char* end = nullptr;
        v[i] = std::strtod(item.scalar.c_str(), &end);
        if (item.kind != RawValue::Kind::kScalar || end == item.scalar.c_str() ||
            !std::isfinite(v[i]))
          return std::nullopt;
      }
      return v;
    }
  }
  return std::nullopt;
}

double slope_of(double num, double den, std::size_t n) {
  return n >= 20 && den > 0.0 ? num / den : kNaN;
}

/// Adds the measured change of a direction against the change the gyroscope predicts.
void add_slope(double& num, double& den, std::size_t& n, const Vec3& a, const Vec3& b,
               const Vec3& theta) {
  const Vec3 ua = a.normalized(), ub = b.normalized();
  const Vec3 mid = (ua + ub).normalized();
  const Vec3 predicted = -theta.cross(mid);
  num += (ub - ua).dot(predicted);
  den += predicted.squaredNorm();
  ++n;
}

/// The gyroscope-predicted turn of a direction `mid` over the rotation `theta` under hypothesis
/// h: as recorded, v' = v x w; with the sensor's axis k negated (F_k), the measured v' = F_k v
/// turns at -(v' x F_k w); with the gyroscope's axis k negated, v' x F_k w.
Vec3 predicted_turn(const Vec3& mid, const Vec3& theta, int h) {
  if (h == 0) return mid.cross(theta);
  Vec3 f = theta;
  f[(h - 1) % 3] = -f[(h - 1) % 3];
  return h <= 3 ? Vec3(-mid.cross(f)) : Vec3(mid.cross(f));
}

const char* kAxisName[3] = {"x", "y", "z"};

constexpr std::uint64_t kFnvPrime = 1099511628211ull;

void hash(std::uint64_t& h, double v) {
  const std::uint64_t bits =
      std::isnan(v) ? 0x7ff8000000000000ull : std::bit_cast<std::uint64_t>(v);
  h ^= bits;
  h *= kFnvPrime;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// RecordingFingerprint

void RecordingFingerprint::add(const Frame& f) {
  if (samples == 0) t_first = f.t;
  t_last = f.t;
  ++samples;
  hash(checksum, f.t);
  for (const ImuSample& s : f.imus)
    for (int k = 0; k < 3; ++k) hash(checksum, s.gyr[k]), hash(checksum, s.acc[k]);
}

std::string RecordingFingerprint::text() const {
  char buf[160];
  std::snprintf(buf, sizeof buf, "samples=%zu t0_s=%.6f duration_s=%.6f checksum=%016llx", samples,
                t_first, t_last - t_first, static_cast<unsigned long long>(checksum));
  return buf;
}

std::optional<RecordingFingerprint> RecordingFingerprint::find_in(std::string_view text) {
  constexpr std::string_view kKey = "# recorded_from:";
  const std::size_t at = text.find(kKey);
  if (at == std::string_view::npos) return std::nullopt;
  std::size_t end = text.find('\n', at);
  const std::string line(text.substr(at + kKey.size(), end == std::string_view::npos
                                                           ? std::string_view::npos
                                                           : end - at - kKey.size()));
  RecordingFingerprint fp;
  unsigned long long checksum = 0;
  double duration = 0.0;
  if (std::sscanf(line.c_str(), " samples=%zu t0_s=%lf duration_s=%lf checksum=%llx", &fp.samples,
                  &fp.t_first, &duration, &checksum) != 4)
    return std::nullopt;
  fp.t_last = fp.t_first + duration;
  fp.checksum = checksum;
  return fp;
}

std::string recorded_from_line(const RecordingFingerprint& fingerprint) {
  return "# recorded_from: " + fingerprint.text() + "\n";
}

// ---------------------------------------------------------------------------------------------
// InputCheck

void InputCheck::Turns::add(const Vec3& a, const Vec3& b, const Vec3& theta) {
  const Vec3 ua = a.normalized(), ub = b.normalized();
  const Vec3 mid = (ua + ub).normalized();
  const Vec3 d = ub - ua;
  dd += d.squaredNorm();
  for (int h = 0; h < kHypotheses; ++h) {
    const Vec3 p = predicted_turn(mid, theta, h);
    dp[static_cast<std::size_t>(h)] += d.dot(p);
    pp[static_cast<std::size_t>(h)] += p.squaredNorm();
    if (h == 0) {
      dp_axis += d.cwiseProduct(p);
      dd_axis += d.cwiseProduct(d);
      pp_axis += p.cwiseProduct(p);
    }
  }
  ++n;
}

double InputCheck::Turns::correlation(int h) const {
  const double den = dd * pp[static_cast<std::size_t>(h)];
  return n >= 200 && den > 0.0 ? dp[static_cast<std::size_t>(h)] / std::sqrt(den) : kNaN;
}

double InputCheck::PivotTurns::correlation(int h) const {
  const auto k = static_cast<std::size_t>(h);
  const double den = dd[k] * pp[k];
  return n >= kPivotBlocks && den > 0.0 ? dp[k] / std::sqrt(den) : kNaN;
}

double InputCheck::PivotTurns::slope(int h) const {
  const auto k = static_cast<std::size_t>(h);
  return n >= kPivotBlocks && pp[k] > 0.0 ? dp[k] / pp[k] : kNaN;
}

double InputCheck::PivotTurns::unexplained(int h) const {
  const auto k = static_cast<std::size_t>(h);
  return n >= kPivotBlocks && dd[k] > 0.0 ? (dd[k] - 2.0 * dp[k] + pp[k]) / dd[k] : kNaN;
}

double InputCheck::Turns::slope(int h) const {
  const double den = pp[static_cast<std::size_t>(h)];
  return n >= 200 && den > 0.0 ? dp[static_cast<std::size_t>(h)] / den : kNaN;
}

InputCheck::InputCheck(const Topology& topology, const RecordingLayout& layout,
                       std::string recording)
    : recording_(recording.empty() ? std::string("the recording") : std::move(recording)),
      switching_policy_(topology.switching.policy),
      still_s_(topology.startup.still_seconds),
      body_mass_kg_(topology.body_mass_kg),
      imu_names_(layout.imu_sources),
      insole_names_(layout.insole_sources) {
  imus_.resize(layout.imu_sources.size());
  gyr_ok_.assign(layout.imu_sources.size(), 0);
  still_force_sum_.assign(layout.insole_sources.size(), 0.0);
  still_force_n_.assign(layout.insole_sources.size(), 0);
  force_seen_.assign(layout.insole_sources.size(), 0);
  cop_sum_.assign(layout.insole_sources.size(), 0.0);
  cop_n_.assign(layout.insole_sources.size(), 0);
  auto index_of = [](const std::vector<std::string>& v, const std::string& x) {
    const auto it = std::find(v.begin(), v.end(), x);
    return it == v.end() ? -1 : static_cast<int>(it - v.begin());
  };
  for (const SegmentSpec& s : topology.segments) {
    Segment seg;
    seg.name = s.name;
    seg.where = s.where;
    seg.imu = s.imu.empty() ? -1 : index_of(layout.imu_sources, s.imu);
    seg.insole = s.insole.empty() ? -1 : index_of(layout.insole_sources, s.insole);
    seg.side = events::side_of_name(s.name);
    seg.level = leg_level(s.name);
    seg.q_si = q_si_of(s.model_params);
    if (seg.insole >= 0 && seg.side > 0 && right_insole_ < 0) right_insole_ = seg.insole;
    if (seg.insole >= 0 && seg.side < 0 && left_insole_ < 0) left_insole_ = seg.insole;
    segments_.push_back(std::move(seg));
  }
  // The same source on two segments.
  for (std::size_t a = 0; a < topology.segments.size(); ++a)
    for (std::size_t b = a + 1; b < topology.segments.size(); ++b) {
      const SegmentSpec& x = topology.segments[a];
      const SegmentSpec& y = topology.segments[b];
      if (!x.imu.empty() && x.imu == y.imu)
        config_warnings_.push_back(
            "segments '" + x.name + "'" + where_of(x.where) + " and '" + y.name + "'" +
            where_of(y.where) + " both read IMU '" + x.imu + "': one IMU cannot follow two " +
            "segments (a copied line in the description? each segment needs its own source)");
      if (!x.insole.empty() && x.insole == y.insole)
        config_warnings_.push_back("segments '" + x.name + "' and '" + y.name +
                                   "' both read insole '" + x.insole +
                                   "': one insole is under one foot (a copied line in the "
                                   "description?)");
    }
  auto segment_of = [&](const std::string& name) {
    for (std::size_t s = 0; s < segments_.size(); ++s)
      if (segments_[s].name == name) return static_cast<int>(s);
    return -1;
  };
  for (const JointSpec& j : topology.joints) {
    if (!contains(j.name, "knee") && !contains(j.name, "hip") && !contains(j.name, "ankle"))
      continue;
    Joint joint;
    joint.name = j.name;
    joint.proximal = segment_of(j.proximal);
    joint.distal = segment_of(j.distal);
    if (joint.proximal < 0 || joint.distal < 0) continue;
    if (segments_[static_cast<std::size_t>(joint.proximal)].imu < 0 ||
        segments_[static_cast<std::size_t>(joint.distal)].imu < 0)
      continue;
    joints_.push_back(std::move(joint));
  }
  // Each shank IMU's pivot: its ankle while the foot's IMU is still (stance). (A thigh's hip
  // is not still enough: the pelvis's own acceleration leaves its turns unexplained.)
  for (std::size_t s = 0; s < segments_.size(); ++s) {
    const Segment& seg = segments_[s];
    if (seg.imu < 0 || seg.level != 2) continue;
    Imu& m = imus_[static_cast<std::size_t>(seg.imu)];
    if (m.pivot >= 0) continue;
    for (const JointSpec& j : topology.joints) {
      if (j.proximal != seg.name) continue;
      const int foot = segment_of(j.distal);
      if (foot < 0 || segments_[static_cast<std::size_t>(foot)].imu < 0) continue;
      const int quiet = segments_[static_cast<std::size_t>(foot)].imu;
      const std::optional<Vec3> o = point_of(topology.segments[s].model_params, j.name);
      if (!o) continue;
      m.pivot = static_cast<int>(s);
      m.quiet_imu = quiet;
      m.pivot_joint = j.name;
      m.o = seg.q_si.conjugate() * *o;
      break;
    }
  }
  // The joint centres seen from both sides.
  std::vector<JointCentreCheck::JointIn> centres;
  for (const JointSpec& j : topology.joints) {
    const int p = segment_of(j.proximal), d = segment_of(j.distal);
    if (p < 0 || d < 0) continue;
    const Segment& sp = segments_[static_cast<std::size_t>(p)];
    const Segment& sd = segments_[static_cast<std::size_t>(d)];
    if (sp.imu < 0 || sd.imu < 0 || sp.imu == sd.imu) continue;
    const std::optional<Vec3> op =
        point_of(topology.segments[static_cast<std::size_t>(p)].model_params, j.name);
    const std::optional<Vec3> od =
        point_of(topology.segments[static_cast<std::size_t>(d)].model_params, j.name);
    if (!op || !od) continue;
    centres.push_back({j.name, static_cast<std::size_t>(sp.imu), static_cast<std::size_t>(sd.imu),
                       sp.q_si.conjugate() * *op, sd.q_si.conjugate() * *od});
  }
  if (!centres.empty()) joint_centres_.emplace(std::move(centres), imus_.size());
}

void InputCheck::expect_recording(std::string description_text, std::string description_name) {
  expected_ = RecordingFingerprint::find_in(description_text);
  expected_name_ = std::move(description_name);
}

void InputCheck::expect_description(const ChosenDescription& d) {
  switch (d.source) {
    case DescriptionSource::kExplicit:
    case DescriptionSource::kBeside: {
      std::ifstream in(d.file);
      std::ostringstream text;
      text << in.rdbuf();
      expect_recording(text.str(), d.file.string());
      return;
    }
    case DescriptionSource::kText:
      expect_recording(d.text, "the recording description");
      return;
    case DescriptionSource::kDriver:
      expect_recording(d.text, "the driver's recording description");
      return;
    case DescriptionSource::kNone:
      return;
  }
}

void InputCheck::close_block(Imu& m) {
  const bool ok = m.block_n > 0;
  const Vec3 acc = ok ? Vec3(m.block_acc / static_cast<double>(m.block_n)) : Vec3::Zero();
  const Vec3 mag = ok ? Vec3(m.block_mag / static_cast<double>(m.block_n)) : Vec3::Zero();
  const bool mag_ok = ok && m.block_mag_ok && mag.norm() > 0.0;
  if (ok && m.prev_ok && mag_ok && m.prev_mag_ok) {
    const Vec3 theta = 0.5 * (m.prev_theta + m.block_theta);  // rotation between block centres
    const double ma = m.prev_mag.norm(), mb = mag.norm();
    const double seen = std::acos(std::clamp(m.prev_mag.dot(mag) / (ma * mb), -1.0, 1.0));
    const double turn = std::max(theta.norm(), seen);
    if (turn > 0.02 && turn < 0.6 && std::abs(ma - mb) < 0.05 * std::max(ma, mb)) {
      add_slope(m.mag_slope.num, m.mag_slope.den, m.mag_slope.n, m.prev_mag, mag, theta);
      m.mag_turns.add(m.prev_mag, mag, theta);
    }
  }
  if (ok && m.prev_ok && m.n > 0) {
    // The accelerometer's direction: gravity where the block means are near the recording's
    // mean |acc| and each other (little linear acceleration).
    const Vec3 theta = 0.5 * (m.prev_theta + m.block_theta);
    const double aa = m.prev_acc.norm(), ab = acc.norm();
    const double ref = m.sum_acc_norm / static_cast<double>(m.n);
    const double seen = aa > 0.0 && ab > 0.0
                            ? std::acos(std::clamp(m.prev_acc.dot(acc) / (aa * ab), -1.0, 1.0))
                            : 0.0;
    const double turn = std::max(theta.norm(), seen);
    if (turn > 0.02 && turn < 0.6 && std::abs(aa - ab) < 0.05 * std::max(aa, ab) &&
        std::abs(aa - ref) < 0.1 * ref && std::abs(ab - ref) < 0.1 * ref)
      m.acc_turns.add(m.prev_acc, acc, theta);
    if (seen > 0.05 && seen < 0.6) {
      // How far the gyroscope turns where the accelerometer's direction turns clearly.
      const double r = std::log2(std::max(theta.norm(), 1e-12) / seen);
      const int b = std::clamp(static_cast<int>(std::floor(4.0 * (r + 10.0))), 0, 63);
      ++m.acc_turn_ratio_bins[static_cast<std::size_t>(b)];
      ++m.acc_turn_blocks;
    }
  }
  const bool pivot_ok = ok && m.pivot >= 0 && m.pivot_block_ok;
  if (pivot_ok && m.prev_ok && m.prev_pivot_ok) {
    // The gravity direction at the pivot under each hypothesis: the sensor's axis negated
    // before the lever arm is removed, or the gyroscope's (its rotation and lever-arm terms).
    const double nb = 1.0 / static_cast<double>(m.block_n);
    const Vec3 theta = 0.5 * (m.prev_theta + m.block_theta);
    const Vec3 a0 = m.prev_acc + m.prev_k[0], b0 = acc + nb * m.block_k[0];
    const double turn = theta.norm();
    const double na = a0.norm(), nb0 = b0.norm();
    if (turn > 0.02 && turn < 0.6 && std::abs(na - kGravity) < 0.15 * kGravity &&
        std::abs(nb0 - kGravity) < 0.15 * kGravity) {
      PivotTurns& t = m.pivot_turns;
      for (int h = 0; h < kHypotheses; ++h) {
        Vec3 a = m.prev_acc, b = acc, th = theta;
        const int axis = (h - 1) % 3;
        if (h >= 1 && h <= 3) a[axis] = -a[axis], b[axis] = -b[axis];
        if (h >= 4) th[axis] = -th[axis];
        const std::size_t kk = h >= 4 ? static_cast<std::size_t>(h - 3) : 0;
        a += m.prev_k[kk];
        b += nb * m.block_k[kk];
        const Vec3 ua = a.normalized(), ub = b.normalized();
        const Vec3 mid = (ua + ub).normalized();
        const Vec3 d = ub - ua, p = mid.cross(th);
        const auto k = static_cast<std::size_t>(h);
        t.dp[k] += d.dot(p);
        t.pp[k] += p.squaredNorm();
        t.dd[k] += d.squaredNorm();
        if (h == 0) {
          t.dp_axis += d.cwiseProduct(p);
          t.dd_axis += d.cwiseProduct(d);
          t.pp_axis += p.cwiseProduct(p);
        }
      }
      ++t.n;
    }
  }
  m.prev_pivot_ok = pivot_ok;
  if (pivot_ok)
    for (std::size_t k = 0; k < 4; ++k) m.prev_k[k] = m.block_k[k] / static_cast<double>(m.block_n);
  for (Vec3& k : m.block_k) k.setZero();
  m.pivot_block_ok = true;
  m.prev_ok = ok;
  m.prev_acc = acc;
  m.prev_mag = mag;
  m.prev_mag_ok = mag_ok;
  m.prev_theta = m.block_theta;
  m.block_acc.setZero();
  m.block_mag.setZero();
  m.block_theta.setZero();
  m.block_n = 0;
  m.block_mag_ok = true;
}

void InputCheck::add(const Frame& f) {
  fingerprint_.add(f);
  if (joint_centres_) joint_centres_->add(f);
  const bool first = frames_ == 0;
  const double dt = first ? 0.0 : f.t - t_prev_;
  if (first) {
    t_first_ = f.t;
    block_start_ = f.t;
  } else if (dt > 0.0 && std::isfinite(dt)) {
    int b = static_cast<int>(std::floor(8.0 * std::log2(dt))) + 160;
    b = std::clamp(b, 0, kDtBins - 1);
    ++dt_bins_[static_cast<std::size_t>(b)];
    if (dt > max_dt_) max_dt_ = dt, max_dt_at_ = t_prev_;
    if (dt > 1.0)
      ++gaps_;
    else
      sum_step_ += dt, ++steps_;
  }
  ++frames_;
  t_prev_ = f.t;
  const bool still = f.t - t_first_ < still_s_;
  const bool gap = dt > 0.5;
  const bool new_block = f.t - block_start_ >= kBlock || gap;
  if (new_block) block_start_ = f.t;

  for (std::size_t i = 0; i < imus_.size() && i < f.imus.size(); ++i) {
    Imu& m = imus_[i];
    const ImuSample& s = f.imus[i];
    const bool ok = s.fresh && s.gyr.allFinite() && s.acc.allFinite();
    gyr_ok_[i] = ok ? 1 : 0;
    if (new_block) {
      close_block(m);
      if (gap) m.prev_ok = false;
    }
    if (!ok) {
      if (!s.fresh) continue;  // a repeated sample: nothing new
      m.block_n = 0;           // a missing one: this block is not complete
      m.prev_ok = false;
      m.prev_gyr_ok = false;
      m.pivot_block_ok = false;
      m.block_acc.setZero(), m.block_mag.setZero(), m.block_theta.setZero();
      continue;
    }
    const double an = s.acc.norm(), gn = s.gyr.norm();
    ++m.n;
    m.sum_acc_norm += an;
    if (gn > kFastGyr && gn < 1e5) ++m.fast_gyr;  // (1e30: garbage, not a unit)
    m.max_gyr = std::max(m.max_gyr, gn);
    if (gn > 0.0 && gn < 1e5) {
      const int b = std::clamp(static_cast<int>(std::floor(4.0 * (std::log2(gn) + 10.0))), 0, 63);
      ++m.rate_bins[static_cast<std::size_t>(b)];
    }
    if (still) {
      ++m.n_still;
      m.sum_acc += s.acc;
      m.sum_gyr += s.gyr;
      m.sum_acc_norm2 += an * an;
      m.sum_gyr_norm += gn;
    }
    m.block_acc += s.acc;
    if (s.mag.allFinite()) {
      m.block_mag += s.mag;
      m.sum_mag_norm += s.mag.norm();
      ++m.n_mag;
    } else
      m.block_mag_ok = false;
    if (!first && !gap) m.block_theta += s.gyr * dt;
    if (m.pivot >= 0) {
      // The lever arm to the pivot, as recorded and with each gyroscope axis negated.
      bool quiet = m.prev_gyr_ok && !first && !gap && dt > 0.0;
      if (m.quiet_imu >= 0) {
        const auto q = static_cast<std::size_t>(m.quiet_imu);
        quiet = quiet && q < f.imus.size() && f.imus[q].gyr.allFinite() &&
                f.imus[q].gyr.norm() < kStillFoot;
      }
      if (quiet) {
        const Vec3 wd = (s.gyr - m.prev_gyr) / dt;
        for (int h = 0; h < 4; ++h) {
          Vec3 w = s.gyr, a = wd;
          if (h > 0) w[h - 1] = -w[h - 1], a[h - 1] = -a[h - 1];
          m.block_k[static_cast<std::size_t>(h)] += a.cross(m.o) + w.cross(w.cross(m.o));
        }
      } else {
        m.pivot_block_ok = false;
      }
      m.prev_gyr = s.gyr;
      m.prev_gyr_ok = true;
    }
    ++m.block_n;
  }

  // Insoles: standing weight, any force at all, single support of each side.
  for (std::size_t k = 0; k < still_force_sum_.size() && k < f.insoles.size(); ++k) {
    const double force = f.insoles[k].force;
    if (!std::isfinite(force)) continue;
    if (std::abs(force) > 1.0) ++force_seen_[k];
    if (force > 20.0 && f.insoles[k].cop.allFinite())
      cop_sum_[k] += f.insoles[k].cop.norm(), ++cop_n_[k];
    if (still) still_force_sum_[k] += force, ++still_force_n_[k];
  }
  if (right_insole_ >= 0 && left_insole_ >= 0) {
    const double w = (std::isfinite(body_mass_kg_) ? body_mass_kg_ : 70.0) * kGravity;
    const double fr = f.insoles[static_cast<std::size_t>(right_insole_)].force;
    const double fl = f.insoles[static_cast<std::size_t>(left_insole_)].force;
    int support = -1;
    if (fr > 0.3 * w && fl < 0.02 * w) support = 0;
    if (fl > 0.3 * w && fr < 0.02 * w) support = 1;
    if (support >= 0)
      for (std::size_t i = 0; i < imus_.size(); ++i) {
        if (!gyr_ok_[i]) continue;
        imus_[i].support_gyr[static_cast<std::size_t>(support)] += f.imus[i].gyr.norm();
        ++imus_[i].support_n[static_cast<std::size_t>(support)];
      }
  }
  // The angular rates of a joint's two segments, in the segment frames.
  if (!still)
    for (Joint& j : joints_) {
      const Segment& p = segments_[static_cast<std::size_t>(j.proximal)];
      const Segment& d = segments_[static_cast<std::size_t>(j.distal)];
      const auto pi = static_cast<std::size_t>(p.imu), di = static_cast<std::size_t>(d.imu);
      if (!gyr_ok_[pi] || !gyr_ok_[di]) continue;
      const Vec3 wp = p.q_si * f.imus[pi].gyr, wd = d.q_si * f.imus[di].gyr;
      j.dot += wp.dot(wd);
      j.pp += wp.squaredNorm();
      j.dd += wd.squaredNorm();
      ++j.n;
    }
}

double InputCheck::correlation(const Joint& j) const {
  if (j.n < 500 || !(j.pp > 0.0) || !(j.dd > 0.0)) return kNaN;
  return j.dot / std::sqrt(j.pp * j.dd);
}

double InputCheck::mag_slope(std::size_t imu) const {
  if (imu >= imus_.size()) return kNaN;
  const Slope& s = imus_[imu].mag_slope;
  return slope_of(s.num, s.den, s.n);
}

double InputCheck::acc_slope(std::size_t imu) const {
  return imu < imus_.size() ? imus_[imu].acc_turns.slope(0) : kNaN;
}

double InputCheck::pivot_correlation(std::size_t imu, int h) const {
  if (imu >= imus_.size() || h < 0 || h >= kHypotheses) return kNaN;
  return imus_[imu].pivot_turns.correlation(h);
}

double InputCheck::turn_correlation(std::size_t imu, int sensor, int h) const {
  if (imu >= imus_.size() || h < 0 || h >= kHypotheses) return kNaN;
  return (sensor == 0 ? imus_[imu].acc_turns : imus_[imu].mag_turns).correlation(h);
}

namespace {

/// The value below which fraction p of a histogram of 1/4 octaves from 2^-10 lies (bin centre).
double octave_percentile(const std::array<std::uint32_t, 64>& bins, double p) {
  std::size_t total = 0;
  for (auto c : bins) total += c;
  if (total == 0) return kNaN;
  std::size_t cum = 0;
  for (std::size_t b = 0; b < bins.size(); ++b) {
    cum += bins[b];
    if (static_cast<double>(cum) >= p * static_cast<double>(total))
      return std::exp2((static_cast<double>(b) + 0.5) / 4.0 - 10.0);
  }
  return std::exp2(6.0);
}

}  // namespace

double InputCheck::acc_turn_ratio(std::size_t i) const {
  const Imu& m = imus_[i];
  return m.acc_turn_blocks >= 50 ? octave_percentile(m.acc_turn_ratio_bins, 0.5) : kNaN;
}

double InputCheck::rate_percentile(std::size_t i, double p) const {
  return octave_percentile(imus_[i].rate_bins, p);
}

InputCheck::Flip InputCheck::flip_of(std::size_t i) const {
  const Imu& m = imus_[i];
  struct Verdict {
    bool known = false, follows = false;  // enough blocks; the direction follows as recorded
    int best = 0, second = 0;
    double c_rec = kNaN, c_best = kNaN, c_second = kNaN;
  };
  // Hypothesis h explains the turns better than as recorded: they follow it (correlation at
  // least 0.8, slope 0.7-1.4) with a third of the unexplained variance or less.
  auto better = [](const Turns& t, int h, double c_rec) {
    const double c = t.correlation(h), sl = t.slope(h);
    return c >= 0.8 && sl > 0.7 && sl < 1.4 && 1.0 - c_rec >= 3.0 * (1.0 - c) && c - c_rec >= 0.005;
  };
  auto judge = [&better](const Turns& t) {
    Verdict v;
    v.c_rec = t.correlation(0);
    if (!std::isfinite(v.c_rec)) return v;
    v.known = true;
    const double s0 = t.slope(0);
    v.follows = v.c_rec >= 0.8 && s0 > 0.7 && s0 < 1.4;
    v.c_best = v.c_rec;
    v.c_second = -2.0;
    for (int h = 1; h < kHypotheses; ++h) {
      const double c = t.correlation(h);
      if (c > v.c_best) {
        v.second = v.best, v.c_second = v.c_best;
        v.best = h, v.c_best = c;
      } else if (c > v.c_second) {
        v.second = h, v.c_second = c;
      }
    }
    if (v.best != 0 && !better(t, v.best, v.c_rec)) v.best = 0;  // none explains it clearly
    return v;
  };
  const Verdict acc = judge(m.acc_turns), mag = judge(m.mag_turns);
  const std::string& src = imu_names_[i];
  auto column = [&](int sensor, int axis) {
    return src + (sensor == 0 ? "_acc_" : sensor == 1 ? "_mag_" : "_gyr_") + kAxisName[axis];
  };
  auto axes = [](const Turns& t) {
    std::string out;
    for (int k = 0; k < 3; ++k) {
      const double den = t.dd_axis[k] * t.pp_axis[k];
      out += std::string(k ? ", " : "") + kAxisName[k] + " " +
             (den > 0.0 ? fmt(t.dp_axis[k] / std::sqrt(den)) : std::string("-"));
    }
    return out;
  };
  auto evidence = [&](int sensor, const Turns& t, const Verdict& v, const std::string& negated) {
    return std::string(sensor == 0 ? "the accelerometer's gravity direction"
                                   : "the magnetometer's field direction") +
           " turns with the gyroscope's prediction at correlation " + fmt(v.c_rec) +
           " as recorded (per axis " + axes(t) + "), " + fmt(v.c_best) + " with " + negated +
           " negated (" + std::to_string(t.n) + " blocks of 0.1 s)";
  };
  Flip f;
  if (mag.known && mag.best != 0) {
    const int h = mag.best;
    const bool gyro = h >= 4;
    const int axis = (h - 1) % 3;
    if (gyro && acc.follows) {
      // The accelerometer follows the gyroscope as recorded: a gyroscope axis cannot be
      // flipped unless its flip does not show in the gravity direction.
      if (1.0 - m.acc_turns.correlation(h) >= 3.0 * (1.0 - acc.c_rec)) return f;
    }
    f.sensor = gyro ? 2 : 1;
    f.axis = axis;
    f.evidence = evidence(1, m.mag_turns, mag, column(f.sensor, axis));
    if (gyro && acc.known && acc.best == h)
      f.evidence += "; " + evidence(0, m.acc_turns, acc, column(2, axis));
    return f;
  }
  if (acc.known && acc.best != 0) {
    const int h = acc.best;
    const bool gyro = h >= 4;
    const int axis = (h - 1) % 3;
    if (gyro && mag.follows) return f;  // the field direction says the gyroscope is right
    f.sensor = gyro ? 2 : 0;
    f.axis = axis;
    f.evidence = evidence(0, m.acc_turns, acc, column(f.sensor, axis));
    const int h2 = acc.second;
    if (h2 != 0 && acc.c_second > acc.c_best - 0.05 && !(h2 >= 4 && mag.follows))
      f.evidence += " (or " + column(h2 >= 4 ? 2 : 0, (h2 - 1) % 3) + " negated, " +
                    fmt(acc.c_second) + ": the accelerometer alone cannot tell them apart)";
    return f;
  }
  // The magnetometer or the joints (rates with the neighbours') clear the gyroscope as recorded.
  bool gyro_cleared = mag.follows;
  for (const Joint& j : joints_) {
    const double c = correlation(j);
    if (std::isfinite(c) && c > 0.2 &&
        (segments_[static_cast<std::size_t>(j.proximal)].imu == static_cast<int>(i) ||
         segments_[static_cast<std::size_t>(j.distal)].imu == static_cast<int>(i)))
      gyro_cleared = true;
  }
  f = pivot_flip(i, gyro_cleared);
  if (f.sensor >= 0) return f;
  return joint_flip(i, gyro_cleared);
}

InputCheck::Flip InputCheck::pivot_flip(std::size_t i, bool gyro_cleared) const {
  const Imu& m = imus_[i];
  const std::string& src = imu_names_[i];
  auto column = [&](int sensor, int axis) {
    return src + (sensor == 0 ? "_acc_" : sensor == 1 ? "_mag_" : "_gyr_") + kAxisName[axis];
  };
  Flip f;
  if (m.pivot < 0) return f;
  // The gravity direction at the pivot (walking: the accelerometer alone carries the segment's
  // own acceleration). The gyroscope's units are checked elsewhere, so the prediction's slope
  // is 1: each hypothesis is scored by the unexplained fraction sum|d - p|^2 / sum|d|^2. A
  // flipped sensor axis explains it at least 1.4 times better than as recorded (and than every
  // other hypothesis; a gyroscope axis only where neither the magnetometer nor the joints clear
  // it: in the shank's sagittal turns a negated x of the accelerometer and a negated z of the
  // gyroscope look alike).
  const PivotTurns& t = m.pivot_turns;
  const double u_rec = t.unexplained(0);
  if (!std::isfinite(u_rec)) return f;
  int best = 0, second = 0;
  double u_best = u_rec, u_second = kNaN;
  for (int h = 1; h < kHypotheses; ++h) {
    if (h >= 4 && gyro_cleared) continue;
    const double u = t.unexplained(h);
    if (!std::isfinite(u)) continue;
    if (u < u_best) {
      second = best, u_second = u_best;
      best = h, u_best = u;
    } else if (!std::isfinite(u_second) || u < u_second) {
      second = h, u_second = u;
    }
  }
  // A gyroscope axis best with a sensor axis as close: name the sensor's, the gyroscope's too.
  int gyro_alt = 0;
  if (best >= 4 && second >= 1 && second <= 3 && u_second <= 1.1 * u_best) {
    gyro_alt = best;
    std::swap(best, second);
    std::swap(u_best, u_second);
  }
  const double c = t.correlation(best), sl = t.slope(best);
  if (best < 1 || best > 3 || !(u_best * kPivotRatio <= u_rec) || !(u_best <= 0.5) || !(c >= 0.8) ||
      !(sl > 0.7 && sl < 1.4))
    return f;
  const int axis = best - 1;
  const Segment& seg = segments_[static_cast<std::size_t>(m.pivot)];
  f.sensor = 0;
  f.axis = axis;
  f.evidence = "the gravity direction at the " + m.pivot_joint +
               " (the specific force moved there from the IMU, a + dw/dt x o + w x (w x o) with "
               "o the IMU -> " +
               m.pivot_joint + " vector of '" + seg.name +
               "', while the foot's IMU turns below 1 rad/s" +
               ") turns with the gyroscope's prediction leaving " + fmt(u_rec) +
               " of its variance unexplained as recorded (correlation " + fmt(t.correlation(0)) +
               ", slope " + fmt(t.slope(0)) + "), " + fmt(u_best) + " with " + column(0, axis) +
               " negated (correlation " + fmt(c) + ", slope " + fmt(sl) + "; " +
               std::to_string(t.n) + " blocks of 0.1 s)";
  if (gyro_alt != 0)
    f.evidence += " (or " + column(2, (gyro_alt - 1) % 3) + " negated, " +
                  fmt(t.unexplained(gyro_alt)) + ": the turns alone cannot tell them apart)";
  return f;
}

double InputCheck::joint_best(std::size_t i, bool gyro_cleared, int& best) const {
  best = 0;
  if (!joint_centres_) return kNaN;
  const JointCentreCheck& jc = *joint_centres_;
  const double c_rec = jc.cost(i, 0);
  if (!std::isfinite(c_rec)) return kNaN;
  double c_best = c_rec;
  for (int h = 1; h < JointCentreCheck::kHypotheses; ++h) {
    if (h >= 4 && gyro_cleared) continue;
    const double c = jc.cost(i, h);
    if (std::isfinite(c) && c < c_best) best = h, c_best = c;
  }
  return c_best;
}

InputCheck::Flip InputCheck::joint_flip(std::size_t i, bool gyro_cleared) const {
  Flip f;
  if (!joint_centres_) return f;
  const JointCentreCheck& jc = *joint_centres_;
  const double c_rec = jc.cost(i, 0);
  // The best hypothesis of this IMU's axes: an accelerometer axis, or a gyroscope axis where
  // neither the magnetometer nor the joints' rates clear the gyroscope (then nothing is said
  // here: the rate checks name a gyroscope).
  int best = 0;
  const double c_best = joint_best(i, gyro_cleared, best);
  if (best < 1 || best > 3 || !(c_best * kJointRatio <= c_rec) || !(c_rec - c_best >= kJointFloor))
    return f;
  // A flipped axis raises its neighbours' residuals too (at the joints they share), though no
  // hypothesis of theirs removes it: where a neighbour's best hypothesis explains more, it is
  // the neighbour's (each judged with its gyroscope as recorded).
  const double ratio = c_rec / c_best;
  for (std::size_t j = 0; j < jc.joints(); ++j) {
    const JointCentreCheck::JointIn& in = jc.joint(j);
    if (in.proximal_imu != i && in.distal_imu != i) continue;
    const std::size_t k = in.proximal_imu == i ? in.distal_imu : in.proximal_imu;
    int kb = 0;
    const double kc = joint_best(k, true, kb);
    if (kb >= 1 && kb <= 3 && std::isfinite(kc) && jc.cost(k, 0) / kc > ratio) return f;
  }
  const std::string& src = imu_names_[i];
  const int axis = best - 1;
  std::string others;
  for (int h = 1; h <= 3; ++h)
    if (h != best)
      others += (others.empty() ? "" : ", ") + src + "_acc_" + kAxisName[h - 1] + " " +
                fmt(jc.cost(i, h), 3);
  f.sensor = 0;
  f.axis = axis;
  f.from_turns = false;
  f.evidence = "at the " + jc.joints_of(i) + " the norms from both sides differ by " +
               fmt(c_rec, 3) +
               " (m/s^2)^2 (mean square per 0.05 s block, lever arms and the scale "
               "of dw/dt fitted) as recorded, by " +
               fmt(c_best, 3) + " with " + src + "_acc_" + kAxisName[axis] + " negated (" + others +
               " with the other axes negated; " + std::to_string(jc.blocks_of(i)) + " blocks)";
  return f;
}

std::string InputCheck::flip_warning(std::size_t i, const Flip& f) const {
  const std::string& src = imu_names_[i];
  std::string who;
  for (const Segment& seg : segments_)
    if (seg.imu == static_cast<int>(i)) {
      who = "segment '" + seg.name + "'" + where_of(seg.where) + ", ";
      break;
    }
  const char* sensor = f.sensor == 0 ? "acc" : f.sensor == 1 ? "mag" : "gyr";
  const std::string column = src + "_" + sensor + "_" + kAxisName[f.axis];
  const char* other = f.sensor != 2        ? "its gyroscope"
                      : imus_[i].n_mag > 0 ? "its accelerometer and magnetometer"
                                           : "its accelerometer";
  const char* physics =
      f.from_turns
          ? "the gyroscope predicts how a world-fixed direction turns in the IMU (dv/dt = v x w), "
            "and "
          : "the specific force moved from two IMUs to the joint centre between their segments "
            "(f + dw/dt x o + w x (w x o), o the IMU -> centre) has one norm from both sides, "
            "and ";
  return who + "IMU '" + src + "' (" + column + "_*): the sign of " + column +
         " is flipped, the IMU's axes no longer form a right-handed frame with " + other + ": " +
         physics + f.evidence + "; negate the column (or correct the driver's axis map)";
}

InputCheck::Standing InputCheck::standing(std::size_t i) const {
  const Imu& m = imus_[i];
  Standing st;
  st.known = m.n_still >= 10;
  if (!st.known) return st;
  const double n = static_cast<double>(m.n_still);
  st.acc = m.sum_acc / n;
  st.norm = st.acc.norm();
  st.gyr = m.sum_gyr_norm / n;
  const double sd = std::sqrt(std::max(0.0, m.sum_acc_norm2 / n - st.norm * st.norm));
  st.still = sd < 0.05 * st.norm;
  return st;
}

double InputCheck::median_step() const {
  std::size_t total = 0;
  for (auto c : dt_bins_) total += c;
  std::size_t cum = 0;
  for (int b = 0; b < kDtBins && total > 0; ++b) {
    cum += dt_bins_[static_cast<std::size_t>(b)];
    if (2 * cum >= total) return std::exp2((b - 160 + 0.5) / 8.0);
  }
  return kNaN;
}

double InputCheck::mean_step() const {
  return steps_ > 0 ? sum_step_ / static_cast<double>(steps_) : kNaN;
}

void InputCheck::provenance_warnings(std::vector<std::string>& w) const {
  if (expected_) {
    const RecordingFingerprint& e = *expected_;
    const RecordingFingerprint& f = fingerprint_;
    if (e.checksum != f.checksum) {
      std::string diff;
      if (e.samples != f.samples)
        diff = std::to_string(e.samples) + " samples there, " + std::to_string(f.samples) + " here";
      else if (std::abs((e.t_last - e.t_first) - (f.t_last - f.t_first)) > 1e-6)
        diff = fmt(e.t_last - e.t_first) + " s there, " + fmt(f.t_last - f.t_first) + " s here";
      else if (std::abs(e.t_first - f.t_first) > 1e-6)
        diff =
            "starting at t = " + fmt(e.t_first, 3) + " s there, " + fmt(f.t_first, 3) + " s here";
      else
        diff = "the same length, other samples (checksum " +
               e.text().substr(e.text().rfind('=') + 1) + " there, " +
               f.text().substr(f.text().rfind('=') + 1) + " here)";
      w.push_back(expected_name_ + " was calibrated on another recording than " + recording_ +
                  " (" + diff +
                  "): a mounting is only valid for the session it was measured in (the IMUs "
                  "are put on anew, another subject has other lever arms); calibrate this "
                  "recording, or ignore this if it is the same session's other trial");
    }
  }
}

void InputCheck::time_warnings(std::vector<std::string>& w) const {
  const double median_dt = median_step(), mean_step = this->mean_step();
  // Body-worn IMUs sample at 10 Hz or more: a median step of 0.2 s or longer is another unit.
  if (std::isfinite(median_dt) && median_dt >= 0.2) {
    const double in_ms = median_dt * 1e-3, in_us = median_dt * 1e-6;
    const std::string unit =
        in_ms >= 1e-3 && in_ms <= 0.1 ? "milliseconds (a step of " + fmt(1000.0 * in_ms, 2) +
                                            " ms: " + fmt(1.0 / in_ms, 0) + " Hz)"
        : in_us >= 1e-3 && in_us <= 0.1 ? "microseconds (a step of " + fmt(1000.0 * in_us, 2) +
                                              " ms: " + fmt(1.0 / in_us, 0) + " Hz)"
                                        : "sample numbers or another unit than seconds";
    w.push_back(recording_ + ": the time column's median step is " + fmt(median_dt, 3) + " s (" +
                fmt(1.0 / median_dt, 2) +
                " Hz; body-worn IMUs sample at 10 Hz or more): it looks like " + unit +
                ", read as seconds; the filters integrate every step as that long (write the "
                "time in seconds under t_s)");
    return;
  }
  if (std::isfinite(median_dt) && max_dt_ > 1.0 && max_dt_ > 50.0 * median_dt) {
    const std::string size = max_dt_ >= 3600.0 ? fmt(max_dt_ / 3600.0, 1) + " h"
                             : max_dt_ >= 60.0 ? fmt(max_dt_ / 60.0, 1) + " min"
                                               : fmt(max_dt_, 1) + " s";
    w.push_back(recording_ + ": the time column jumps by " + fmt(max_dt_, 1) + " s (" + size +
                ") after t = " + fmt(max_dt_at_, 3) + " s" +
                (gaps_ > 1 ? " (" + std::to_string(gaps_) + " steps over 1 s in all)" : "") +
                ", where its steps are " + fmt(1000.0 * mean_step, 2) + " ms on average" +
                ": a gap in the recording, or a clock that jumped; the filters integrate "
                "the gyroscopes across it as if the body had moved for that long (split the "
                "recording at the gap, or correct the time column)");
  }
}

std::vector<InputCheck::Against> InputCheck::against() const {
  std::vector<Against> out;
  for (const Joint& j : joints_) {
    const double c = correlation(j);
    if (c < -0.2) out.push_back({&j, c, false});
  }
  return out;
}

void InputCheck::unit_warnings(std::vector<std::string>& w, std::size_t i, bool& acc_unit_wrong,
                               bool& gyr_unit_wrong, const Flip& flip) const {
  const Imu& m = imus_[i];
  const std::string& src = imu_names_[i];
  const Standing st = standing(i);
  const bool standing_still = st.still;
  const double still_norm = st.norm;
  const double mean_acc = m.sum_acc_norm / static_cast<double>(m.n);
  const std::string acc_evidence =
      standing_still ? "standing |acc| " + fmt(still_norm) : "mean |acc| " + fmt(mean_acc);
  if (mean_acc > 0.6 && mean_acc < 1.8) {
    acc_unit_wrong = true;
    w.push_back("IMU '" + src + "': " + acc_evidence + " (" + src +
                "_acc_*): the accelerometer looks like g, not m/s^2 (gravity reads 9.81 "
                "m/s^2); name its columns _g, or multiply them by 9.81");
  } else if (mean_acc > 55.0 && mean_acc < 180.0) {
    acc_unit_wrong = true;
    w.push_back("IMU '" + src + "': " + acc_evidence + " m/s^2 (" + src +
                "_acc_*): the accelerometer looks like m/s^2 read as g (9.81 times too "
                "large); name its columns _m_s2");
  }
  // The gyroscope against the directions it turns: the magnetometer's (a flipped axis found
  // by the handedness check taken into account), else the accelerometer's where it turns
  // clearly (linear acceleration included: 0.1-2.5 times as far for consistent units).
  double s = mag_slope(i);
  if (flip.sensor == 1 || flip.sensor == 2)
    s = m.mag_turns.slope(flip.sensor == 1 ? 1 + flip.axis : 4 + flip.axis);
  const std::string slope_source = "magnetometer";
  const double still_gyr = st.known ? st.gyr : kNaN;
  const double fast_frac = static_cast<double>(m.fast_gyr) / static_cast<double>(m.n);
  const double ratio = std::isfinite(s) ? kNaN : acc_turn_ratio(i);
  const double p99 = rate_percentile(i, 0.99);
  const std::string acc_turns =
      std::isfinite(ratio)
          ? "where its accelerometer's direction turns by 0.05-0.6 rad in 0.1 s (" +
                std::to_string(m.acc_turn_blocks) + " blocks), the gyroscope "
          : std::string();
  if (std::isfinite(s) && s > 10.0) {
    gyr_unit_wrong = true;
    w.push_back("IMU '" + src + "' (" + src + "_gyr_*): its " + slope_source + " turns " +
                fmt(s, 0) + " times as far as the gyroscope says (largest rate " + fmt(m.max_gyr) +
                " rad/s = " + fmt(m.max_gyr * kDeg, 1) +
                " deg/s): the gyroscope looks like rad/s read as deg/s (57.3 times too "
                "small); name its columns _rad_s");
  } else if (std::isfinite(ratio) && ratio < 0.05 && p99 < 0.3) {
    gyr_unit_wrong = true;
    w.push_back("IMU '" + src + "' (" + src + "_gyr_*): " + acc_turns + "turns " +
                fmt(1.0 / ratio, 0) +
                " times less far (median; 0.1-2.5 times as far with consistent units), and 99 % "
                "of its rates stay below " +
                fmt(p99, 3) + " rad/s = " + fmt(p99 * kDeg, 1) +
                " deg/s (a moving body segment turns at 1-10 rad/s): the gyroscope looks like "
                "rad/s read as deg/s (57.3 times too small); name its columns _rad_s");
  } else if ((std::isfinite(s) && s < 0.1) || fast_frac > 0.5 ||
             (standing_still && still_gyr > 1.0) || (std::isfinite(ratio) && ratio > 8.0)) {
    gyr_unit_wrong = true;
    std::string evidence;
    if (std::isfinite(s) && s < 0.1)
      evidence = "the gyroscope says it turns " + fmt(1.0 / s, 0) + " times as far as its " +
                 slope_source + " shows; ";
    if (std::isfinite(ratio) && ratio > 8.0)
      evidence = acc_turns + "turns " + fmt(ratio, 0) +
                 " times as far (median; 0.1-2.5 with consistent units); ";
    if (fast_frac > 0.0)
      evidence += fmt(100.0 * fast_frac, 1) + " % of its rates beyond 2000 deg/s (up to " +
                  fmt(m.max_gyr, 0) + " rad/s); ";
    if (standing_still)
      evidence += "standing |gyr| " + fmt(still_gyr) + " rad/s with a still accelerometer; ";
    w.push_back("IMU '" + src + "' (" + src + "_gyr_*): " + evidence +
                "the gyroscope looks like deg/s read as rad/s (57.3 times too large); name "
                "its columns _deg_s");
  }
}

bool InputCheck::gravity_warning(std::vector<std::string>& w, std::size_t i, const Segment& seg,
                                 std::vector<Against>& against) const {
  const std::string& src = imu_names_[i];
  const Vec3 still_acc = standing(i).acc;
  const Vec3 up = (seg.q_si * still_acc).normalized();
  const double angle = kDeg * std::acos(std::clamp(up.y(), -1.0, 1.0));
  if (angle > 150.0) {
    // Upside down (the gyroscope turned too: its joints' rates point against their
    // neighbours') or an accelerometer whose signs are flipped (the gyroscope agrees).
    std::string against_here, with_here;
    for (std::size_t k = 0; k < against.size(); ++k)
      if (segments_[static_cast<std::size_t>(against[k].joint->proximal)].imu == seg.imu ||
          segments_[static_cast<std::size_t>(against[k].joint->distal)].imu == seg.imu) {
        against[k].explained = true;
        against_here +=
            (against_here.empty() ? "" : ", ") + against[k].joint->name + " " + fmt(against[k].c);
      }
    for (const Joint& j : joints_) {
      const double c = correlation(j);
      if (std::isfinite(c) && c > 0.2 &&
          (segments_[static_cast<std::size_t>(j.proximal)].imu == seg.imu ||
           segments_[static_cast<std::size_t>(j.distal)].imu == seg.imu))
        with_here += (with_here.empty() ? "" : ", ") + j.name + " " + fmt(c);
    }
    int axis = 0;
    still_acc.cwiseAbs().maxCoeff(&axis);
    const std::string column = src + "_acc_" + kHypothesis[axis + 1];
    std::string msg = "segment '" + seg.name + "'" + where_of(seg.where) +
                      ": standing gravity in IMU '" + src + "' is " + fmt(angle, 0) +
                      " deg from the segment's vertical (Y) under its q_si";
    if (!against_here.empty())
      msg += ", and its angular rate turns against its neighbours' (correlation " + against_here +
             "; positive for a joint's two segments): the IMU is mounted upside down "
             "against its q_si (rotated 180 deg; kinfuse calibrate measures it)";
    else if (!with_here.empty())
      msg +=
          ", while its gyroscope turns with its neighbours as its q_si says "
          "(correlation " +
          with_here + "): its accelerometer's sign is flipped (" + column +
          ", which carries gravity standing, or all three axes)";
    else
      msg +=
          ": the IMU is mounted upside down against its q_si, or its accelerometer's "
          "sign is flipped (" +
          column + ", which carries gravity standing, or all three axes)";
    w.push_back(msg);
    return true;
  }
  if (angle > 35.0)
    w.push_back("segment '" + seg.name + "'" + where_of(seg.where) + ": standing gravity in IMU '" +
                src + "' is " + fmt(angle, 0) +
                " deg from the segment's vertical (Y) under its q_si (an upright stance "
                "is within about 15): the description is from another subject or session, "
                "or the IMU moved or is another segment's; calibrate this recording");
  return false;
}

void InputCheck::joint_rate_warning(std::vector<std::string>& w) const {
  if (!joint_centres_) return;
  const JointCentreCheck& jc = *joint_centres_;
  const double s = jc.time_scale();
  if (!std::isfinite(s) || !((s >= kJointRateHigh && s < 3.0) || (s <= kJointRateLow && s > 0.3)))
    return;
  // Most joints on their own agree.
  std::size_t judged = 0, agree = 0;
  double lo = kNaN, hi = kNaN;
  std::string names;
  for (std::size_t j = 0; j < jc.joints(); ++j) {
    const double sj = jc.time_scale(j);
    if (!std::isfinite(sj)) continue;
    ++judged;
    if ((s > 1.0 && sj > 1.05) || (s < 1.0 && sj < 0.95)) ++agree;
    lo = std::isfinite(lo) ? std::min(lo, sj) : sj;
    hi = std::isfinite(hi) ? std::max(hi, sj) : sj;
    names += (names.empty() ? "" : ", ") + jc.joint(j).name;
  }
  if (2 * agree < judged + 1) return;
  const double mean_step = this->mean_step();
  w.push_back(recording_ + ": the accelerometers' tangential acceleration at the joint centres (" +
              names +
              "; the specific force moved from both sides' IMUs to a centre, f + dw/dt x o + "
              "w x (w x o), has one norm) is " +
              fmt(s) +
              " times the gyroscopes' dw/dt x o with dw/dt from the time column (each "
              "joint " +
              fmt(lo) + "-" + fmt(hi) +
              "; 1 when the time column is right: the centripetal term w x (w x o) needs no "
              "time): the time column runs at another rate than the data (its steps of " +
              fmt(1000.0 * mean_step, 2) + " ms would be about " + fmt(1000.0 * mean_step / s, 2) +
              " ms); check the sample rate the time column was made with");
}

bool InputCheck::rate_warning(std::vector<std::string>& w, std::vector<double> rate_slopes,
                              std::size_t from_acc) const {
  const std::size_t rate_imus = rate_slopes.size();
  const double mean_step = this->mean_step();
  if (rate_imus >= 2) {
    std::sort(rate_slopes.begin(), rate_slopes.end());
    const double med = rate_slopes[rate_slopes.size() / 2];
    const double lo = rate_slopes.front(), hi = rate_slopes.back();
    const bool off = (med > 1.18 && med < 1.8) || (med > 0.5 && med < 0.9);
    if (off && hi / lo < 1.25) {
      w.push_back(
          recording_ + ": every IMU's gyroscope turns " + fmt(1.0 / med) + " times as far as its " +
          (from_acc == 0           ? "magnetometer shows"
           : from_acc == rate_imus ? "accelerometer's gravity direction shows"
                                   : "magnetometer (or accelerometer) shows") +
          " (" + std::to_string(rate_imus) + " IMUs, " + fmt(1.0 / hi) + "-" + fmt(1.0 / lo) +
          "): the time column runs at another rate than the data (its steps of " +
          fmt(1000.0 * mean_step, 2) + " ms would be about " + fmt(1000.0 * mean_step * med, 2) +
          " ms); check the sample rate the time column was made with");
      return true;
    }
  }
  return false;
}

void InputCheck::joint_warnings(std::vector<std::string>& w,
                                const std::vector<Against>& against) const {
  std::string against_evidence;
  for (const Against& a : against)
    against_evidence += (against_evidence.empty() ? "" : ", ") + a.joint->name + " " + fmt(a.c);
  auto seg_imu = [&](int s) {
    const Segment& g = segments_[static_cast<std::size_t>(s)];
    return "'" + g.name + "' (IMU '" + imu_names_[static_cast<std::size_t>(g.imu)] + "')";
  };
  const Joint* r_knee = nullptr;
  const Joint* l_knee = nullptr;
  for (const Against& a : against)
    if (const Joint* j = a.joint; contains(j->name, "knee")) {
      const int side = events::side_of_name(j->name);
      if (side > 0) r_knee = j;
      if (side < 0) l_knee = j;
    }
  const bool thighs_swapped = r_knee && l_knee &&
                              segments_[static_cast<std::size_t>(r_knee->proximal)].level == 1 &&
                              segments_[static_cast<std::size_t>(l_knee->proximal)].level == 1;
  if (thighs_swapped)
    w.push_back(
        "the thighs' IMUs look swapped between left and right: each knee's thigh turns "
        "against its shank (correlation of their angular rates in the segment frames " +
        against_evidence +
        "; a knee's are positive, 0.2-0.4 walking), as the other "
        "leg's thigh would: " +
        seg_imu(r_knee->proximal) + " and " + seg_imu(l_knee->proximal) +
        "; swap their imu: sources");
  for (std::size_t k = 0; k < against.size(); ++k) {
    const Joint* j = against[k].joint;
    if (against[k].explained || (thighs_swapped && (j == r_knee || j == l_knee))) continue;
    w.push_back(j->name + ": the angular rates of " + seg_imu(j->proximal) + " and " +
                seg_imu(j->distal) + " point against each other in the segment frames " +
                "(correlation " + fmt(against[k].c) +
                ", positive for a joint's two segments): one IMU is rotated by about 180 deg "
                "against its q_si (upside down), or it is the other leg's");
  }
}

void InputCheck::insole_warnings(std::vector<std::string>& w) const {
  const bool follows_load = switching_policy_ != "fixed";
  std::string silent, any_insole;
  std::size_t insoles_used = 0;
  for (const Segment& seg : segments_) {
    if (seg.insole < 0) continue;
    ++insoles_used;
    const auto k = static_cast<std::size_t>(seg.insole);
    if (force_seen_[k] == 0)
      silent += (silent.empty() ? "" : ", ") + insole_names_[k] + " (" + seg.name + ")";
  }
  if (follows_load && insoles_used > 0 && !silent.empty())
    w.push_back("switching policy '" + switching_policy_ + "' follows the insoles' load, but " +
                silent + " carr" + (silent.find(',') == std::string::npos ? "ies" : "y") +
                " no force in " + recording_ +
                " (every sample missing or below 1 N): the root stays where it started, a "
                "fixed root held still through every swing; give the insole columns, or use a "
                "free-base root (switching.policy=fixed with a pelvis root)");
  for (std::size_t k = 0; k < cop_n_.size(); ++k) {
    if (cop_n_[k] < 100) continue;
    const double mean = cop_sum_[k] / static_cast<double>(cop_n_[k]);
    if (mean > 1.5)
      w.push_back("insole '" + insole_names_[k] + "' (" + insole_names_[k] +
                  "_cop_*): its centre of pressure lies " + fmt(mean, 1) +
                  " m from the foot's origin on average while loaded (a foot is about 0.3 m "
                  "long): the centre of pressure looks like millimetres, not metres; divide it "
                  "by 1000 (the chain puts the foot's contact point there)");
  }
  if (std::isfinite(body_mass_kg_) && right_insole_ >= 0 && left_insole_ >= 0) {
    const auto r = static_cast<std::size_t>(right_insole_),
               l = static_cast<std::size_t>(left_insole_);
    if (still_force_n_[r] >= 10 && still_force_n_[l] >= 10) {
      const double weight = still_force_sum_[r] / static_cast<double>(still_force_n_[r]) +
                            still_force_sum_[l] / static_cast<double>(still_force_n_[l]);
      const double kg = weight / kGravity;
      const double ratio = kg / body_mass_kg_;
      if (ratio > 0.8 / kGravity && ratio < 1.25 / kGravity)
        w.push_back("insoles '" + insole_names_[r] + "' and '" + insole_names_[l] +
                    "': they weigh " + fmt(kg, 1) + " kg standing, " + fmt(ratio, 3) +
                    " times the description's " + fmt(body_mass_kg_, 1) +
                    " kg (1/9.81 = 0.102): the forces look like kilograms-force, not newtons; "
                    "multiply them by 9.81 (the gait events' load thresholds are fractions "
                    "of the weight)");
      else if (kg > 5.0 && (kg < 0.8 * body_mass_kg_ || kg > 1.25 * body_mass_kg_))
        w.push_back("body: mass " + fmt(body_mass_kg_, 1) + " kg in the description, but the " +
                    "insoles weigh " + fmt(kg, 1) + " kg standing (" + insole_names_[r] + " + " +
                    insole_names_[l] +
                    "): the description is another subject's (the gait events' load "
                    "thresholds are fractions of this weight)");
    }
  }
}

void InputCheck::side_warnings(std::vector<std::string>& w) const {
  if (right_insole_ >= 0 && left_insole_ >= 0) {
    std::vector<const Segment*> wrong;
    std::size_t judged = 0;
    std::string evidence;
    for (const Segment& seg : segments_) {
      // Feet and shanks swing much faster than they turn in stance; thighs do not (the knees
      // above tell a thigh of the other leg).
      if (seg.imu < 0 || seg.side == 0 || seg.level < 2) continue;
      const Imu& m = imus_[static_cast<std::size_t>(seg.imu)];
      if (m.support_n[0] < 200 || m.support_n[1] < 200) continue;
      const double in_right = m.support_gyr[0] / static_cast<double>(m.support_n[0]);
      const double in_left = m.support_gyr[1] / static_cast<double>(m.support_n[1]);
      const double own = seg.side > 0 ? in_right : in_left;
      const double other = seg.side > 0 ? in_left : in_right;
      ++judged;
      if (own > 1.3 * other) {
        wrong.push_back(&seg);
        evidence += (evidence.empty() ? "" : "; ") + seg.name + " (IMU '" +
                    imu_names_[static_cast<std::size_t>(seg.imu)] + "') " + fmt(own) +
                    " rad/s in its own side's single support, " + fmt(other) + " in the other's";
      }
    }
    if (!wrong.empty() && judged >= 2 && wrong.size() == judged) {
      w.push_back("insoles '" + insole_names_[static_cast<std::size_t>(right_insole_)] +
                  "' (right) and '" + insole_names_[static_cast<std::size_t>(left_insole_)] +
                  "' (left) look swapped between the feet: every foot's and shank's IMU turns "
                  "fastest while its own side's insole alone is loaded, i.e. swings then (" +
                  evidence + "); the gait events and the root follow the wrong foot");
    } else if (!wrong.empty()) {
      // Pairs of the same level swapped (both thighs), else single segments.
      std::vector<bool> told(wrong.size(), false);
      for (std::size_t a = 0; a < wrong.size(); ++a)
        for (std::size_t b = a + 1; b < wrong.size(); ++b)
          if (!told[a] && !told[b] && wrong[a]->level == wrong[b]->level &&
              wrong[a]->side == -wrong[b]->side) {
            told[a] = told[b] = true;
            w.push_back("the " + std::string(level_name(wrong[a]->level)) +
                        "' IMUs look swapped between left and right: '" + wrong[a]->name +
                        "' reads IMU '" + imu_names_[static_cast<std::size_t>(wrong[a]->imu)] +
                        "' and '" + wrong[b]->name + "' IMU '" +
                        imu_names_[static_cast<std::size_t>(wrong[b]->imu)] +
                        "', each swinging while the other leg swings (" + evidence +
                        "); swap their imu: sources");
          }
      for (std::size_t a = 0; a < wrong.size(); ++a)
        if (!told[a])
          w.push_back("segment '" + wrong[a]->name + "'" + where_of(wrong[a]->where) +
                      ": its IMU '" + imu_names_[static_cast<std::size_t>(wrong[a]->imu)] +
                      "' swings while the other leg swings (" + evidence +
                      "): it is the other side's IMU, or the insoles are swapped");
    }
  }
}

std::vector<std::string> InputCheck::warnings() const {
  std::vector<std::string> w = config_warnings_;
  if (frames_ == 0) return w;
  provenance_warnings(w);
  time_warnings(w);
  std::vector<Against> turned = against();
  std::vector<double> rate_slopes;
  std::size_t rate_from_acc = 0;
  for (std::size_t i = 0; i < imus_.size(); ++i) {
    const Imu& m = imus_[i];
    if (m.n == 0) continue;
    const Flip flip = flip_of(i);
    bool acc_unit_wrong = false, gyr_unit_wrong = false;
    unit_warnings(w, i, acc_unit_wrong, gyr_unit_wrong, flip);
    // The slope for the time check under the hypothesis found (as recorded without a flip).
    const int h = flip.sensor < 0 ? 0 : flip.sensor == 2 ? 4 + flip.axis : 1 + flip.axis;
    const double s_mag = m.mag_turns.slope(flip.sensor == 0 ? 0 : h);
    const double s_acc = m.acc_turns.slope(flip.sensor == 1 ? 0 : h);
    if (!gyr_unit_wrong && std::isfinite(s_mag)) {
      rate_slopes.push_back(s_mag);
    } else if (!gyr_unit_wrong && !acc_unit_wrong && std::isfinite(s_acc) &&
               m.acc_turns.correlation(flip.sensor == 1 ? 0 : h) >= 0.85) {
      rate_slopes.push_back(s_acc);
      ++rate_from_acc;
    }
    // Standing gravity against each segment's q_si.
    bool told = false;
    if (standing(i).still && !acc_unit_wrong)
      for (const Segment& seg : segments_)
        if (seg.imu == static_cast<int>(i) && seg.level >= 0)
          told = gravity_warning(w, i, seg, turned) || told;
    // A flipped axis (the vertical one of a leg segment is told above).
    if (flip.sensor >= 0 && !(told && flip.sensor == 0) && !gyr_unit_wrong) {
      w.push_back(flip_warning(i, flip));
      if (flip.sensor == 2)  // its joints' rates point against each other for this reason
        for (Against& a : turned)
          if (segments_[static_cast<std::size_t>(a.joint->proximal)].imu == static_cast<int>(i) ||
              segments_[static_cast<std::size_t>(a.joint->distal)].imu == static_cast<int>(i))
            a.explained = true;
    }
  }
  if (!rate_warning(w, std::move(rate_slopes), rate_from_acc)) joint_rate_warning(w);
  joint_warnings(w, turned);
  insole_warnings(w);
  side_warnings(w);
  return w;
}

}  // namespace kinfuse::core::eval
