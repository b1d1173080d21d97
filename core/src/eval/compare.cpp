// `kinfuse compare`: variants x recordings through the chain engine, scored (compare.hpp).
#include "kinfuse_core/eval/compare.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <deque>
#include <iomanip>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "kinfuse/errors.hpp"
#include "kinfuse/kinematics.hpp"
#include "kinfuse_core/estimate_writers.hpp"
#include "kinfuse_core/eval/alignment.hpp"
#include "kinfuse_core/eval/plausibility.hpp"
#include "kinfuse_core/eval/streaming.hpp"
#include "kinfuse_core/events.hpp"
#include "kinfuse_core/loader.hpp"
#include "kinfuse_core/run_assembly.hpp"
#include "kinfuse_core/topology.hpp"

namespace kinfuse::core::eval {

namespace {

constexpr double kDeg = 180.0 / 3.14159265358979323846;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr const char* kAxes[3] = {"flex", "add", "rot"};

std::string trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t");
  return std::string(s.substr(b, e - b + 1));
}

std::string normalise_override(std::string text) {
  if (text.rfind("segments.", 0) == 0) text.erase(0, 9);
  return text;
}

bool is_right_side(std::string_view name) {
  return name.rfind("r_", 0) == 0 || name.find("right") != std::string_view::npos;
}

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

constexpr std::size_t kCyclePoints = 101;

// Mean and SD per point by Welford's method (one stride at a time).
struct PointStats {
  std::vector<std::size_t> n = std::vector<std::size_t>(kCyclePoints, 0);
  std::vector<double> mean = std::vector<double>(kCyclePoints, 0.0);
  std::vector<double> m2 = std::vector<double>(kCyclePoints, 0.0);
  void add(std::size_t i, double v) {
    if (!std::isfinite(v)) return;
    ++n[i];
    const double d = v - mean[i];
    mean[i] += d / static_cast<double>(n[i]);
    m2[i] += d * (v - mean[i]);
  }
  void result(std::vector<double>& m, std::vector<double>& sd) const {
    m.assign(kCyclePoints, kNaN);
    sd.assign(kCyclePoints, kNaN);
    for (std::size_t i = 0; i < kCyclePoints; ++i) {
      if (n[i] > 0) m[i] = mean[i];
      if (n[i] > 1) sd[i] = std::sqrt(m2[i] / static_cast<double>(n[i] - 1));
    }
  }
};

struct Running {
  std::size_t n = 0;
  double mean = 0.0, m2 = 0.0;
  void add(double v) {
    if (!std::isfinite(v)) return;
    ++n;
    const double d = v - mean;
    mean += d / static_cast<double>(n);
    m2 += d * (v - mean);
  }
  double sd() const { return n > 1 ? std::sqrt(m2 / static_cast<double>(n - 1)) : kNaN; }
  double mean_or_nan() const { return n ? mean : kNaN; }
};

// The flexion of one joint over its side's steady strides: % gait cycle curves, ROM and peak
// timing errors. Holds the samples of one stride at a time.
class CycleAccumulator {
 public:
  CycleAccumulator(std::string joint, std::vector<events::Stride> strides)
      : joint_(std::move(joint)), strides_(std::move(strides)) {}
  void add(double t, double est, double ref) {
    while (next_ < strides_.size() && t > strides_[next_].t_end) close();
    if (next_ < strides_.size() && t >= strides_[next_].t_begin) {
      t_.push_back(t);
      e_.push_back(est);
      r_.push_back(ref);
    }
  }
  void finish() {
    while (next_ < strides_.size()) close();
  }
  CycleCurve curve() const {
    CycleCurve c;
    c.joint = joint_;
    c.strides = used_;
    est_.result(c.est_mean, c.est_sd);
    ref_.result(c.ref_mean, c.ref_sd);
    return c;
  }
  StrideErrors errors() const {
    StrideErrors s;
    s.joint = joint_;
    s.strides = rom_err_.n;
    s.rom_ref_mean = rom_ref_.mean_or_nan();
    s.rom_est_mean = rom_est_.mean_or_nan();
    s.rom_err_mean = rom_err_.mean_or_nan();
    s.rom_err_sd = rom_err_.sd();
    s.peak_err_mean = peak_err_.mean_or_nan();
    s.peak_err_sd = peak_err_.sd();
    return s;
  }

 private:
  void close() {
    const events::Stride& st = strides_[next_];
    const double T = st.t_end - st.t_begin;
    // Needs samples at both ends (a stride cut by the end of the data is dropped).
    if (t_.size() >= 10 && t_.front() - st.t_begin < 0.05 * T && st.t_end - t_.back() < 0.05 * T) {
      ++used_;
      std::size_t k = 0;
      for (std::size_t p = 0; p < kCyclePoints; ++p) {
        const double tp = st.t_begin + T * static_cast<double>(p) / 100.0;
        while (k + 1 < t_.size() && t_[k + 1] < tp) ++k;
        const std::size_t k1 = std::min(k + 1, t_.size() - 1);
        const double span = t_[k1] - t_[k];
        const double f = span > 0.0 ? std::clamp((tp - t_[k]) / span, 0.0, 1.0) : 0.0;
        est_.add(p, e_[k] + f * (e_[k1] - e_[k]));
        ref_.add(p, r_[k] + f * (r_[k1] - r_[k]));
      }
      double emin = INFINITY, emax = -INFINITY, rmin = INFINITY, rmax = -INFINITY;
      std::size_t ipe = 0, ipr = 0;
      for (std::size_t i = 0; i < t_.size(); ++i) {
        if (std::isfinite(e_[i])) {
          if (e_[i] > emax) ipe = i;
          emin = std::min(emin, e_[i]);
          emax = std::max(emax, e_[i]);
        }
        if (std::isfinite(r_[i])) {
          if (r_[i] > rmax) ipr = i;
          rmin = std::min(rmin, r_[i]);
          rmax = std::max(rmax, r_[i]);
        }
      }
      if (std::isfinite(emax) && std::isfinite(rmax)) {
        rom_est_.add(emax - emin);
        rom_ref_.add(rmax - rmin);
        rom_err_.add((emax - emin) - (rmax - rmin));
        double d = 100.0 * (t_[ipe] - t_[ipr]) / T;
        if (d > 50.0) d -= 100.0;
        if (d < -50.0) d += 100.0;
        peak_err_.add(d);
      }
    }
    // The last sample may also open the next stride (heel strike to heel strike).
    const bool carry =
        next_ + 1 < strides_.size() && !t_.empty() && t_.back() >= strides_[next_ + 1].t_begin;
    const double ct = carry ? t_.back() : 0.0, ce = carry ? e_.back() : 0.0,
                 cr = carry ? r_.back() : 0.0;
    t_.clear();
    e_.clear();
    r_.clear();
    if (carry) {
      t_.push_back(ct);
      e_.push_back(ce);
      r_.push_back(cr);
    }
    ++next_;
  }
  std::string joint_;
  std::vector<events::Stride> strides_;
  std::size_t next_ = 0, used_ = 0;
  std::vector<double> t_, e_, r_;
  PointStats est_, ref_;
  Running rom_est_, rom_ref_, rom_err_, peak_err_;
};

// Bland-Altman accumulation with a bounded, evenly decimated point set.
class BlandAltmanAccumulator {
 public:
  explicit BlandAltmanAccumulator(std::string joint) { ba_.joint = std::move(joint); }
  void add(double est, double ref, double diff) {
    if (!std::isfinite(est) || !std::isfinite(ref) || !std::isfinite(diff)) return;
    diff_.add(diff);
    if (count_++ % step_ == 0) {
      ba_.mean.push_back(0.5 * (est + ref));
      ba_.diff.push_back(diff);
      if (ba_.mean.size() >= kMaxPoints) {
        std::size_t w = 0;
        for (std::size_t i = 0; i < ba_.mean.size(); i += 2, ++w) {
          ba_.mean[w] = ba_.mean[i];
          ba_.diff[w] = ba_.diff[i];
        }
        ba_.mean.resize(w);
        ba_.diff.resize(w);
        step_ *= 2;
      }
    }
  }
  BlandAltman result() const {
    BlandAltman b = ba_;
    b.n = diff_.n;
    b.bias = diff_.mean_or_nan();
    b.sd = diff_.sd();
    return b;
  }

 private:
  static constexpr std::size_t kMaxPoints = 4096;
  BlandAltman ba_;
  Running diff_;
  std::size_t count_ = 0, step_ = 1;
};

// The time interval of each "one stride" panel (paper minutes 1, 5, 10, 15).
struct StrideSlot {
  std::string slot;
  double a = 0.0, b = 0.0;
  bool from_events = false;
};

std::vector<StrideSlot> stride_slots(const std::vector<events::Stride>& strides,
                                     const std::vector<events::FootSource>& feet, double t_from,
                                     double t_last) {
  std::size_t foot = 0;
  for (std::size_t f = 0; f < feet.size(); ++f)
    if (feet[f].side > 0) {
      foot = f;
      break;
    }
  std::vector<StrideSlot> out;
  for (int minute : {1, 5, 10, 15}) {
    const double w = t_from + 60.0 * (minute - 1);
    if (w > t_last - 1.0) continue;
    StrideSlot s;
    s.slot = "min" + std::to_string(minute);
    bool found = false;
    for (const events::Stride& st : strides) {
      if (st.foot != foot || !st.steady || st.t_begin < w) continue;
      if (st.t_begin >= w + 60.0) break;
      s.a = st.t_begin;
      s.b = st.t_end;
      s.from_events = true;
      found = true;
      break;
    }
    if (!found && !feet.empty()) continue;  // no steady stride in this minute
    if (!found) {
      // No insoles: 2.5 s well past the start-up (minute 1: 40 % into the trial, at most 20 s).
      const double from = minute == 1 ? t_from + std::min(20.0, 0.4 * (t_last - t_from)) : w + 5.0;
      if (from + 2.5 > t_last) continue;
      s.a = from;
      s.b = from + 2.5;
    }
    out.push_back(s);
  }
  return out;
}

std::string format_number(double v, int precision = 3) {
  if (!std::isfinite(v)) return "nan";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", precision, v);
  return buf;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

const MetricRow* find_row(const TrialResult& r, const std::string& target, const std::string& axis,
                          const std::string& window) {
  for (const auto& m : r.metrics)
    if (m.target == target && m.axis == axis && m.window == window) return &m;
  return nullptr;
}

}  // namespace

std::vector<std::string> split_outside_brackets(std::string_view text) {
  std::vector<std::string> parts;
  std::string cur;
  int depth = 0;
  for (char c : text) {
    if (c == '[') ++depth;
    if (c == ']') depth = std::max(0, depth - 1);
    if (c == ',' && depth == 0) {
      parts.push_back(trim(cur));
      cur.clear();
    } else {
      cur += c;
    }
  }
  parts.push_back(trim(cur));
  return parts;
}

VariantSpec parse_variant(std::string_view text) {
  const auto eq = text.find('=');
  if (eq == std::string_view::npos || eq == 0)
    throw DataError("--variant '" + std::string(text) +
                    "': expected NAME=CONFIG[,key=value...], e.g. "
                    "mekf=configs/lower_body_7.yaml,*.filter=mekf");
  VariantSpec v;
  v.name = trim(text.substr(0, eq));
  auto parts = split_outside_brackets(text.substr(eq + 1));
  if (parts.empty() || parts[0].empty())
    throw DataError("--variant '" + std::string(text) + "': no topology file after '='");
  v.topology = parts[0];
  for (std::size_t i = 1; i < parts.size(); ++i) {
    if (parts[i].find('=') == std::string::npos)
      throw DataError("--variant '" + std::string(text) + "': override '" + parts[i] +
                      "' is not key=value");
    v.overrides.push_back(normalise_override(parts[i]));
  }
  return v;
}

RecordingSpec parse_recording(std::string_view text) {
  auto parts = split_outside_brackets(text);
  // An empty FILE is a generator's recording (the driver is opened with the empty location):
  // it must then name its driver, which also names it in the outputs.
  const auto names_driver = [&] {
    for (std::size_t i = 1; i < parts.size(); ++i)
      if (parts[i].rfind("driver.name=", 0) == 0 && parts[i].size() > 12) return true;
    return false;
  };
  if (parts.empty() || (parts[0].empty() && !names_driver()))
    throw DataError("--recording '" + std::string(text) +
                    "': expected FILE[,key=value...] (a generator driver without a file: "
                    "--recording ,driver.name=NAME)");
  RecordingSpec r;
  r.path = parts[0];
  r.name = r.path.stem().string();
  for (std::size_t i = 1; i < parts.size(); ++i) {
    if (parts[i].find('=') == std::string::npos)
      throw DataError("--recording '" + std::string(text) + "': override '" + parts[i] +
                      "' is not key=value");
    if (parts[i].rfind("description=", 0) == 0) {
      r.description = parts[i].substr(12);
      continue;
    }
    if (r.path.empty() && parts[i].rfind("driver.name=", 0) == 0) r.name = parts[i].substr(12);
    r.overrides.push_back(normalise_override(parts[i]));
  }
  return r;
}

int joint_order_rank(std::string_view joint) {
  int kind = 3;
  if (joint.find("ankle") != std::string_view::npos)
    kind = 0;
  else if (joint.find("knee") != std::string_view::npos)
    kind = 1;
  else if (joint.find("hip") != std::string_view::npos)
    kind = 2;
  const int side = is_right_side(joint) ? 0 : 1;
  return kind * 2 + side;
}

TrialResult run_trial(const VariantSpec& variant, const RecordingSpec& recording,
                      const CompareOptions& options) {
  TrialResult res;
  res.recording = recording.name;
  res.variant = variant.name;
  try {
    // The run (run_assembly.hpp): topology, the recording's one description, then variant and
    // recording overrides (a recording may choose its driver: driver.name=..., driver.params.K=V).
    RunInputs inputs;
    inputs.topology = variant.topology;
    inputs.recording = recording.path.string();
    inputs.recording_name = recording.name;
    inputs.description = recording.description;
    inputs.plugin_paths = options.plugin_paths;
    inputs.overrides = variant.overrides;
    inputs.overrides.insert(inputs.overrides.end(), recording.overrides.begin(),
                            recording.overrides.end());
    AssembledRun run = assemble_run(inputs);
    Chain& chain = *run.chain;
    SensorDriver* driver = run.driver.get();

    const RecordingLayout& layout = driver->layout();
    const auto joints = joint_targets(chain, layout);
    const auto segments = segment_targets(chain, layout);
    for (const auto& j : joints) res.joints.push_back(j.name);
    for (const auto& s : segments) res.segments_scored.push_back(s.name);
    const std::size_t J = joints.size(), K = segments.size();

    // Pass 1, during the run: gait events, the plausibility check, the online quaternion-average
    // sums, and one spilled record per sample:
    //   t, right_root, est angles [3J], ref angles [3J], q_ref [4K], q_est [4K].
    const std::size_t cols = 2 + 6 * J + 8 * K;
    const std::size_t ref_cols = 3 * J + 4 * K;
    SpillFile spill(cols);
    events::GaitEventDetector detector(events::feet_of(run.topology, layout),
                                       events::thresholds_of(run.topology));
    PlausibilityCheck plausibility(chain);
    std::vector<WorldAlignmentAccumulator> align(K);
    std::deque<std::vector<double>> pending;  // reference rows read but not yet stepped
    std::vector<double> rec(cols);
    double t_first = kNaN, t_last = kNaN;
    std::size_t outputs = 0;
    events::TapDriver tap(*driver, [&](const Frame& f) {
      detector.add(f);
      std::vector<double> row(ref_cols);
      for (std::size_t j = 0; j < J; ++j)
        for (int a = 0; a < 3; ++a) {
          const int idx = joints[j].ref_index[a];
          row[j * 3 + a] =
              idx >= 0 ? kDeg * f.reference_scalars[static_cast<std::size_t>(idx)] : kNaN;
        }
      for (std::size_t k = 0; k < K; ++k) {
        const ReferenceOrientation& r = f.reference_quats[segments[k].ref_index];
        const Quat q = r.valid ? r.q : Quat(kNaN, kNaN, kNaN, kNaN);
        double* d = row.data() + 3 * J + 4 * k;
        d[0] = q.w();
        d[1] = q.x();
        d[2] = q.y();
        d[3] = q.z();
      }
      pending.push_back(std::move(row));
    });
    std::vector<std::array<double, 5>> constraint_sums(chain.joint_count());  // issue 12
    std::vector<double> mag_used_steps(chain.segment_count(), 0.0);
    FunctionSink sink([&](const ChainOutput& out) {
      plausibility.write(out);
      for (std::size_t j = 0; j < out.constraints.size(); ++j) {
        const JointConstraintDiagnostics& c = out.constraints[j];
        if (!c.active) continue;
        std::array<double, 5>& a = constraint_sums[j];
        if (c.weight > 0.0) a[0] += c.residual, a[1] += 1.0;
        a[2] += c.excitation;
        a[3] += c.flagged ? 1.0 : 0.0;
        a[4] += 1.0;
      }
      for (std::size_t s = 0; s < out.mag_used.size(); ++s) mag_used_steps[s] += out.mag_used[s];
      if (pending.empty())
        throw UsageError("compare: an output without a frame read before it (t = " +
                         std::to_string(out.t) + " s)");
      const std::vector<double>& ref = pending.front();
      if (outputs == 0) t_first = out.t;
      t_last = out.t;
      ++outputs;
      rec[0] = out.t;
      rec[1] = is_right_side(out.root_name) ? 1.0 : 0.0;
      for (std::size_t j = 0; j < J; ++j)
        for (int a = 0; a < 3; ++a)
          rec[2 + j * 3 + a] = kDeg * out.joint_angles[joints[j].chain_index][a];
      std::copy(ref.begin(), ref.begin() + 3 * J, rec.begin() + 2 + 3 * J);
      for (std::size_t k = 0; k < K; ++k) {
        const double* qr = ref.data() + 3 * J + 4 * k;
        const Quat q_ref(qr[0], qr[1], qr[2], qr[3]);
        const Quat& q = out.segments[segments[k].chain_index].q;
        const Quat q_est = segments[k].imu_frame ? q * segments[k].q_si : q;
        std::copy(qr, qr + 4, rec.begin() + 2 + 6 * J + 4 * k);
        double* d = rec.data() + 2 + 6 * J + 4 * K + 4 * k;
        d[0] = q_est.w();
        d[1] = q_est.x();
        d[2] = q_est.y();
        d[3] = q_est.z();
        if (out.t >= t_first + options.alignment_skip_s) align[k].add(q_ref, q_est);
      }
      spill.append(rec.data());
      pending.pop_front();
    });
    res.summary = run_recording(chain, tap, sink);
    for (std::size_t j = 0; j < constraint_sums.size(); ++j) {
      const std::array<double, 5>& a = constraint_sums[j];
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
      if (chain.topology().segments[s].magnetometer != "auto" || outputs == 0) continue;
      res.magnetometers.push_back(
          {chain.segment_name(s), mag_used_steps[s] / static_cast<double>(outputs)});
    }
    if (!pending.empty() || outputs == 0)
      throw UsageError("compare: " + std::to_string(detector.frames()) + " frames read but " +
                       std::to_string(outputs) + " outputs");
    res.step_us_per_sample =
        res.summary.samples > 0 ? 1e6 * res.summary.step_wall_s / res.summary.samples : kNaN;
    res.feet = detector.feet();
    res.events = detector.events();
    res.score_from_s = t_first + std::max(0.0, options.score_skip_s);
    const auto strides = events::strides_of(res.events, res.feet.size(), res.score_from_s);
    res.gait = events::gait_parameters(res.events, res.feet.size(), strides);

    std::vector<Quat> q_we(K);
    for (std::size_t k = 0; k < K; ++k) {
      const WorldAlignment al = align[k].result(options.alignment_skip_s);
      q_we[k] = al.q_we;
      OrientationTrace trace;
      trace.segment = segments[k].name;
      trace.q_we = al.q_we;
      trace.alignment_samples = al.samples;
      res.orientation.push_back(std::move(trace));
    }

    // Pass 2 over the spilled records: windows, whole trial, curves, Bland-Altman, strides.
    struct SeriesRef {
      std::size_t joint = 0;
      int axis = 0;
      bool orientation = false;
    };
    std::vector<SeriesRef> series;
    std::vector<bool> with_r;
    for (std::size_t j = 0; j < J; ++j)
      for (int a = 0; a < 3; ++a)
        if (joints[j].ref_index[a] >= 0) {
          series.push_back({j, a, false});
          with_r.push_back(true);
        }
    for (std::size_t k = 0; k < K; ++k) {
      series.push_back({k, 0, true});
      with_r.push_back(false);
    }
    WindowedScorer scorer(series.size(), with_r, {res.score_from_s, options.window_s});
    std::vector<CycleAccumulator> cycles;
    std::vector<BlandAltmanAccumulator> ba;
    std::vector<int> cycle_of(J, -1);
    for (std::size_t j = 0; j < J; ++j) {
      if (joints[j].ref_index[0] < 0) continue;
      ba.emplace_back(joints[j].name);
      if (res.feet.empty()) continue;
      std::size_t foot = 0;
      const int side = events::side_of_name(joints[j].name);
      for (std::size_t f = 0; f < res.feet.size(); ++f)
        if (side != 0 && res.feet[f].side == side) foot = f;
      std::vector<events::Stride> mine;
      for (const auto& st : strides)
        if (st.foot == foot && st.steady) mine.push_back(st);
      cycle_of[j] = static_cast<int>(cycles.size());
      cycles.emplace_back(joints[j].name, std::move(mine));
    }
    const auto slots = stride_slots(strides, res.feet, res.score_from_s, t_last);
    for (const auto& sl : slots) {
      StrideExcerpt ex;
      ex.slot = sl.slot;
      ex.from_events = sl.from_events;
      ex.est_deg.resize(J);
      ex.ref_deg.resize(J);
      res.strides.push_back(std::move(ex));
    }
    const std::size_t trace_stride = std::max<std::size_t>(1, outputs / 2000);
    std::vector<double> err(series.size()), est(series.size()), ref(series.size());
    std::size_t index = 0;
    spill.scan([&](const double* r) {
      const double t = r[0];
      const double* e_ang = r + 2;
      const double* r_ang = r + 2 + 3 * J;
      const double* q_r = r + 2 + 6 * J;
      const double* q_e = r + 2 + 6 * J + 4 * K;
      for (std::size_t i = 0; i < series.size(); ++i) {
        const SeriesRef& sr = series[i];
        if (!sr.orientation) {
          const std::size_t c = sr.joint * 3 + static_cast<std::size_t>(sr.axis);
          est[i] = e_ang[c];
          ref[i] = r_ang[c];
          err[i] = wrap_angle_difference_deg(est[i], ref[i]);
        } else {
          const std::size_t k = sr.joint;
          const Quat a(q_r[4 * k], q_r[4 * k + 1], q_r[4 * k + 2], q_r[4 * k + 3]);
          const Quat b(q_e[4 * k], q_e[4 * k + 1], q_e[4 * k + 2], q_e[4 * k + 3]);
          err[i] = valid_quat(a) && valid_quat(b)
                       ? kDeg * angle_between(a.normalized(), q_we[k] * b.normalized())
                       : kNaN;
          est[i] = ref[i] = kNaN;
          if (index % trace_stride == 0) {
            res.orientation[k].t.push_back(t);
            res.orientation[k].err_deg.push_back(err[i]);
          }
        }
      }
      scorer.add(t, err.data(), est.data(), ref.data());
      if (t >= res.score_from_s) {
        std::size_t b = 0;
        for (std::size_t j = 0; j < J; ++j) {
          if (joints[j].ref_index[0] < 0) continue;
          const double e = e_ang[3 * j], f = r_ang[3 * j];
          ba[b++].add(e, f, wrap_angle_difference_deg(e, f));
          if (cycle_of[j] >= 0) cycles[static_cast<std::size_t>(cycle_of[j])].add(t, e, f);
        }
      }
      for (std::size_t s = 0; s < slots.size(); ++s) {
        const bool in = slots[s].from_events ? (t >= slots[s].a && t <= slots[s].b)
                                             : (t >= slots[s].a && t < slots[s].b);
        if (!in) continue;
        StrideExcerpt& ex = res.strides[s];
        ex.t.push_back(t);
        ex.right_root.push_back(r[1] > 0.5 ? 1 : 0);
        for (std::size_t j = 0; j < J; ++j) {
          ex.est_deg[j].push_back(e_ang[3 * j]);
          ex.ref_deg[j].push_back(r_ang[3 * j]);
        }
      }
      ++index;
    });
    const auto scores = scorer.finish();
    for (std::size_t i = 0; i < series.size(); ++i) {
      const SeriesRef& sr = series[i];
      if (sr.orientation)
        add_rows(res, segments[sr.joint].name, "orientation", scores[i]);
      else
        add_rows(res, joints[sr.joint].name, kAxes[sr.axis], scores[i]);
    }
    if (!scores.empty())
      for (const auto& w : scores.front())
        if (w.window != "all") res.windows.push_back(w.window);
    res.strides.erase(std::remove_if(res.strides.begin(), res.strides.end(),
                                     [](const StrideExcerpt& e) { return e.t.size() < 2; }),
                      res.strides.end());
    for (auto& c : cycles) {
      c.finish();
      res.cycles.push_back(c.curve());
      res.stride_errors.push_back(c.errors());
    }
    for (const auto& b : ba) res.bland_altman.push_back(b.result());
    res.warnings = plausibility.warnings();
    for (std::size_t j = 0; j < J; ++j) {
      const MetricRow* m = nullptr;
      for (const auto& row : res.metrics)
        if (row.target == joints[j].name && row.axis == "flex" && row.window == "all") m = &row;
      if (m && std::isfinite(m->score.r) && m->score.r < -0.5)
        res.warnings.push_back(joints[j].name +
                               ": estimated flexion anti-correlates with the "
                               "reference (r = " +
                               format_number(m->score.r, 3) +
                               "): its sign is inverted (proximal and distal swapped?)");
    }
  } catch (const std::exception& e) {
    TrialResult failed;
    failed.recording = res.recording;
    failed.variant = res.variant;
    failed.error = e.what();
    return failed;
  }
  return res;
}

std::string progress_line(const TrialResult& r, std::size_t done, std::size_t total) {
  std::ostringstream os;
  os << "[" << done << "/" << total << "] " << r.recording << " x " << r.variant;
  if (r.error.empty()) {
    os << ": " << r.summary.samples << " samples, " << r.summary.realtime_factor << "x real time\n";
  } else {
    os << ": FAILED: " << r.error << "\n";
  }
  return os.str();
}

std::vector<TrialResult> run_compare(const std::vector<VariantSpec>& variants,
                                     const std::vector<RecordingSpec>& recordings,
                                     const CompareOptions& options) {
  const std::size_t n = variants.size() * recordings.size();
  std::vector<TrialResult> results(n);
  unsigned workers = options.jobs ? options.jobs : std::thread::hardware_concurrency();
  workers = std::max(1u, std::min<unsigned>(workers, static_cast<unsigned>(n)));
  std::atomic<std::size_t> next{0};
  std::mutex done_mutex;
  auto work = [&] {
    for (std::size_t i = next++; i < n; i = next++) {
      const auto& rec = recordings[i / variants.size()];
      const auto& var = variants[i % variants.size()];
      results[i] = run_trial(var, rec, options);
      if (options.on_done) {
        std::lock_guard<std::mutex> lock(done_mutex);
        options.on_done(results[i]);
      }
    }
  };
  std::vector<std::thread> pool;
  for (unsigned w = 1; w < workers; ++w) pool.emplace_back(work);
  work();
  for (auto& th : pool) th.join();
  return results;
}

void write_metrics_csv(const std::filesystem::path& path, const std::vector<TrialResult>& results) {
  AtomicFile file(path);
  std::FILE* f = file.stream();
  std::fputs(
      "recording,variant,target,axis,window,n,median,q1,q3,whisker_lo,whisker_hi,rmse,r,"
      "drift_deg_per_min\n",
      f);
  for (const auto& res : results)
    for (const auto& m : res.metrics) {
      const auto& s = m.score;
      std::fprintf(
          f, "%s,%s,%s,%s,%s,%zu,%s,%s,%s,%s,%s,%s,%s,%s\n", csv_field(m.recording).c_str(),
          csv_field(m.variant).c_str(), m.target.c_str(), m.axis.c_str(), m.window.c_str(),
          s.abs_error.n, format_number(s.abs_error.median, 4).c_str(),
          format_number(s.abs_error.q1, 4).c_str(), format_number(s.abs_error.q3, 4).c_str(),
          format_number(s.abs_error.whisker_lo, 4).c_str(),
          format_number(s.abs_error.whisker_hi, 4).c_str(), format_number(s.rmse, 4).c_str(),
          format_number(s.r, 5).c_str(), format_number(s.drift_per_minute, 5).c_str());
    }
  file.commit();
}

std::vector<std::filesystem::path> write_events_csvs(const std::filesystem::path& dir,
                                                     const std::vector<TrialResult>& results) {
  std::vector<std::filesystem::path> written;
  std::vector<std::string> done;
  for (const auto& r : results) {
    if (!r.error.empty() || r.feet.empty()) continue;
    if (std::find(done.begin(), done.end(), r.recording) != done.end()) continue;
    done.push_back(r.recording);
    const auto path = dir / (r.recording + "_events.csv");
    events::write_events_csv(path, r.feet, r.events);
    written.push_back(path);
  }
  return written;
}

void write_cost_csv(const std::filesystem::path& path, const std::vector<TrialResult>& results) {
  AtomicFile file(path);
  std::FILE* f = file.stream();
  std::fputs(
      "recording,variant,samples,duration_s,wall_s,step_us_per_sample,realtime_factor,"
      "root_switches,no_load_samples,error\n",
      f);
  for (const auto& r : results) {
    std::fprintf(f, "%s,%s,%zu,%s,%s,%s,%s,%zu,%zu,%s\n", csv_field(r.recording).c_str(),
                 csv_field(r.variant).c_str(), r.summary.samples,
                 format_number(r.summary.duration_s, 3).c_str(),
                 format_number(r.summary.wall_s, 3).c_str(),
                 format_number(r.step_us_per_sample, 3).c_str(),
                 format_number(r.summary.realtime_factor, 1).c_str(), r.summary.root_switches,
                 r.summary.no_load_samples, csv_field(r.error).c_str());
  }
  file.commit();
}

namespace {

// Column list of one recording's summary: joints' flexion, then segments' orientation.
struct SummaryColumns {
  std::vector<std::string> joints, segments;
};

SummaryColumns summary_columns(const std::vector<const TrialResult*>& rows) {
  SummaryColumns c;
  for (const auto* r : rows) {
    for (const auto& j : r->joints)
      if (std::find(c.joints.begin(), c.joints.end(), j) == c.joints.end()) c.joints.push_back(j);
    for (const auto& s : r->segments_scored)
      if (std::find(c.segments.begin(), c.segments.end(), s) == c.segments.end())
        c.segments.push_back(s);
  }
  return c;
}

std::vector<std::pair<std::string, std::vector<const TrialResult*>>> by_recording(
    const std::vector<TrialResult>& results) {
  std::vector<std::pair<std::string, std::vector<const TrialResult*>>> out;
  for (const auto& r : results) {
    auto it = std::find_if(out.begin(), out.end(), [&](auto& p) { return p.first == r.recording; });
    if (it == out.end()) {
      out.push_back({r.recording, {}});
      it = out.end() - 1;
    }
    it->second.push_back(&r);
  }
  return out;
}

}  // namespace

std::string format_summary_table(const std::vector<TrialResult>& results) {
  std::ostringstream os;
  for (const auto& [recording, rows] : by_recording(results)) {
    const SummaryColumns cols = summary_columns(rows);
    os << "recording " << recording
       << " (whole trial; joints: flexion median |error| deg / r; segments: orientation median / "
          "RMSE deg)\n";
    os << std::left << std::setw(18) << "variant";
    for (const auto& j : cols.joints) os << std::setw(14) << j;
    for (const auto& s : cols.segments) os << std::setw(14) << s;
    os << std::setw(12) << "us/sample"
       << "x realtime\n";
    for (const auto* r : rows) {
      os << std::setw(18) << r->variant;
      if (!r->error.empty()) {
        os << "FAILED: " << r->error << "\n";
        continue;
      }
      for (const auto& j : cols.joints) {
        const MetricRow* m = find_row(*r, j, "flex", "all");
        os << std::setw(14)
           << (m ? format_number(m->score.abs_error.median, 2) + "/" + format_number(m->score.r, 3)
                 : "-");
      }
      for (const auto& s : cols.segments) {
        const MetricRow* m = find_row(*r, s, "orientation", "all");
        os << std::setw(14)
           << (m ? format_number(m->score.abs_error.median, 2) + "/" +
                       format_number(m->score.rmse, 2)
                 : "-");
      }
      os << std::setw(12) << format_number(r->step_us_per_sample, 2)
         << format_number(r->summary.realtime_factor, 0) << "\n";
    }
    os << "\n";
  }
  return os.str();
}

std::string format_summary_markdown(const std::vector<TrialResult>& results) {
  std::ostringstream os;
  for (const auto& [recording, rows] : by_recording(results)) {
    const SummaryColumns cols = summary_columns(rows);
    os << "### " << recording << "\n\n| variant |";
    for (const auto& j : cols.joints) os << " " << j << " flex median / r |";
    for (const auto& s : cols.segments)
      os << " " << s << " median (deg) | " << s << " RMSE (deg) |";
    os << " µs/sample | × real time |\n|---|";
    for (std::size_t i = 0; i < cols.joints.size(); ++i) os << "---|";
    for (std::size_t i = 0; i < cols.segments.size(); ++i) os << "---|---|";
    os << "---|---|\n";
    for (const auto* r : rows) {
      os << "| " << r->variant << " |";
      if (!r->error.empty()) {
        os << " failed: " << r->error << " |\n";
        continue;
      }
      for (const auto& j : cols.joints) {
        const MetricRow* m = find_row(*r, j, "flex", "all");
        os << " "
           << (m ? format_number(m->score.abs_error.median, 2) + " / " +
                       format_number(m->score.r, 3)
                 : "-")
           << " |";
      }
      for (const auto& s : cols.segments) {
        const MetricRow* m = find_row(*r, s, "orientation", "all");
        os << " " << (m ? format_number(m->score.abs_error.median, 2) : "-") << " | "
           << (m ? format_number(m->score.rmse, 2) : "-") << " |";
      }
      os << " " << format_number(r->step_us_per_sample, 2) << " | "
         << format_number(r->summary.realtime_factor, 0) << " |\n";
    }
    os << "\n";
  }
  return os.str();
}

}  // namespace kinfuse::core::eval
