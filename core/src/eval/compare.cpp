// `kinfuse compare`: variants x recordings through the chain engine, scored (compare.hpp).
#include "kinfuse_core/eval/compare.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "kinfuse/errors.hpp"
#include "kinfuse_core/estimate_writers.hpp"
#include "kinfuse_core/eval/alignment.hpp"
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

// A SensorDriver that forwards to another one and shows every frame read to a callback, so the
// reference columns (which the chain output does not carry) can be collected in step with the
// engine's outputs: run_recording() steps every frame it reads exactly once, in order.
class TeeDriver final : public SensorDriver {
 public:
  TeeDriver(SensorDriver& inner, std::function<void(const Frame&)> on_frame)
      : inner_(inner), on_frame_(std::move(on_frame)) {}
  void open(const std::string& location) override { inner_.open(location); }
  const RecordingLayout& layout() const override { return inner_.layout(); }
  bool read(Frame& frame) override {
    const bool more = inner_.read(frame);
    if (more) on_frame_(frame);
    return more;
  }
  std::string recording_description() const override { return inner_.recording_description(); }

 private:
  SensorDriver& inner_;
  std::function<void(const Frame&)> on_frame_;
};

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

// The recorded series of one run: references from the frames, estimates from the outputs.
struct Series {
  std::vector<double> t_frame, t_out;
  std::vector<std::vector<double>> ref_angle, est_angle;  // [joint * 3 + axis][sample], degrees
  std::vector<std::vector<Quat>> ref_q, est_q;            // [segment target][sample]
  std::vector<std::uint8_t> right_root;
};

void add_rows(TrialResult& res, const std::string& target, const std::string& axis,
              const std::vector<WindowScore>& scores) {
  for (const auto& s : scores)
    res.metrics.push_back({res.recording, res.variant, target, axis, s.window, s});
}

std::size_t index_at_or_after(const std::vector<double>& t, double time) {
  return static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), time) - t.begin());
}

// One stride at `t_from` or after: from a switch to a right-side root (start of an RL period) to
// the next one; 2.5 s from t_from where the root does not alternate (single segment, one root).
std::pair<std::size_t, std::size_t> pick_stride(const std::vector<double>& t,
                                                const std::vector<std::uint8_t>& right_root,
                                                double t_from) {
  const std::size_t from = std::max<std::size_t>(1, index_at_or_after(t, t_from));
  auto next_rl_start = [&](std::size_t i) {
    for (; i < t.size(); ++i)
      if (right_root[i] && !right_root[i - 1]) return i;
    return t.size();
  };
  const std::size_t a = next_rl_start(from);
  const std::size_t b = a < t.size() ? next_rl_start(a + 1) : t.size();
  if (a < t.size() && b < t.size() && t[b] - t[a] < 4.0 && t[a] - t_from < 4.0) return {a, b + 1};
  return {std::min(from, t.size()), index_at_or_after(t, t_from + 2.5)};
}

void extract_strides(const Series& s, std::size_t joints, TrialResult& res) {
  if (s.t_out.size() < 2) return;
  const double t0 = s.t_out.front();
  for (int minute : {1, 5, 10, 15}) {
    const double from = t0 + 60.0 * (minute - 1) + 5.0;  // past the start-up and first steps
    if (from > s.t_out.back() - 1.0) continue;
    const auto [a, b] = pick_stride(s.t_out, s.right_root, from);
    if (b <= a + 1) continue;
    StrideExcerpt ex;
    ex.slot = "min" + std::to_string(minute);
    ex.t.assign(s.t_out.begin() + a, s.t_out.begin() + b);
    ex.right_root.assign(s.right_root.begin() + a, s.right_root.begin() + b);
    for (std::size_t j = 0; j < joints; ++j) {
      const auto& e = s.est_angle[j * 3];
      const auto& r = s.ref_angle[j * 3];
      ex.est_deg.emplace_back(e.begin() + a, e.begin() + b);
      ex.ref_deg.emplace_back(r.begin() + a, r.begin() + b);
    }
    res.strides.push_back(std::move(ex));
  }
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
  if (parts.empty() || parts[0].empty())
    throw DataError("--recording '" + std::string(text) + "': expected FILE[,key=value...]");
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

    Series s;
    s.ref_angle.resize(joints.size() * 3);
    s.est_angle.resize(joints.size() * 3);
    s.ref_q.resize(segments.size());
    s.est_q.resize(segments.size());
    TeeDriver tee(*driver, [&](const Frame& f) {
      s.t_frame.push_back(f.t);
      for (std::size_t j = 0; j < joints.size(); ++j)
        for (int a = 0; a < 3; ++a) {
          const int idx = joints[j].ref_index[a];
          s.ref_angle[j * 3 + a].push_back(
              idx >= 0 ? kDeg * f.reference_scalars[static_cast<std::size_t>(idx)] : kNaN);
        }
      for (std::size_t k = 0; k < segments.size(); ++k) {
        const ReferenceOrientation& r = f.reference_quats[segments[k].ref_index];
        s.ref_q[k].push_back(r.valid ? r.q : Quat(kNaN, kNaN, kNaN, kNaN));
      }
    });
    FunctionSink sink([&](const ChainOutput& out) {
      s.t_out.push_back(out.t);
      s.right_root.push_back(is_right_side(out.root_name) ? 1 : 0);
      for (std::size_t j = 0; j < joints.size(); ++j)
        for (int a = 0; a < 3; ++a)
          s.est_angle[j * 3 + a].push_back(kDeg * out.joint_angles[joints[j].chain_index][a]);
      for (std::size_t k = 0; k < segments.size(); ++k) {
        const Quat& q = out.segments[segments[k].chain_index].q;
        s.est_q[k].push_back(segments[k].imu_frame ? q * segments[k].q_si : q);
      }
    });
    res.summary = run_recording(chain, tee, sink);
    if (s.t_frame.size() != s.t_out.size())
      throw UsageError("compare: " + std::to_string(s.t_frame.size()) + " frames read but " +
                       std::to_string(s.t_out.size()) + " outputs");
    res.step_us_per_sample =
        res.summary.samples > 0 ? 1e6 * res.summary.step_wall_s / res.summary.samples : kNaN;

    const auto windows = paper_windows(s.t_out.front(), s.t_out.back());
    for (std::size_t j = 0; j < joints.size(); ++j)
      for (int a = 0; a < 3; ++a) {
        if (joints[j].ref_index[a] < 0) continue;
        const auto& est = s.est_angle[j * 3 + a];
        const auto& ref = s.ref_angle[j * 3 + a];
        add_rows(res, joints[j].name, kAxes[a],
                 score_windows(s.t_out, angle_errors_deg(est, ref), est, ref, windows));
      }
    for (std::size_t k = 0; k < segments.size(); ++k) {
      OrientationTrace trace;
      trace.segment = segments[k].name;
      const WorldAlignment al =
          estimate_world_alignment(s.ref_q[k], s.est_q[k], s.t_out, options.alignment_skip_s);
      trace.q_we = al.q_we;
      trace.alignment_samples = al.samples;
      const auto err = orientation_errors_deg(s.ref_q[k], s.est_q[k], al.q_we);
      add_rows(res, segments[k].name, "orientation", score_windows(s.t_out, err, {}, {}, windows));
      const std::size_t stride = std::max<std::size_t>(1, err.size() / 2000);
      for (std::size_t i = 0; i < err.size(); i += stride) {
        trace.t.push_back(s.t_out[i]);
        trace.err_deg.push_back(err[i]);
      }
      res.orientation.push_back(std::move(trace));
    }
    extract_strides(s, joints.size(), res);
  } catch (const std::exception& e) {
    TrialResult failed;
    failed.recording = res.recording;
    failed.variant = res.variant;
    failed.error = e.what();
    return failed;
  }
  return res;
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
