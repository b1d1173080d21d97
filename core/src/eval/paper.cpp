// The paper's numbers and the condition matching (paper.hpp).
#include "kinfuse_core/eval/paper.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <sstream>

namespace kinfuse::core::eval {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// 0 ankle, 1 knee, 2 hip, -1 other; side 0 right, 1 left.
bool joint_kind_side(std::string_view joint, int* kind, int* side) {
  *kind = joint.find("ankle") != std::string_view::npos  ? 0
          : joint.find("knee") != std::string_view::npos ? 1
          : joint.find("hip") != std::string_view::npos  ? 2
                                                         : -1;
  if (joint.rfind("r_", 0) == 0 || joint.find("right") != std::string_view::npos)
    *side = 0;
  else if (joint.rfind("l_", 0) == 0 || joint.find("left") != std::string_view::npos)
    *side = 1;
  else
    return false;
  return *kind >= 0;
}

std::string fmt(double v, int precision) {
  if (!std::isfinite(v)) return "–";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", precision, v);
  return buf;
}

}  // namespace

PaperCondition detect_condition(std::string_view recording) {
  if (recording.find("treadmill_4kmh") != std::string_view::npos)
    return PaperCondition::kTreadmill4;
  if (recording.find("treadmill_6kmh") != std::string_view::npos)
    return PaperCondition::kTreadmill6;
  if (recording.find("stairs") != std::string_view::npos) return PaperCondition::kStairs;
  return PaperCondition::kNone;
}

const char* to_string(PaperCondition condition) {
  switch (condition) {
    case PaperCondition::kTreadmill4:
      return "treadmill 4 km/h";
    case PaperCondition::kTreadmill6:
      return "treadmill 6 km/h";
    case PaperCondition::kStairs:
      return "stairs loop";
    case PaperCondition::kNone:
      break;
  }
  return "";
}

double paper_median_deg(PaperCondition condition, std::string_view joint) {
  int kind = 0, side = 0;
  if (!joint_kind_side(joint, &kind, &side)) return kNaN;
  // Section 3.2 / Fig. 5 and Fig. 9 text: [kind][side], side 0 = right.
  static constexpr double kTreadmill4[3][2] = {{kNaN, kNaN}, {3.9, 3.7}, {3.0, 2.3}};
  static constexpr double kStairs[3][2] = {{2.7, 3.0}, {3.3, 2.4}, {3.1, 2.6}};
  switch (condition) {
    case PaperCondition::kTreadmill4:
      return kTreadmill4[kind][side];
    case PaperCondition::kStairs:
      return kStairs[kind][side];
    default:
      return kNaN;
  }
}

double paper_pearson_r(PaperCondition condition, std::string_view joint) {
  int kind = 0, side = 0;
  if (!joint_kind_side(joint, &kind, &side)) return kNaN;
  // Table 2, mean over subjects, [kind][side] with side 0 = right.
  static constexpr double k4[3][2] = {{0.89, 0.86}, {0.94, 0.92}, {0.97, 0.97}};
  static constexpr double k6[3][2] = {{0.77, 0.71}, {0.92, 0.89}, {0.96, 0.96}};
  static constexpr double kS[3][2] = {{0.84, 0.82}, {0.97, 0.97}, {0.99, 0.96}};
  switch (condition) {
    case PaperCondition::kTreadmill4:
      return k4[kind][side];
    case PaperCondition::kTreadmill6:
      return k6[kind][side];
    case PaperCondition::kStairs:
      return kS[kind][side];
    default:
      return kNaN;
  }
}

std::string recording_group(std::string_view recording) {
  std::string name(recording);
  for (const char* prefix : {"_subject", "_seed", "_s"}) {
    const auto pos = name.rfind(prefix);
    if (pos == std::string::npos) continue;
    const std::size_t digits = pos + std::string_view(prefix).size();
    if (digits >= name.size()) continue;
    if (std::all_of(name.begin() + static_cast<long>(digits), name.end(),
                    [](char c) { return std::isdigit(static_cast<unsigned char>(c)) != 0; }))
      return name.substr(0, pos);
  }
  return name;
}

std::string format_paper_comparison_markdown(const std::vector<TrialResult>& results) {
  // group -> variant -> joint -> sums
  struct Acc {
    double median = 0, r = 0, growth = 0;
    int n_median = 0, n_r = 0, n_growth = 0;
  };
  std::vector<std::string> groups, variants, joints;
  std::map<std::string, std::map<std::string, std::map<std::string, Acc>>> acc;
  std::map<std::string, int> group_size;
  auto add_unique = [](std::vector<std::string>& v, const std::string& s) {
    if (std::find(v.begin(), v.end(), s) == v.end()) v.push_back(s);
  };
  for (const auto& res : results) {
    if (!res.error.empty() || res.joints.empty()) continue;
    const std::string g = recording_group(res.recording);
    add_unique(groups, g);
    add_unique(variants, res.variant);
    for (const auto& j : res.joints) add_unique(joints, j);
    for (const auto& j : res.joints) {
      Acc& a = acc[g][res.variant][j];
      double m1 = kNaN, m15 = kNaN;
      for (const auto& m : res.metrics) {
        if (m.target != j || m.axis != "flex") continue;
        if (m.window == "all") {
          if (std::isfinite(m.score.abs_error.median)) {
            a.median += m.score.abs_error.median;
            ++a.n_median;
          }
          if (std::isfinite(m.score.r)) {
            a.r += m.score.r;
            ++a.n_r;
          }
        }
        if (m.window == "min1") m1 = m.score.abs_error.median;
        if (m.window == "min15") m15 = m.score.abs_error.median;
      }
      if (std::isfinite(m1) && std::isfinite(m15)) {
        a.growth += m15 - m1;
        ++a.n_growth;
      }
    }
  }
  if (groups.empty()) return {};
  std::sort(joints.begin(), joints.end(), [](const std::string& a, const std::string& b) {
    return joint_order_rank(a) < joint_order_rank(b);
  });
  for (const auto& res : results)
    if (res.error.empty() && !res.joints.empty()) ++group_size[recording_group(res.recording)];

  std::ostringstream os;
  os << "Whole-trial median absolute flexion error in degrees, ours (paper), and Pearson r, "
        "ours (paper); mean over the recordings of a group. \"1→15 min\": change of the median "
        "from minute 1 to minute 15, mean over joints (– if the trials are shorter).\n\n";
  for (const auto& g : groups) {
    const PaperCondition cond = detect_condition(g);
    int n_runs = 0;
    for (const auto& v : variants) n_runs += acc[g].count(v) ? 1 : 0;
    os << "#### " << g;
    if (cond != PaperCondition::kNone) os << " — paper condition: " << to_string(cond);
    os << " (" << group_size[g] / std::max(1, n_runs) << " recording(s))\n\n| variant |";
    for (const auto& j : joints) os << " " << j << " median | " << j << " r |";
    os << " 1→15 min |\n|---|";
    for (std::size_t i = 0; i < joints.size(); ++i) os << "---|---|";
    os << "---|\n";
    for (const auto& v : variants) {
      if (!acc[g].count(v)) continue;
      os << "| " << v << " |";
      double growth = 0;
      int n_growth = 0;
      for (const auto& j : joints) {
        const Acc& a = acc[g][v][j];
        const double med = a.n_median ? a.median / a.n_median : kNaN;
        const double r = a.n_r ? a.r / a.n_r : kNaN;
        os << " " << fmt(med, 2);
        const double pm = paper_median_deg(cond, j);
        if (std::isfinite(pm)) os << " (" << fmt(pm, 1) << ")";
        os << " | " << fmt(r, 3);
        const double pr = paper_pearson_r(cond, j);
        if (std::isfinite(pr)) os << " (" << fmt(pr, 2) << ")";
        os << " |";
        if (a.n_growth) {
          growth += a.growth / a.n_growth;
          ++n_growth;
        }
      }
      os << " " << (n_growth ? fmt(growth / n_growth, 2) : std::string("–")) << " |\n";
    }
    os << "\n";
  }
  return os.str();
}

}  // namespace kinfuse::core::eval
