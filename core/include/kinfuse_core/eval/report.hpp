// The HTML report of `kinfuse compare`: one self-contained file (inline CSS, inline SVG, no
// script, no external resource) showing what the paper's section 3.2 shows, for every variant
// side by side (docs/evaluation.md):
//  * joint flexion of one stride at minutes 1, 5, 10 and 15 against the reference, with the
//    periods where a right-side segment is the root (RL order) shaded grey (paper Figs 4, 6, 8);
//  * box plots of the absolute flexion error per window (1, 5, 10, 15 MIN, ALL; Figs 5, 7, 9);
//  * segment-orientation error (box plot per segment, and over time) where there is a reference;
//  * tables: Pearson r, medians per window and drift, cost; the paper's numbers beside ours
//    where the recording matches one of its conditions (paper.hpp).
// Figures are drawn by gnuplot (`set terminal svg`), run as a child process on temporary data
// files; each figure is an `<figure class="kf-figure">` holding one inline `<svg>`.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "kinfuse_core/eval/compare.hpp"

namespace kinfuse::core::eval {

/// Options of write_html_report().
struct ReportOptions {
  std::string title = "kinfuse compare";
  std::string gnuplot = "gnuplot";   ///< the gnuplot executable (looked up on PATH)
  std::string command_line;          ///< shown in the report header (how it was made)
  double gnuplot_timeout_s = 120.0;  ///< one gnuplot call is killed after this many seconds
};

/// What the report contains.
struct ReportSummary {
  std::size_t figures = 0;  ///< number of kf-figure elements written (each with one svg)
};

/// Runs gnuplot on `script` (a complete script that writes an SVG to `svg_path`) and returns
/// the SVG text ready to be inlined (XML prolog removed, element ids prefixed with `id_prefix`
/// so several figures can share one page). Throws DataError with gnuplot's messages on failure;
/// a gnuplot still running after `timeout_s` seconds is killed (with its process group) and
/// reported as a DataError.
std::string run_gnuplot_svg(const std::string& gnuplot, const std::filesystem::path& script,
                            const std::filesystem::path& svg_path, const std::string& id_prefix,
                            double timeout_s = 120.0);

/// Writes the report for `results` to `path` (atomically). Throws DataError if gnuplot cannot
/// be run, fails or times out (the temporary folder is removed and `path` left untouched).
ReportSummary write_html_report(const std::filesystem::path& path,
                                const std::vector<TrialResult>& results,
                                const ReportOptions& options = {});

}  // namespace kinfuse::core::eval
