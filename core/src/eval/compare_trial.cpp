// One compare job, a recording x a variant (run_trial, compare.hpp). The first pass runs the
// chain and spills one record per sample; the second scores the spilled records.
#include <algorithm>
#include <array>
#include <deque>

#include "compare_detail.hpp"
#include "kinfuse/errors.hpp"
#include "kinfuse/kinematics.hpp"
#include "kinfuse_core/eval/alignment.hpp"
#include "kinfuse_core/eval/input_check.hpp"
#include "kinfuse_core/eval/plausibility.hpp"
#include "kinfuse_core/eval/streaming.hpp"
#include "kinfuse_core/loader.hpp"
#include "kinfuse_core/run_assembly.hpp"
#include "kinfuse_core/topology.hpp"

namespace kinfuse::core::eval {

namespace {

using detail::BlandAltmanAccumulator;
using detail::CycleAccumulator;
using detail::format_number;
using detail::is_right_side;
using detail::kAxes;
using detail::kDeg;
using detail::kNaN;
using detail::StrideSlot;

// Where in the frame / chain output one scored quantity is found.
struct JointTarget {
  std::string name;
  std::size_t chain_index = 0;
  int ref_index[3] = {-1, -1, -1};  // into Frame::reference_scalars, per axis (-1 = none)
};
struct SegmentTarget {
  std::string name;
  std::size_t chain_index = 0;
  std::size_t ref_index = 0;     // into Frame::reference_quats
  Quat q_si = Quat::Identity();  // applied when the reference is of the IMU frame
  bool imu_frame = false;
};

int find_reference_scalar(const RecordingLayout& layout, const std::string& prefix) {
  for (std::size_t i = 0; i < layout.reference_scalars.size(); ++i)
    if (layout.reference_scalars[i].rfind(prefix, 0) == 0) return static_cast<int>(i);
  return -1;
}

int find_reference_quat(const RecordingLayout& layout, const std::string& name) {
  for (std::size_t i = 0; i < layout.reference_quats.size(); ++i)
    if (layout.reference_quats[i] == name) return static_cast<int>(i);
  return -1;
}

std::vector<JointTarget> joint_targets(const Chain& chain, const RecordingLayout& layout) {
  std::vector<JointTarget> out;
  for (std::size_t j = 0; j < chain.joint_count(); ++j) {
    JointTarget jt;
    jt.name = chain.joint_name(j);
    jt.chain_index = j;
    bool any = false;
    for (int a = 0; a < 3; ++a) {
      jt.ref_index[a] =
          find_reference_scalar(layout, jt.name + "_ref_angle_" + std::string(kAxes[a]) + "_");
      any = any || jt.ref_index[a] >= 0;
    }
    if (any) out.push_back(jt);
  }
  std::stable_sort(out.begin(), out.end(), [](const JointTarget& a, const JointTarget& b) {
    return joint_order_rank(a.name) < joint_order_rank(b.name);
  });
  return out;
}

std::vector<SegmentTarget> segment_targets(Chain& chain, const RecordingLayout& layout) {
  std::vector<SegmentTarget> out;
  const Topology& topo = chain.topology();
  for (std::size_t s = 0; s < chain.segment_count(); ++s) {
    SegmentTarget st;
    st.name = chain.segment_name(s);
    st.chain_index = s;
    int ref = find_reference_quat(layout, st.name);
    if (ref < 0) {  // a reference of the sensor itself (single-IMU recordings)
      ref = find_reference_quat(layout, topo.segments[s].imu);
      st.imu_frame = ref >= 0;
      st.q_si = chain.model(s).imu_to_segment();
    }
    if (ref < 0) continue;
    st.ref_index = static_cast<std::size_t>(ref);
    out.push_back(st);
  }
  return out;
}

void add_rows(TrialResult& res, const std::string& target, const std::string& axis,
              const std::vector<WindowScore>& scores) {
  for (const auto& s : scores)
    res.metrics.push_back({res.recording, res.variant, target, axis, s.window, s});
}

/// The run (run_assembly.hpp): topology, the recording's one description, then variant and
/// recording overrides (a recording may choose its driver: driver.name=..., driver.params.K=V).
AssembledRun assemble_trial(const VariantSpec& variant, const RecordingSpec& recording,
                            const CompareOptions& options) {
  RunInputs inputs;
  inputs.topology = variant.topology;
  inputs.recording = recording.path.string();
  inputs.recording_name = recording.name;
  inputs.description = recording.description;
  inputs.plugin_paths = options.plugin_paths;
  inputs.overrides = variant.overrides;
  inputs.overrides.insert(inputs.overrides.end(), recording.overrides.begin(),
                          recording.overrides.end());
  return assemble_run(inputs);
}

/// Pass 1, during the run: gait events, the plausibility check, the online quaternion-average
/// sums, the constraint and magnetometer tallies, and one spilled record per sample:
///   t, right_root, est angles [3J], ref angles [3J], q_ref [4K], q_est [4K].
class FirstPass {
 public:
  /// `recording` names the recording in the input check's warnings (its file, else its name).
  FirstPass(const AssembledRun& run, const std::vector<JointTarget>& joints,
            const std::vector<SegmentTarget>& segments, const CompareOptions& options,
            std::string recording)
      : joints_(joints),
        segments_(segments),
        J_(joints.size()),
        K_(segments.size()),
        ref_cols_(3 * J_ + 4 * K_),
        alignment_skip_s_(options.alignment_skip_s),
        spill_(2 + 6 * J_ + 8 * K_),
        detector_(events::feet_of(*run.chain, run.driver->layout()),
                  events::thresholds_of(run.topology)),
        plausibility_(*run.chain),
        input_(run.topology, run.driver->layout(), std::move(recording)),
        align_(K_),
        rec_(2 + 6 * J_ + 8 * K_),
        tap_(*run.driver, [this](const Frame& f) { on_frame(f); }),
        constraint_sums_(run.chain->joint_count()),
        mag_used_steps_(run.chain->segment_count(), 0.0),
        sink_([this](const ChainOutput& out) { on_output(out); }) {}

  SensorDriver& driver() { return tap_; }
  OutputSink& sink() { return sink_; }

  /// After the run: the constraint and magnetometer summaries, the cost, the gait events and
  /// the removed world rotations; throws when outputs and frames do not pair up.
  void finish(const Chain& chain, const CompareOptions& options, TrialResult& res,
              std::vector<Quat>& q_we);

  const SpillFile& spill() const { return spill_; }
  const PlausibilityCheck& plausibility() const { return plausibility_; }
  InputCheck& input() { return input_; }  // units, time, mounting, provenance (input_check)
  std::size_t outputs() const { return outputs_; }
  double t_last() const { return t_last_; }

 private:
  void on_frame(const Frame& f);
  void on_output(const ChainOutput& out);

  const std::vector<JointTarget>& joints_;
  const std::vector<SegmentTarget>& segments_;
  const std::size_t J_, K_, ref_cols_;
  const double alignment_skip_s_;
  SpillFile spill_;
  events::GaitEventDetector detector_;
  PlausibilityCheck plausibility_;
  InputCheck input_;
  std::vector<WorldAlignmentAccumulator> align_;
  std::deque<std::vector<double>> pending_;  // reference rows read but not yet stepped
  std::vector<double> rec_;
  double t_first_ = kNaN, t_last_ = kNaN;
  std::size_t outputs_ = 0;
  events::TapDriver tap_;
  std::vector<std::array<double, 5>> constraint_sums_;
  std::vector<double> mag_used_steps_;
  FunctionSink sink_;
};

void FirstPass::on_frame(const Frame& f) {
  detector_.add(f);
  input_.add(f);
  std::vector<double> row(ref_cols_);
  for (std::size_t j = 0; j < J_; ++j)
    for (int a = 0; a < 3; ++a) {
      const int idx = joints_[j].ref_index[a];
      row[j * 3 + a] = idx >= 0 ? kDeg * f.reference_scalars[static_cast<std::size_t>(idx)] : kNaN;
    }
  for (std::size_t k = 0; k < K_; ++k) {
    const ReferenceOrientation& r = f.reference_quats[segments_[k].ref_index];
    const Quat q = r.valid ? r.q : Quat(kNaN, kNaN, kNaN, kNaN);
    double* d = row.data() + 3 * J_ + 4 * k;
    d[0] = q.w();
    d[1] = q.x();
    d[2] = q.y();
    d[3] = q.z();
  }
  pending_.push_back(std::move(row));
}

void FirstPass::on_output(const ChainOutput& out) {
  plausibility_.write(out);
  detector_.write(out);  // gait events of feet whose contacts come from their IMUs
  for (std::size_t j = 0; j < out.constraints.size(); ++j) {
    const JointConstraintDiagnostics& c = out.constraints[j];
    if (!c.active) continue;
    std::array<double, 5>& a = constraint_sums_[j];
    if (c.weight > 0.0) a[0] += c.residual, a[1] += 1.0;
    a[2] += c.excitation;
    a[3] += c.flagged ? 1.0 : 0.0;
    a[4] += 1.0;
  }
  for (std::size_t s = 0; s < out.mag_used.size(); ++s) mag_used_steps_[s] += out.mag_used[s];
  if (pending_.empty())
    throw UsageError(
        "compare: an output without a frame read before it (t = " + std::to_string(out.t) + " s)");
  const std::vector<double>& ref = pending_.front();
  if (outputs_ == 0) t_first_ = out.t;
  t_last_ = out.t;
  ++outputs_;
  rec_[0] = out.t;
  rec_[1] = is_right_side(out.root_name) ? 1.0 : 0.0;
  for (std::size_t j = 0; j < J_; ++j)
    for (int a = 0; a < 3; ++a)
      rec_[2 + j * 3 + a] = kDeg * out.joint_angles[joints_[j].chain_index][a];
  std::copy(ref.begin(), ref.begin() + 3 * J_, rec_.begin() + 2 + 3 * J_);
  for (std::size_t k = 0; k < K_; ++k) {
    const double* qr = ref.data() + 3 * J_ + 4 * k;
    const Quat q_ref(qr[0], qr[1], qr[2], qr[3]);
    const Quat& q = out.segments[segments_[k].chain_index].q;
    const Quat q_est = segments_[k].imu_frame ? q * segments_[k].q_si : q;
    std::copy(qr, qr + 4, rec_.begin() + 2 + 6 * J_ + 4 * k);
    double* d = rec_.data() + 2 + 6 * J_ + 4 * K_ + 4 * k;
    d[0] = q_est.w();
    d[1] = q_est.x();
    d[2] = q_est.y();
    d[3] = q_est.z();
    if (out.t >= t_first_ + alignment_skip_s_) align_[k].add(q_ref, q_est);
  }
  spill_.append(rec_.data());
  pending_.pop_front();
}

void FirstPass::finish(const Chain& chain, const CompareOptions& options, TrialResult& res,
                       std::vector<Quat>& q_we) {
  for (std::size_t j = 0; j < constraint_sums_.size(); ++j) {
    const std::array<double, 5>& a = constraint_sums_[j];
    if (a[4] == 0.0) continue;
    ConstraintSummary cs;
    cs.joint = chain.joint_name(j);
    cs.residual_deg = a[1] > 0.0 ? kDeg * a[0] / a[1] : kNaN;
    cs.excitation_rad_s = a[2] / a[4];
    cs.active_fraction = a[1] / a[4];
    cs.flagged_fraction = a[3] / a[4];
    res.constraints.push_back(cs);
  }
  for (std::size_t s = 0; s < chain.segment_count(); ++s) {
    if (chain.topology().segments[s].magnetometer != "auto" || outputs_ == 0) continue;
    res.magnetometers.push_back(
        {chain.segment_name(s), mag_used_steps_[s] / static_cast<double>(outputs_)});
  }
  if (!pending_.empty() || outputs_ == 0)
    throw UsageError("compare: " + std::to_string(detector_.frames()) + " frames read but " +
                     std::to_string(outputs_) + " outputs");
  res.step_us_per_sample =
      res.summary.samples > 0 ? 1e6 * res.summary.step_wall_s / res.summary.samples : kNaN;
  res.feet = detector_.feet();
  res.events = detector_.events();
  res.score_from_s = t_first_ + std::max(0.0, options.score_skip_s);
  q_we.resize(K_);
  for (std::size_t k = 0; k < K_; ++k) {
    const WorldAlignment al = align_[k].result(options.alignment_skip_s);
    q_we[k] = al.q_we;
    OrientationTrace trace;
    trace.segment = segments_[k].name;
    trace.q_we = al.q_we;
    trace.alignment_samples = al.samples;
    res.orientation.push_back(std::move(trace));
  }
}

/// One scored series of the second pass: a joint axis (with est and ref) or a segment's
/// orientation error.
struct SeriesRef {
  std::size_t joint = 0;  ///< joint index, or segment index when `orientation`
  int axis = 0;
  bool orientation = false;
};

std::vector<SeriesRef> series_of(const std::vector<JointTarget>& joints, std::size_t K) {
  std::vector<SeriesRef> series;
  for (std::size_t j = 0; j < joints.size(); ++j)
    for (int a = 0; a < 3; ++a)
      if (joints[j].ref_index[a] >= 0) series.push_back({j, a, false});
  for (std::size_t k = 0; k < K; ++k) series.push_back({k, 0, true});
  return series;
}

std::vector<bool> with_reference(const std::vector<SeriesRef>& series) {
  std::vector<bool> with_r;
  for (const SeriesRef& s : series) with_r.push_back(!s.orientation);
  return with_r;
}

/// Pass 2 over the spilled records: windows, whole trial, curves, Bland-Altman, strides.
class SecondPass {
 public:
  SecondPass(TrialResult& res, const std::vector<JointTarget>& joints,
             const std::vector<SegmentTarget>& segments, const std::vector<events::Stride>& strides,
             std::vector<Quat> q_we, std::size_t outputs, double t_last,
             const CompareOptions& options);
  /// One spilled record (FirstPass's layout).
  void add(const double* r);
  /// Moves the scores, curves, stride errors and Bland-Altman data into the result.
  void finish();

 private:
  void add_series(const double* r, double t);
  void add_strides(const double* r, double t);

  TrialResult& res_;
  const std::vector<JointTarget>& joints_;
  const std::vector<SegmentTarget>& segments_;
  const std::size_t J_, K_;
  const std::vector<Quat> q_we_;
  const std::vector<SeriesRef> series_;
  WindowedScorer scorer_;
  std::vector<CycleAccumulator> cycles_;
  std::vector<BlandAltmanAccumulator> ba_;
  std::vector<int> cycle_of_;
  std::vector<StrideSlot> slots_;
  const std::size_t trace_stride_;
  std::vector<double> err_, est_, ref_;
  std::size_t index_ = 0;
};

SecondPass::SecondPass(TrialResult& res, const std::vector<JointTarget>& joints,
                       const std::vector<SegmentTarget>& segments,
                       const std::vector<events::Stride>& strides, std::vector<Quat> q_we,
                       std::size_t outputs, double t_last, const CompareOptions& options)
    : res_(res),
      joints_(joints),
      segments_(segments),
      J_(joints.size()),
      K_(segments.size()),
      q_we_(std::move(q_we)),
      series_(series_of(joints, K_)),
      scorer_(series_.size(), with_reference(series_), {res.score_from_s, options.window_s}),
      cycle_of_(J_, -1),
      trace_stride_(std::max<std::size_t>(1, outputs / 2000)),
      err_(series_.size()),
      est_(series_.size()),
      ref_(series_.size()) {
  for (std::size_t j = 0; j < J_; ++j) {
    if (joints_[j].ref_index[0] < 0) continue;
    ba_.emplace_back(joints_[j].name);
    if (res_.feet.empty()) continue;
    std::size_t foot = 0;
    const int side = events::side_of_name(joints_[j].name);
    for (std::size_t f = 0; f < res_.feet.size(); ++f)
      if (side != 0 && res_.feet[f].side == side) foot = f;
    std::vector<events::Stride> mine;
    for (const auto& st : strides)
      if (st.foot == foot && st.steady) mine.push_back(st);
    cycle_of_[j] = static_cast<int>(cycles_.size());
    cycles_.emplace_back(joints_[j].name, std::move(mine));
  }
  slots_ = detail::stride_slots(strides, res_.feet, res_.score_from_s, t_last);
  for (const auto& sl : slots_) {
    StrideExcerpt ex;
    ex.slot = sl.slot;
    ex.from_events = sl.from_events;
    ex.est_deg.resize(J_);
    ex.ref_deg.resize(J_);
    res_.strides.push_back(std::move(ex));
  }
}

void SecondPass::add(const double* r) {
  const double t = r[0];
  add_series(r, t);
  scorer_.add(t, err_.data(), est_.data(), ref_.data());
  if (t >= res_.score_from_s) {
    const double* e_ang = r + 2;
    const double* r_ang = r + 2 + 3 * J_;
    std::size_t b = 0;
    for (std::size_t j = 0; j < J_; ++j) {
      if (joints_[j].ref_index[0] < 0) continue;
      const double e = e_ang[3 * j], f = r_ang[3 * j];
      ba_[b++].add(e, f, wrap_angle_difference_deg(e, f));
      if (cycle_of_[j] >= 0) cycles_[static_cast<std::size_t>(cycle_of_[j])].add(t, e, f);
    }
  }
  add_strides(r, t);
  ++index_;
}

void SecondPass::add_series(const double* r, double t) {
  const double* e_ang = r + 2;
  const double* r_ang = r + 2 + 3 * J_;
  const double* q_r = r + 2 + 6 * J_;
  const double* q_e = r + 2 + 6 * J_ + 4 * K_;
  for (std::size_t i = 0; i < series_.size(); ++i) {
    const SeriesRef& sr = series_[i];
    if (!sr.orientation) {
      const std::size_t c = sr.joint * 3 + static_cast<std::size_t>(sr.axis);
      est_[i] = e_ang[c];
      ref_[i] = r_ang[c];
      err_[i] = wrap_angle_difference_deg(est_[i], ref_[i]);
    } else {
      const std::size_t k = sr.joint;
      const Quat a(q_r[4 * k], q_r[4 * k + 1], q_r[4 * k + 2], q_r[4 * k + 3]);
      const Quat b(q_e[4 * k], q_e[4 * k + 1], q_e[4 * k + 2], q_e[4 * k + 3]);
      err_[i] = valid_quat(a) && valid_quat(b)
                    ? kDeg * angle_between(a.normalized(), q_we_[k] * b.normalized())
                    : kNaN;
      est_[i] = ref_[i] = kNaN;
      if (index_ % trace_stride_ == 0) {
        res_.orientation[k].t.push_back(t);
        res_.orientation[k].err_deg.push_back(err_[i]);
      }
    }
  }
}

void SecondPass::add_strides(const double* r, double t) {
  const double* e_ang = r + 2;
  const double* r_ang = r + 2 + 3 * J_;
  for (std::size_t s = 0; s < slots_.size(); ++s) {
    const bool in = slots_[s].from_events ? (t >= slots_[s].a && t <= slots_[s].b)
                                          : (t >= slots_[s].a && t < slots_[s].b);
    if (!in) continue;
    StrideExcerpt& ex = res_.strides[s];
    ex.t.push_back(t);
    ex.right_root.push_back(r[1] > 0.5 ? 1 : 0);
    for (std::size_t j = 0; j < J_; ++j) {
      ex.est_deg[j].push_back(e_ang[3 * j]);
      ex.ref_deg[j].push_back(r_ang[3 * j]);
    }
  }
}

void SecondPass::finish() {
  const auto scores = scorer_.finish();
  for (std::size_t i = 0; i < series_.size(); ++i) {
    const SeriesRef& sr = series_[i];
    if (sr.orientation)
      add_rows(res_, segments_[sr.joint].name, "orientation", scores[i]);
    else
      add_rows(res_, joints_[sr.joint].name, kAxes[sr.axis], scores[i]);
  }
  if (!scores.empty())
    for (const auto& w : scores.front())
      if (w.window != "all") res_.windows.push_back(w.window);
  res_.strides.erase(std::remove_if(res_.strides.begin(), res_.strides.end(),
                                    [](const StrideExcerpt& e) { return e.t.size() < 2; }),
                     res_.strides.end());
  for (auto& c : cycles_) {
    c.finish();
    res_.cycles.push_back(c.curve());
    res_.stride_errors.push_back(c.errors());
  }
  for (const auto& b : ba_) res_.bland_altman.push_back(b.result());
}

/// A joint whose whole-trial flexion anti-correlates with the reference has its sign inverted.
void warn_inverted_flexion(TrialResult& res, const std::vector<JointTarget>& joints) {
  for (const JointTarget& jt : joints) {
    const MetricRow* m = nullptr;
    for (const auto& row : res.metrics)
      if (row.target == jt.name && row.axis == "flex" && row.window == "all") m = &row;
    if (m && std::isfinite(m->score.r) && m->score.r < -0.5)
      res.warnings.push_back(jt.name +
                             ": estimated flexion anti-correlates with the "
                             "reference (r = " +
                             format_number(m->score.r, 3) +
                             "): its sign is inverted (proximal and distal swapped?)");
  }
}

}  // namespace

TrialResult run_trial(const VariantSpec& variant, const RecordingSpec& recording,
                      const CompareOptions& options) {
  TrialResult res;
  res.recording = recording.name;
  res.variant = variant.name;
  try {
    AssembledRun run = assemble_trial(variant, recording, options);
    Chain& chain = *run.chain;
    const RecordingLayout& layout = run.driver->layout();
    const auto joints = joint_targets(chain, layout);
    const auto segments = segment_targets(chain, layout);
    for (const auto& j : joints) res.joints.push_back(j.name);
    for (const auto& s : segments) res.segments_scored.push_back(s.name);

    FirstPass first(run, joints, segments, options,
                    recording.path.empty() ? recording.name : recording.path.string());
    first.input().expect_description(run.description);
    std::vector<std::string> smoother_notes;  // segments a smoothed variant left causal
    res.summary = run_assembled(run, first.driver(), first.sink(), {}, &smoother_notes);
    std::vector<Quat> q_we;
    first.finish(chain, options, res, q_we);
    const auto strides = events::strides_of(res.events, res.feet.size(), res.score_from_s);
    res.gait = events::gait_parameters(res.events, res.feet.size(), strides);

    SecondPass second(res, joints, segments, strides, std::move(q_we), first.outputs(),
                      first.t_last(), options);
    first.spill().scan([&](const double* r) { second.add(r); });
    second.finish();
    res.warnings = first.input().warnings();
    for (auto& w : first.plausibility().warnings()) res.warnings.push_back(std::move(w));
    for (const std::string& note : run.notes)  // what `kinfuse run` prints as a note, said here
      if (note.find("orientation corrections (no OrientationCorrectable") != std::string::npos)
        res.warnings.push_back(note);
    for (std::string& note : smoother_notes) res.warnings.push_back(std::move(note));
    warn_inverted_flexion(res, joints);
  } catch (const std::exception& e) {
    TrialResult failed;
    failed.recording = res.recording;
    failed.variant = res.variant;
    failed.error = e.what();
    return failed;
  }
  return res;
}

}  // namespace kinfuse::core::eval
