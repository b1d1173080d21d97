// The kinematic-chain engine (chain.hpp): build, start-up, one time step.
#include "kinfuse_core/chain.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "filter_guard.hpp"
#include "heading_gauge.hpp"
#include "joint_constraint.hpp"
#include "kinfuse/errors.hpp"
#include "kinfuse/heading_shift.hpp"
#include "kinfuse/kinematics.hpp"
#include "mag_gate.hpp"
#include "vendor_follow.hpp"

namespace kinfuse::core {
namespace {

/// A segment's `magnetometer:` (topology.hpp).
constexpr std::uint8_t kMagUse = 0, kMagOff = 1, kMagAuto = 2;
/// s: a gyroscope missing this long restarts the segment's filter when it comes back (a filter
/// coasting on its last rate and rate derivative is tens of degrees off after a second of
/// walking). Shorter silences (lost samples, a loaded receiver releasing frames without some
/// sensors for a few tenths of a second) are bridged: a restart also forgets what the filter
/// learned (its gyroscope bias, the mean of its accelerometer model).
constexpr double kSilentRestart = 1.0;

std::string where_of(const std::string& where) {
  return where.empty() ? "" : " (" + where + ")";
}

/// One entry of a precomputed walk: segment `segment` is entered from `parent` through the joint
/// whose centre is point `entry` of this segment's model and point `parent_exit` of the parent's.
struct WalkStep {
  int segment = 0;
  int parent = -1;      ///< -1 for the root
  PointId entry;        ///< own point of the entry joint (root: PointId::contact() or none())
  PointId parent_exit;  ///< parent's point of the same joint
};

/// One segment's runtime parts.
struct SegmentRuntime {
  std::shared_ptr<SegmentModel> model;
  std::shared_ptr<Filter> filter;
  Quat q_si = Quat::Identity();
  int imu = -1;     ///< index into Frame::imus
  int insole = -1;  ///< index into Frame::insoles, -1 if none
};

/// The joint's point index in each of its two segments.
struct JointRuntime {
  int proximal = 0, distal = 0;          ///< segment indices
  PointId proximal_point, distal_point;  ///< the joint's point in each of the two models
  ClinicalSigns signs;
};

/// A constrained joint's runtime parts.
struct ConstraintRuntime {
  std::size_t joint = 0;
  bool hinge = false;  ///< false: spherical (nothing beyond the acceleration hand-on)
  HingeSettings settings;
  HingeState state;
  OrientationCorrectable* proximal = nullptr;  ///< the filters' capability (nullptr: none)
  OrientationCorrectable* distal = nullptr;
};

int index_of(const std::vector<std::string>& v, const std::string& name) {
  const auto it = std::find(v.begin(), v.end(), name);
  return it == v.end() ? -1 : static_cast<int>(it - v.begin());
}

std::string point_list(const SegmentModel& m) {
  std::string s;
  for (std::size_t i = 0; i < m.point_count(); ++i) {
    s += (s.empty() ? "" : ", ") + std::string(m.point_name(i));
  }
  return s.empty() ? std::string("none") : s;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// StillAccumulator

StillAccumulator::StillAccumulator(std::vector<int> imu_index, std::vector<Quat> q_si)
    : imu_index_(std::move(imu_index)), q_si_(std::move(q_si)), sums_(imu_index_.size()) {}

void StillAccumulator::add(const Frame& frame) {
  for (std::size_t s = 0; s < imu_index_.size(); ++s) {
    const ImuSample& imu = frame.imus[static_cast<std::size_t>(imu_index_[s])];
    Sums& sum = sums_[s];
    // eqs 3-5: IMU frame -> segment frame
    if (all_finite(imu.acc)) {
      sum.acc += rotate(q_si_[s], imu.acc);
      ++sum.n_acc;
    }
    if (all_finite(imu.mag)) {
      sum.mag += rotate(q_si_[s], imu.mag);
      ++sum.n_mag;
    }
    if (all_finite(imu.gyr)) {
      sum.gyr += rotate(q_si_[s], imu.gyr);
      ++sum.n_gyr;
    }
  }
  if (frames_ == 0) t_first_ = frame.t;
  t_last_ = frame.t;
  ++frames_;
}

double StillAccumulator::mean_dt() const {
  if (frames_ < 2) return kMissing;
  return (t_last_ - t_first_) / static_cast<double>(frames_ - 1);
}

std::vector<StillPeriod> StillAccumulator::result() const {
  std::vector<StillPeriod> out(sums_.size());
  for (std::size_t s = 0; s < sums_.size(); ++s) {
    const Sums& sum = sums_[s];
    if (sum.n_acc > 0) out[s].acc = sum.acc / sum.n_acc;
    if (sum.n_mag > 0) out[s].mag = sum.mag / sum.n_mag;
    if (sum.n_gyr > 0) out[s].gyr = sum.gyr / sum.n_gyr;
    out[s].duration = frames_ > 1 ? t_last_ - t_first_ : 0.0;
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Chain

struct Chain::Impl {
  Topology topology;
  // Scratch of initialise(), kept so that a restart allocates nothing once it has run.
  std::vector<StillPeriod> periods_scratch;
  std::vector<std::uint8_t> started_scratch;
  std::vector<Quat> q0_scratch;
  std::vector<Vec3> gyr0_scratch;
  std::vector<SegmentRuntime> segments;
  std::vector<FilterGuard> guards;  ///< per segment: range screen and restart (filter_guard.hpp)
  std::vector<FollowFeed> follow;   ///< per segment: vendor orientation feed (vendor_follow.hpp)
  std::vector<JointRuntime> joints;
  std::vector<ConstraintRuntime> constraints;    ///< joints with a constraint, configuration order
  std::vector<std::uint8_t> mag_mode;            ///< per segment: kMagUse, kMagOff or kMagAuto
  std::vector<MagGateState> mag_gates;           ///< per segment (auto only): the field test
  std::vector<OrientationCorrectable*> mag_cov;  ///< per segment (auto): covariance, or nullptr
  std::vector<HeadingShiftable*> gauge_shift;    ///< per segment with heading_gauge: gyro
  HeadingGaugeState gauge;                       ///< heading_gauge.hpp
  std::vector<Vec3> gyr_in;           ///< per segment: this step's S_omega sample after screening
  std::vector<std::size_t> restarts;  ///< per segment: its guard's restarts the gauge has seen
  std::vector<std::uint8_t> mag_reference;  ///< per segment: one of the trusted (reference)
  std::vector<Vec3> mag_bias;  ///< per segment: gyroscope bias of the consistency test, S frame
  std::vector<std::size_t> mag_restarts;  ///< per segment: its guard's restarts the gate has seen
  std::vector<double> silent;  ///< per segment: s its gyroscope has been missing, up to now
  MagGateSettings mag_settings;
  MagReference mag_ref;                      ///< the trusted segments' Earth field at start-up
  std::vector<std::size_t> candidates;       ///< segment index of each root candidate
  std::vector<std::vector<WalkStep>> walks;  ///< one per candidate
  std::shared_ptr<SwitchingPolicy> policy;
  std::vector<double> loads;  ///< per candidate, refilled each step
  // Contacts from the IMUs (the policy's ImuContactPolicy capability, nullptr without it).
  ImuContactPolicy* contacts = nullptr;
  std::vector<CandidateMotion> motion;  ///< per candidate, refilled each step
  bool root_free = false;               ///< this step's root runs as a free base
  InsoleSample root_cop;                ///< this step's contact point from the policy (NaN: none)
  ChainOutput out;
  bool initialised = false;
  double t_previous = kMissing;
  int last_root = -1;
  std::string recording_name;  ///< the recording, in notes

  void build_policy(PluginLoader& loader);
  void build_plugins(PluginLoader& loader, const RecordingLayout& layout);
  void decide_root(const Frame& frame, double dt, RootDecision* d);
  void build_joints();
  void build_walks();
  void build_constraints();
  void build_mag_reference_set();
  void apply_constraints(double dt);
  void build_heading_gauge();
  void apply_heading_gauge(double dt);
  void step_segment(const WalkStep& w, const Frame& frame, double dt);
  // Chain::initialise, in its order: the still periods checked, the `magnetometer: auto`
  // reference segments started first, every other segment, then the run-time state reset.
  void check_still(const std::vector<StillPeriod>& still) const;
  void start_segment(std::size_t s, const StillPeriod& period);
  void start_mag_reference(const std::vector<StillPeriod>& still, std::vector<StillPeriod>& periods,
                           std::vector<std::uint8_t>& started);
  void reset_after_startup(const std::vector<StillPeriod>& periods);
  [[noreturn]] void bad_root(const RootDecision& d, double t) const;
};

void Chain::Impl::bad_root(const RootDecision& d, double t) const {
  std::string names;
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    names += (names.empty() ? "" : ", ") + std::to_string(c) + " = " +
             topology.segments[candidates[c]].name;
  }
  std::ostringstream os;
  os.precision(17);
  os << "switching policy '" << topology.switching.policy << "'"
     << where_of(topology.switching.where) << " returned root " << d.root << " at t = " << t
     << " s, which is not a root candidate (its " << candidates.size() << " candidates: " << names
     << "); a policy must return an index into the candidates given to configure()";
  throw UsageError(os.str());
}

void Chain::Impl::build_plugins(PluginLoader& loader, const RecordingLayout& layout) {
  segments.resize(topology.segments.size());
  for (std::size_t s = 0; s < topology.segments.size(); ++s) {
    const SegmentSpec& spec = topology.segments[s];
    SegmentRuntime& rt = segments[s];
    const std::string at = where_of(spec.where);
    rt.model = loader.create<SegmentModel>(spec.model, spec.model_params,
                                           "model " + spec.model + " of segment " + spec.name + at);
    rt.filter = loader.create<Filter>(spec.filter, topology.filter_params_of(spec),
                                      "filter " + spec.filter + " of segment " + spec.name + at);
    rt.q_si = rt.model->imu_to_segment().normalized();
    rt.imu = index_of(layout.imu_sources, spec.imu);
    rt.insole = spec.insole.empty() ? -1 : index_of(layout.insole_sources, spec.insole);
    follow.push_back(make_follow_feed(*rt.filter, spec, rt.q_si, layout));
  }
  loads.assign(candidates.size(), kMissing);
  if (contacts != nullptr) {
    std::vector<std::uint8_t> has_load, has_imu;
    for (std::size_t c : candidates) {
      has_load.push_back(segments[c].insole >= 0 ? 1 : 0);
      has_imu.push_back(segments[c].imu >= 0 ? 1 : 0);
    }
    contacts->configure_sources(has_load, has_imu);
    motion.assign(candidates.size(), CandidateMotion{});
    out.contacts.assign(candidates.size(), CandidateContact{});
  }
}

void Chain::Impl::build_policy(PluginLoader& loader) {
  for (std::size_t s = 0; s < topology.segments.size(); ++s) {
    if (topology.segments[s].root) candidates.push_back(s);
  }
  std::vector<std::string> names;
  for (std::size_t c : candidates) names.push_back(topology.segments[c].name);
  policy = loader.create<SwitchingPolicy>(
      topology.switching.policy, topology.switching.params,
      "switching policy " + topology.switching.policy + where_of(topology.switching.where));
  policy->configure(names, topology.body_weight_n());
  contacts = imu_contacts(*policy);
}

void Chain::Impl::decide_root(const Frame& frame, double dt, RootDecision* d) {
  // The switching policy names the root from the candidates' loads (NaN: no insole / missing)
  // and, with the IMU-contact capability, their IMU samples in the segment frame (eqs 3-5).
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    const int ins = segments[candidates[c]].insole;
    loads[c] = ins >= 0 ? frame.insoles[static_cast<std::size_t>(ins)].force : kMissing;
  }
  root_free = false;
  root_cop.cop = Vec3(kMissing, kMissing, kMissing);
  if (contacts == nullptr) {
    *d = policy->update(frame.t, loads);
    return;
  }
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    const SegmentRuntime& rt = segments[candidates[c]];
    const ImuSample& imu = frame.imus[static_cast<std::size_t>(rt.imu)];
    motion[c].gyr = rotate(rt.q_si, imu.gyr);
    motion[c].acc = rotate(rt.q_si, imu.acc);
  }
  const ContactDecision cd = contacts->update_contacts(frame.t, dt, loads, motion);
  *d = cd.root;
  root_free = cd.free_base;
  if (all_finite(cd.contact)) root_cop.cop = cd.contact;
  for (std::size_t c = 0; c < candidates.size(); ++c) out.contacts[c] = contacts->contact(c);
}

void Chain::Impl::build_joints() {
  for (const JointSpec& j : topology.joints) {
    JointRuntime jr;
    jr.proximal = topology.find_segment(j.proximal);
    jr.distal = topology.find_segment(j.distal);
    jr.signs = clinical_signs(j.angles);
    for (int end = 0; end < 2; ++end) {
      const int s = end == 0 ? jr.proximal : jr.distal;
      const SegmentSpec& spec = topology.segments[static_cast<std::size_t>(s)];
      const SegmentModel& m = *segments[static_cast<std::size_t>(s)].model;
      const PointId p = m.find_point(j.name);
      if (!p.is_point()) {
        throw DataError(
            "joint '" + j.name + "'" + where_of(j.where) + ": segment '" + spec.name + "'" +
            where_of(spec.where) + " (model " + spec.model + ") has no point named '" + j.name +
            "': give its joint centre in model_params.points (points there: " + point_list(m) +
            ")");
      }
      (end == 0 ? jr.proximal_point : jr.distal_point) = p;
    }
    joints.push_back(jr);
  }
}

void Chain::Impl::build_constraints() {
  mag_mode.assign(segments.size(), kMagUse);
  mag_cov.assign(segments.size(), nullptr);
  mag_gates.assign(segments.size(), MagGateState{});
  for (std::size_t s = 0; s < segments.size(); ++s) {
    const std::string& m = topology.segments[s].magnetometer;
    mag_mode[s] = m == "off" ? kMagOff : m == "auto" ? kMagAuto : kMagUse;
    if (mag_mode[s] == kMagAuto) mag_cov[s] = orientation_correction(*segments[s].filter);
  }
  build_mag_reference_set();
  for (std::size_t j = 0; j < topology.joints.size(); ++j) {
    const JointSpec& spec = topology.joints[j];
    if (spec.constraint == "none") continue;
    const std::string at =
        where_of(spec.constraint_where.empty() ? spec.where : spec.constraint_where);
    ConstraintRuntime c;
    c.joint = j;
    c.hinge = spec.constraint == "hinge";
    const std::string owner = spec.constraint + " constraint of joint " + spec.name + at;
    if (c.hinge) {
      c.settings = hinge_settings(validate(owner, hinge_param_specs(), spec.constraint_params));
      if (!(c.settings.axis_proximal.norm() > 0.0) || !(c.settings.axis_distal.norm() > 0.0)) {
        throw DataError(owner + ": axis_proximal and axis_distal must not be zero");
      }
      c.settings.axis_proximal.normalize();
      c.settings.axis_distal.normalize();
      const JointRuntime& jr = joints[j];
      c.proximal = orientation_correction(*segments[static_cast<std::size_t>(jr.proximal)].filter);
      c.distal = orientation_correction(*segments[static_cast<std::size_t>(jr.distal)].filter);
      // Neither filter takes corrections (e.g. `*.filter=gyro_integration` on a constrained
      // topology): the hinge then only reports its diagnostics and corrects nothing.
    } else {
      (void)validate(owner, {}, spec.constraint_params);  // spherical: no parameters
    }
    constraints.push_back(c);
  }
}

void Chain::Impl::build_mag_reference_set() {
  // The trusted segments whose start-up field is the reference of every `auto` segment: those
  // with `magnetometer: use`; without any, the auto segments farthest (in joints) from the
  // nearest root candidate, i.e. the highest above the ground contact (the HAT of the lower
  // body), where a floor's field is least bent.
  mag_reference.assign(segments.size(), 0);
  bool any_auto = false, any_use = false;
  for (std::size_t s = 0; s < segments.size(); ++s) {
    any_auto = any_auto || mag_mode[s] == kMagAuto;
    any_use = any_use || mag_mode[s] == kMagUse;
  }
  if (!any_auto) return;
  if (any_use) {
    for (std::size_t s = 0; s < segments.size(); ++s) mag_reference[s] = mag_mode[s] == kMagUse;
    return;
  }
  const std::size_t n = segments.size();
  std::vector<std::size_t> depth(n, n + 1), queue(candidates.begin(), candidates.end());
  for (std::size_t c : candidates) depth[c] = 0;
  for (std::size_t k = 0; k < queue.size(); ++k) {
    const std::size_t cur = queue[k];
    for (const JointRuntime& j : joints) {
      const auto p = static_cast<std::size_t>(j.proximal), d = static_cast<std::size_t>(j.distal);
      const std::size_t next = p == cur ? d : d == cur ? p : n;
      if (next == n || depth[next] <= depth[cur] + 1) continue;
      depth[next] = depth[cur] + 1;
      queue.push_back(next);
    }
  }
  std::size_t top = 0;
  for (std::size_t s = 0; s < n; ++s) {
    if (mag_mode[s] == kMagAuto && depth[s] <= n) top = std::max(top, depth[s]);
  }
  for (std::size_t s = 0; s < n; ++s) {
    mag_reference[s] = mag_mode[s] == kMagAuto && depth[s] == top ? 1 : 0;
  }
}

void Chain::Impl::apply_constraints(double dt) {
  for (ConstraintRuntime& c : constraints) {
    JointConstraintDiagnostics& diag = out.constraints[c.joint];
    if (!c.hinge) continue;
    const JointRuntime& jr = joints[c.joint];
    const auto p = static_cast<std::size_t>(jr.proximal);
    const auto d = static_cast<std::size_t>(jr.distal);
    HingeEnds ends;
    ends.q_proximal = out.segments[p].q;
    ends.q_distal = out.segments[d].q;
    ends.omega_proximal = out.segments[p].omega;
    ends.omega_distal = out.segments[d].omega;
    // The filters are asked only when a correction is due (every update_interval while the
    // joint flexes): no call at all while the weight is 0.
    if (hinge_observe(c.settings, ends, dt, &c.state)) {
      const Mat3 cov_p =
          c.proximal != nullptr ? c.proximal->orientation_covariance() : Mat3::Zero();
      const Mat3 cov_d = c.distal != nullptr ? c.distal->orientation_covariance() : Mat3::Zero();
      const HingeCorrections k = hinge_corrections(c.settings, cov_p, cov_d, &c.state);
      if (c.proximal != nullptr && c.proximal->correct_orientation(k.proximal)) {
        out.segments[p] = segments[p].filter->estimate();
      }
      if (c.distal != nullptr && c.distal->correct_orientation(k.distal)) {
        out.segments[d] = segments[d].filter->estimate();
      }
    }
    diag.residual = c.state.residual;
    diag.heading_residual = c.state.heading_residual;
    diag.excitation = std::sqrt(c.state.excitation2);
    diag.weight = c.state.weight;
    diag.flagged = c.state.flagged;
  }
}

void Chain::Impl::build_heading_gauge() {
  if (!topology.heading_gauge.gyro) return;
  gauge_shift.assign(segments.size(), nullptr);
  for (std::size_t s = 0; s < segments.size(); ++s) {
    if (mag_mode[s] != kMagOff) {
      // A field the filter fuses is an absolute heading: the gauge would turn back what it
      // corrects.
      const SegmentSpec& spec = topology.segments[s];
      throw DataError("heading_gauge" + where_of(topology.heading_gauge.where) +
                      ": mode gyro is for a chain without an absolute heading, but segment '" +
                      spec.name + "'" + where_of(spec.where) +
                      " has magnetometer: " + spec.magnetometer +
                      "; set magnetometer: off on every segment or heading_gauge.mode: none");
    }
    gauge_shift[s] = heading_shift(*segments[s].filter);
    if (gauge_shift[s] == nullptr) {
      const SegmentSpec& spec = topology.segments[s];
      throw DataError("heading_gauge" + where_of(topology.heading_gauge.where) +
                      ": mode gyro turns every segment, but the filter '" + spec.filter +
                      "' of segment '" + spec.name + "'" + where_of(spec.where) +
                      " has no heading-shift capability (SDK HeadingShiftable); use a filter "
                      "that has it (model_ekf, gravity_ekf) or heading_gauge.mode: none");
    }
  }
}

void Chain::Impl::apply_heading_gauge(double dt) {
  for (std::size_t s = 0; s < segments.size(); ++s) {
    if (guards[s].reinitialisations() != restarts[s]) {
      // A restarted filter's jump is not a correction of the chain: start its account again.
      restarts[s] = guards[s].reinitialisations();
      gauge.restart(s, out.segments[s].q);
      continue;
    }
    const SegmentEstimate& e = out.segments[s];
    gauge.add(s, e.q, gyr_in[s], e.omega, e.diagnostics.flags.has(FilterFlag::kAtRest), dt);
  }
  gauge.elapsed += dt;
  if (gauge.elapsed + 1e-9 < topology.heading_gauge.interval) return;
  const double m = gauge.mean_excess();
  for (std::size_t s = 0; s < segments.size(); ++s) {
    if (gauge_shift[s]->shift_heading(-m)) {
      out.segments[s] = segments[s].filter->estimate();
      gauge.q_last[s] = out.segments[s].q;
    }
  }
  gauge.turned_back(m);
}

void Chain::Impl::build_walks() {
  // Breadth-first from each candidate over the joint graph (a forest, check_topology()).
  const std::size_t n = segments.size();
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    std::vector<WalkStep> walk;
    std::vector<bool> seen(n, false);
    WalkStep root;
    root.segment = static_cast<int>(candidates[c]);
    root.entry =
        segments[candidates[c]].model->has_contact() ? PointId::contact() : PointId::none();
    walk.push_back(root);
    seen[candidates[c]] = true;
    for (std::size_t k = 0; k < walk.size(); ++k) {
      const int cur = walk[k].segment;
      for (const JointRuntime& j : joints) {
        int next = -1;
        PointId own_point, parent_point;
        if (j.proximal == cur) {
          next = j.distal;
          own_point = j.distal_point;
          parent_point = j.proximal_point;
        } else if (j.distal == cur) {
          next = j.proximal;
          own_point = j.proximal_point;
          parent_point = j.distal_point;
        }
        if (next < 0 || seen[static_cast<std::size_t>(next)]) continue;
        seen[static_cast<std::size_t>(next)] = true;
        WalkStep w;
        w.segment = next;
        w.parent = cur;
        w.entry = own_point;
        w.parent_exit = parent_point;
        walk.push_back(w);
      }
    }
    walks.push_back(std::move(walk));
  }
}

void Chain::Impl::step_segment(const WalkStep& w, const Frame& frame, double dt) {
  const std::size_t s = static_cast<std::size_t>(w.segment);
  SegmentRuntime& rt = segments[s];
  const ImuSample& imu = frame.imus[static_cast<std::size_t>(rt.imu)];
  const InsoleSample* insole =
      rt.insole >= 0 ? &frame.insoles[static_cast<std::size_t>(rt.insole)] : nullptr;
  FilterInput in;
  in.dt = dt;
  // eqs 3-5: IMU frame -> segment frame (NaN stays NaN: the filter rejects it)
  in.gyr = rotate(rt.q_si, imu.gyr);
  in.acc = rotate(rt.q_si, imu.acc);
  in.mag = rotate(rt.q_si, imu.mag);
  if (mag_mode[s] == kMagOff) {
    in.mag = Vec3(kMissing, kMissing, kMissing);
  } else if (mag_mode[s] == kMagAuto) {
    // The field test (mag_gate.hpp) with the prior: the last posterior (after the constraints)
    // advanced by this sample's rate. The filter's covariance is read every
    // covariance_interval (it changes slowly).
    MagGateState& g = mag_gates[s];
    if (guards[s].reinitialisations() != mag_restarts[s]) {
      // A restarted filter's orientation is its own start-up from one sample: re-acquire.
      mag_restarts[s] = guards[s].reinitialisations();
      mag_gate_lose(&g);
    }
    g.since_covariance -= dt;
    if (g.since_covariance < 0.0) {
      g.since_covariance += mag_settings.covariance_interval;
      if (g.since_covariance < 0.0) g.since_covariance = mag_settings.covariance_interval;
      if (mag_cov[s] != nullptr) {
        const Mat3 cov = mag_cov[s]->orientation_covariance();
        g.var_heading = std::max(0.0, cov(1, 1));
        g.var_tilt = std::max(0.0, 0.5 * (cov(0, 0) + cov(2, 2)));
      } else {
        g.var_heading = g.var_tilt = mag_settings.filter_std * mag_settings.filter_std;
      }
    }
    // The heading-consistency test with the bias-free rate (the start-up mean, followed at
    // rest as the filters' own estimate is).
    if (all_finite(in.gyr) && out.segments[s].diagnostics.flags.has(FilterFlag::kAtRest)) {
      mag_bias[s] += (1.0 - std::exp(-dt / kRestBiasTau)) * (in.gyr - mag_bias[s]);
    }
    const Vec3 rate = all_finite(in.gyr) ? Vec3(in.gyr - mag_bias[s]) : out.segments[s].omega;
    // Both tests see the field in Earth with the prior: the last posterior advanced by it.
    const Vec3 field_earth = all_finite(in.mag)
                                 ? rotate(advance(out.segments[s].q, rate, dt), in.mag)
                                 : Vec3(kMissing, kMissing, kMissing);
    mag_consistency_update(mag_settings, mag_ref, out.segments[s].q, field_earth, in.mag, dt, &g);
    if (!mag_gate_update(mag_settings, mag_ref, field_earth, dt, &g)) {
      in.mag = Vec3(kMissing, kMissing, kMissing);
    }
  }
  out.mag_used[s] = all_finite(in.mag) ? 1 : 0;
  if (w.parent < 0) {
    if (w.entry.is_contact() && !root_free) {
      in.a1_earth = Vec3::Zero();  // eq 27: the contact point does not accelerate
      in.a1_known = true;
      // eq 28, at the policy's contact point where it places one (IMU contacts)
      const InsoleSample* at = all_finite(root_cop.cop) ? &root_cop : insole;
      in.r1 = rt.model->lever_arms(PointId::contact(), PointId::none(), at).r1;
    } else {
      in.a1_earth = Vec3::Zero();  // free base: unknown entry acceleration
      in.a1_known = false;
      in.r1 = Vec3::Zero();
    }
  } else {
    const std::size_t p = static_cast<std::size_t>(w.parent);
    const SegmentRuntime& prt = segments[p];
    const InsoleSample* pins =
        prt.insole >= 0 ? &frame.insoles[static_cast<std::size_t>(prt.insole)] : nullptr;
    const SegmentEstimate& pe = out.segments[p];
    const Vec3 r2 = prt.model->lever_arms(PointId::none(), w.parent_exit, pins).r2;
    // eqs 8-9: the parent's exit joint acceleration in Earth; eq 10: it is this segment's a1
    in.a1_earth = exit_acceleration_earth(pe.q, pe.specific_force, pe.omega, pe.omega_dot, r2);
    in.a1_known = true;
    in.r1 = rt.model->lever_arms(w.entry, PointId::none(), insole).r1;  // reversal by entry
  }
  out.a1_earth[s] = in.a1_earth;
  out.a1_known[s] = in.a1_known ? 1 : 0;
  out.r1[s] = in.r1;
  const FilterFlags screened = guards[s].screen(in);  // out-of-range samples made missing
  gyr_in[s] = in.gyr;
  // A sensor silent for longer than kSilentRestart comes back with an orientation its filter
  // only coasted through the gap: it starts again from its first sample back (eq 13, as after
  // a divergence), and an `auto` field is re-acquired (mag_gate.hpp).
  if (!all_finite(in.gyr)) {
    silent[s] += dt;
  } else {
    if (silent[s] >= kSilentRestart && all_finite(in.acc)) guards[s].request_restart();
    silent[s] = 0.0;
  }
  feed_follower(follow[s], frame);
  out.segments[s] = rt.filter->step(in);  // eq 11 (a1 into the segment frame) inside the filter
  guards[s].check(*rt.filter, out.segments[s], in, screened);  // restart a diverged filter
}

Chain::Chain(const Topology& topology, const RecordingLayout& layout, PluginLoader& loader,
             std::string_view recording_name)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.topology = topology;
  m.recording_name = recording_name;
  check_topology(m.topology);
  m.build_policy(loader);
  check_layout(m.topology, layout, recording_name, m.contacts != nullptr);
  m.build_plugins(loader, layout);
  m.build_joints();
  m.build_walks();
  m.build_constraints();
  m.build_heading_gauge();
  const std::size_t n = m.segments.size();
  m.out.segments.resize(n);
  m.gyr_in.assign(n, Vec3(kMissing, kMissing, kMissing));
  m.out.a1_earth.assign(n, Vec3::Zero());
  m.out.a1_known.assign(n, 1);
  m.out.r1.assign(n, Vec3::Zero());
  m.out.joint_angles.assign(m.joints.size(), Vec3::Zero());
  m.out.constraints.assign(m.joints.size(), JointConstraintDiagnostics{});
  m.out.mag_used.assign(n, 0);
  for (const ConstraintRuntime& c : m.constraints) m.out.constraints[c.joint].active = c.hinge;
  m.out.root = static_cast<int>(m.candidates.front());
  m.out.root_name = m.topology.segments[m.candidates.front()].name;
}

Chain::~Chain() = default;
Chain::Chain(Chain&&) noexcept = default;
Chain& Chain::operator=(Chain&&) noexcept = default;

std::size_t Chain::segment_count() const {
  return impl_->segments.size();
}
std::size_t Chain::joint_count() const {
  return impl_->joints.size();
}
bool Chain::has_constraints() const {
  return !impl_->constraints.empty();
}

std::vector<std::string> Chain::fallback_notes() const {
  const Impl& m = *impl_;
  std::vector<std::string> notes;
  if (m.contacts != nullptr) {
    std::string by_load, by_imu;
    for (std::size_t c = 0; c < m.candidates.size(); ++c) {
      const std::string& name = m.topology.segments[m.candidates[c]].name;
      std::string& list = m.contacts->contact(c).from_imu ? by_imu : by_load;
      list += (list.empty() ? "" : ", ") + name;
    }
    std::string line = "switching policy " + m.topology.switching.policy + " in " +
                       m.recording_name + ": contacts ";
    if (!by_load.empty()) line += "from the insoles of " + by_load;
    if (!by_load.empty() && !by_imu.empty()) line += ", ";
    if (!by_imu.empty()) {
      line += "from the foot IMUs of " + by_imu +
              " (stance by zero velocity and the rocker phases, gait events from the same "
              "detector)";
    }
    notes.push_back(line);
    return notes;
  }
  if (m.candidates.size() < 2 || !m.policy->follows_load()) return notes;
  std::string names;
  for (std::size_t c : m.candidates) {
    if (m.segments[c].insole >= 0) return notes;  // one load is enough to switch on
    names += (names.empty() ? "" : ", ") + m.topology.segments[c].name;
  }
  notes.push_back("switching policy " + m.topology.switching.policy +
                  " follows the foot loading, but no root candidate (" + names +
                  ") has insole data in " + m.recording_name +
                  ": the root never switches and stays where the policy starts it; without "
                  "insoles, root the chain at one segment (root: true on it alone, e.g. the "
                  "pelvis as a free base, with switching policy fixed)");
  return notes;
}
std::vector<std::size_t> Chain::imu_contact_candidates() const {
  std::vector<std::size_t> out;
  if (impl_->contacts == nullptr) return out;
  for (std::size_t c = 0; c < impl_->candidates.size(); ++c)
    if (impl_->contacts->contact(c).from_imu) out.push_back(c);
  return out;
}
std::size_t Chain::root_candidate_count() const {
  return impl_->candidates.size();
}
const std::string& Chain::segment_name(std::size_t s) const {
  return impl_->topology.segments.at(s).name;
}
const std::string& Chain::joint_name(std::size_t j) const {
  return impl_->topology.joints.at(j).name;
}
std::size_t Chain::joint_proximal(std::size_t j) const {
  return static_cast<std::size_t>(impl_->joints.at(j).proximal);
}
std::size_t Chain::joint_distal(std::size_t j) const {
  return static_cast<std::size_t>(impl_->joints.at(j).distal);
}
std::size_t Chain::root_candidate(std::size_t c) const {
  return impl_->candidates.at(c);
}
int Chain::find_segment(std::string_view name) const {
  return impl_->topology.find_segment(name);
}
int Chain::find_joint(std::string_view name) const {
  return impl_->topology.find_joint(name);
}
const Topology& Chain::topology() const {
  return impl_->topology;
}

std::vector<std::size_t> Chain::walk_order(std::size_t c) const {
  std::vector<std::size_t> order;
  for (const WalkStep& w : impl_->walks.at(c)) order.push_back(static_cast<std::size_t>(w.segment));
  return order;
}

Filter& Chain::filter(std::size_t s) {
  return *impl_->segments.at(s).filter;
}
const SegmentModel& Chain::model(std::size_t s) const {
  return *impl_->segments.at(s).model;
}

StillAccumulator Chain::make_still_accumulator() const {
  std::vector<int> idx;
  std::vector<Quat> q;
  for (const SegmentRuntime& rt : impl_->segments) {
    idx.push_back(rt.imu);
    q.push_back(rt.q_si);
  }
  return StillAccumulator(std::move(idx), std::move(q));
}

namespace {

/// Eq 13 where the field is usable, else the gravity-only start-up.
Quat own_startup(const StillPeriod& still) {
  if (all_finite(still.mag) &&
      still.mag.cross(still.acc).norm() > 1e-6 * still.mag.norm() * still.acc.norm()) {
    return startup_orientation(still.acc, still.mag);
  }
  return startup_orientation_gravity_only(still.acc);
}

/// The start-up orientation whose Earth axis `earth_axis` (0 = X, 2 = Z) is the segment axis of
/// the same index projected on the horizontal plane, Earth Y along the still specific force a0.
Quat forward_startup(const Vec3& a0, int earth_axis) {
  const Vec3 y = a0.normalized();
  const Vec3 axis = earth_axis == 0 ? Vec3::UnitX() : Vec3::UnitZ();
  const Vec3 f = (axis - axis.dot(y) * y).normalized();
  const Vec3 x = earth_axis == 0 ? f : y.cross(f);
  const Vec3 z = x.cross(y);
  Mat3 R_ES;  // rows: Earth axes in segment coordinates (as in kinfuse::startup_orientation)
  R_ES.row(0) = x.transpose();
  R_ES.row(1) = y.transpose();
  R_ES.row(2) = z.transpose();
  return Quat(R_ES).normalized();
}

/// The segment axis (X or Z) that is the more horizontal over all segments at start-up: the
/// common forward axis of HeadingPolicy::kCommon.
int common_forward_axis(const std::vector<StillPeriod>& still) {
  double tilt_x = 0.0, tilt_z = 0.0;
  for (const StillPeriod& p : still) {
    const Vec3 up = p.acc.normalized();
    tilt_x += std::abs(up.x());
    tilt_z += std::abs(up.z());
  }
  return tilt_x <= tilt_z ? 0 : 2;
}

}  // namespace

void Chain::Impl::check_still(const std::vector<StillPeriod>& still) const {
  if (still.size() != segments.size()) {
    throw UsageError("Chain::initialise: " + std::to_string(still.size()) + " still periods for " +
                     std::to_string(segments.size()) + " segments");
  }
  for (std::size_t s = 0; s < still.size(); ++s) {
    if (!all_finite(still[s].acc) || still[s].acc.norm() < 1e-3) {
      const SegmentSpec& spec = topology.segments[s];
      const bool zero = all_finite(still[s].acc);  // all-zero is not "no finite sample"
      throw DataError(
          "segment '" + spec.name + "'" + where_of(spec.where) + ": IMU '" + spec.imu +
          (zero ? "' reads an accelerometer of zero (no gravity: disconnected or "
                  "not an accelerometer?) throughout the initial still period ("
                : "' has no finite accelerometer sample in the initial still period (") +
          std::to_string(topology.startup.still_seconds) + " s): cannot start up (eq 13)");
    }
  }
}

void Chain::Impl::start_segment(std::size_t s, const StillPeriod& period) {
  try {
    segments[s].filter->initialise(period);
  } catch (const Error& e) {
    const SegmentSpec& spec = topology.segments[s];
    throw DataError("segment '" + spec.name + "'" + where_of(spec.where) +
                    ": start-up failed: " + e.what());
  }
  out.segments[s] = segments[s].filter->estimate();
}

// `magnetometer: auto` (mag_gate.hpp): the trusted segments start first; their start-up
// fields in Earth (eq 12, B_E = q(0) S_B(0)) averaged are the reference. Every other auto
// segment starts with the first trusted segment's heading (as HeadingPolicy::kCommon does,
// unless that already set its q0) and with the reference as its Earth field (its still
// field replaced by the reference seen from its start-up orientation), so that a field bent
// at its start-up place sets neither its heading nor its filter's Earth field.
void Chain::Impl::start_mag_reference(const std::vector<StillPeriod>& still,
                                      std::vector<StillPeriod>& periods,
                                      std::vector<std::uint8_t>& started) {
  Vec3 sum = Vec3::Zero();
  int count = 0, first = -1;
  for (std::size_t s = 0; s < periods.size(); ++s) {
    if (!mag_reference[s]) continue;
    start_segment(s, periods[s]);
    started[s] = 1;
    if (first < 0) first = static_cast<int>(s);
    if (all_finite(periods[s].mag)) {
      sum += rotate(out.segments[s].q, periods[s].mag);
      ++count;
    }
  }
  mag_ref = count > 0 ? core::mag_reference(sum / count) : MagReference{};
  const int axis = common_forward_axis(still);
  for (std::size_t s = 0; s < periods.size(); ++s) {
    if (started[s] || mag_mode[s] != kMagAuto) continue;
    StillPeriod& p = periods[s];
    if (!p.q0.has_value() && first >= 0) {
      const auto f = static_cast<std::size_t>(first);
      const Quat heading = out.segments[f].q * forward_startup(periods[f].acc, axis).conjugate();
      p.q0 = (heading * forward_startup(p.acc, axis)).normalized();
    }
    // A start-up field that agrees with the reference is kept (it carries the segment's own
    // sensor errors, which its filter's Earth field then absorbs, as with `use`); one that
    // does not (bent where the segment stood) is replaced by the reference.
    if (mag_ref.valid && p.q0.has_value() && all_finite(p.mag) &&
        !mag_startup_consistent(mag_settings, mag_ref, rotate(*p.q0, p.mag))) {
      p.mag = rotate_inverse(*p.q0, mag_ref.field);
    }
  }
}

void Chain::Impl::reset_after_startup(const std::vector<StillPeriod>& periods) {
  mag_bias.assign(segments.size(), Vec3::Zero());
  mag_restarts.assign(segments.size(), 0);
  silent.assign(segments.size(), 0.0);
  for (std::size_t s = 0; s < segments.size(); ++s) {
    mag_gates[s] = MagGateState{};  // withheld, covariance due, no sample yet
    out.mag_used[s] = mag_mode[s] == kMagUse ? 1 : 0;
    if (all_finite(periods[s].gyr)) mag_bias[s] = periods[s].gyr;
  }
  for (std::size_t j = 0; j < joints.size(); ++j) {
    const JointRuntime& jr = joints[j];
    out.joint_angles[j] =
        clinical_joint_angles(out.segments[static_cast<std::size_t>(jr.proximal)].q,
                              out.segments[static_cast<std::size_t>(jr.distal)].q, jr.signs);
  }
  if (!gauge_shift.empty()) {
    std::vector<Quat>& q0 = q0_scratch;
    std::vector<Vec3>& gyr0 = gyr0_scratch;
    q0.resize(segments.size());
    gyr0.resize(segments.size());
    for (std::size_t s = 0; s < segments.size(); ++s) {
      q0[s] = out.segments[s].q;
      gyr0[s] = periods[s].gyr;
    }
    gauge.reset(q0, gyr0);
    restarts.assign(segments.size(), 0);
  }
  guards.assign(segments.size(), FilterGuard{});
  if (mag_ref.valid) {
    for (std::size_t s = 0; s < segments.size(); ++s) {
      if (mag_mode[s] != kMagOff) guards[s].set_earth_field(mag_ref.field);
    }
  }
  for (ConstraintRuntime& c : constraints) {
    c.state = HingeState{};
    JointConstraintDiagnostics& diag = out.constraints[c.joint];
    diag = JointConstraintDiagnostics{};
    diag.active = c.hinge;
  }
}

void Chain::initialise(const std::vector<StillPeriod>& still, double t_previous) {
  Impl& m = *impl_;
  m.check_still(still);
  std::vector<StillPeriod>& periods = m.periods_scratch;  // no allocation on a restart
  periods.assign(still.begin(), still.end());
  const bool all_q0 = std::all_of(still.begin(), still.end(),
                                  [](const StillPeriod& p) { return p.q0.has_value(); });
  if (m.topology.startup.heading == HeadingPolicy::kCommon && !all_q0) {
    // One heading for all: the reference segment's eq-13 heading given to every segment's
    // forward axis (topology.hpp, HeadingPolicy::kCommon).
    const int axis = common_forward_axis(still);
    const StillPeriod& ref = still[m.candidates.front()];
    const Quat heading = own_startup(ref) * forward_startup(ref.acc, axis).conjugate();
    for (StillPeriod& p : periods) p.q0 = (heading * forward_startup(p.acc, axis)).normalized();
  }
  std::vector<std::uint8_t>& started = m.started_scratch;
  started.assign(periods.size(), 0);
  if (std::find(m.mag_mode.begin(), m.mag_mode.end(), kMagAuto) != m.mag_mode.end())
    m.start_mag_reference(still, periods, started);
  for (std::size_t s = 0; s < periods.size(); ++s) {
    if (!started[s]) m.start_segment(s, periods[s]);
  }
  m.reset_after_startup(periods);
  m.t_previous = t_previous;
  m.last_root = -1;
  m.initialised = true;
}

bool Chain::initialised() const {
  return impl_->initialised;
}

const ChainOutput& Chain::step(const Frame& frame) {
  Impl& m = *impl_;
  if (!m.initialised) throw UsageError("Chain::step called before Chain::initialise");
  const double dt = frame.t - m.t_previous;
  if (!(dt > 0.0) || !std::isfinite(dt)) {
    std::ostringstream os;
    os.precision(17);
    os << "time does not increase: t = " << frame.t << " s after t = " << m.t_previous << " s";
    throw DataError(os.str());
  }
  RootDecision d;
  m.decide_root(frame, dt, &d);
  if (d.root < 0 || static_cast<std::size_t>(d.root) >= m.candidates.size()) m.bad_root(d, frame.t);
  const auto c = static_cast<std::size_t>(d.root);
  for (const WalkStep& w : m.walks[c]) m.step_segment(w, frame, dt);
  if (!m.constraints.empty()) m.apply_constraints(dt);
  if (!m.gauge_shift.empty()) m.apply_heading_gauge(dt);
  for (std::size_t j = 0; j < m.joints.size(); ++j) {
    const JointRuntime& jr = m.joints[j];
    m.out.joint_angles[j] =
        clinical_joint_angles(m.out.segments[static_cast<std::size_t>(jr.proximal)].q,
                              m.out.segments[static_cast<std::size_t>(jr.distal)].q, jr.signs);
  }
  m.out.t = frame.t;
  m.out.root = static_cast<int>(m.candidates[c]);
  m.out.root_name = m.topology.segments[m.candidates[c]].name;
  m.out.no_load = d.no_load;
  m.out.switched = d.switched || (m.last_root >= 0 && m.last_root != m.out.root);
  m.last_root = m.out.root;
  m.t_previous = frame.t;
  return m.out;
}

const ChainOutput& Chain::output() const {
  return impl_->out;
}

void Chain::update_joint_angles(ChainOutput& out) const {
  const Impl& m = *impl_;
  for (std::size_t j = 0; j < m.joints.size() && j < out.joint_angles.size(); ++j) {
    const JointRuntime& jr = m.joints[j];
    out.joint_angles[j] =
        clinical_joint_angles(out.segments[static_cast<std::size_t>(jr.proximal)].q,
                              out.segments[static_cast<std::size_t>(jr.distal)].q, jr.signs);
  }
}

// ---------------------------------------------------------------------------------------------
// Sinks

OutputSink::~OutputSink() = default;

void MultiSink::begin(const Chain& chain) {
  for (OutputSink* s : sinks_) s->begin(chain);
}
void MultiSink::write(const ChainOutput& output) {
  for (OutputSink* s : sinks_) s->write(output);
}
void MultiSink::finish() {
  for (OutputSink* s : sinks_) s->finish();
}

}  // namespace kinfuse::core
