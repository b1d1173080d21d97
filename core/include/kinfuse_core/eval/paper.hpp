// The paper's own results (Šlajpah et al. 2014, section 3.2 and Table 2; method notes section 5)
// and the matching of recordings to its three conditions, so reports can show them beside ours.
//
// A recording matches a condition by its name: `treadmill_4kmh`, `treadmill_6kmh` or `stairs`
// anywhere in it (the names `kinfuse simulate` and tools/reproduce_paper.sh use). Recordings of
// one condition that differ only by a subject suffix (`_s<N>`, `_seed<N>`, `_subject<N>` at the
// end) form one group, averaged as the paper averages over its five subjects.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "kinfuse_core/eval/compare.hpp"

namespace kinfuse::core::eval {

/// The paper's evaluation conditions.
enum class PaperCondition {
  kNone,        ///< not one of the paper's conditions
  kTreadmill4,  ///< 15 min treadmill, 4 km/h
  kTreadmill6,  ///< 15 min treadmill, 6 km/h
  kStairs,      ///< ~15 min on the 13 m loop with 3 stairs up and down
};

/// The condition a recording name matches.
PaperCondition detect_condition(std::string_view recording);
/// "treadmill 4 km/h", "treadmill 6 km/h", "stairs loop", "" for kNone.
const char* to_string(PaperCondition condition);

/// The paper's whole-trial median absolute flexion error of `joint` (r_/l_ + ankle|knee|hip),
/// degrees; NaN where the paper gives none (4 km/h ankles, all of 6 km/h).
double paper_median_deg(PaperCondition condition, std::string_view joint);
/// The paper's mean Pearson r of the flexion of `joint`; NaN where not given.
double paper_pearson_r(PaperCondition condition, std::string_view joint);

/// The group name of a recording: its name without a trailing subject suffix.
std::string recording_group(std::string_view recording);

/// Markdown: per recording group and variant, the whole-trial median absolute flexion error and
/// Pearson r of each joint, averaged over the group's recordings, beside the paper's numbers,
/// and the change of the median from minute 1 to minute 15 (mean over joints). Empty if no
/// result has joint angles.
std::string format_paper_comparison_markdown(const std::vector<TrialResult>& results);

}  // namespace kinfuse::core::eval
