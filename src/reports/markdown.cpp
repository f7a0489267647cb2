#include <algorithm>
#include <cstdio>
#include <sstream>
#include <string>

#include "reports/report.hpp"
#include "runner/tracker_factory.hpp"
#include "util/duration.hpp"

namespace needlebench::reports {

namespace {

std::string trimmedFixed(double value, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
  std::string s = buffer;
  if (s.find('.') != std::string::npos) {
    while (!s.empty() && s.back() == '0') s.pop_back();
    if (!s.empty() && s.back() == '.') s.pop_back();
  }
  if (s == "-0") s = "0";
  return s;
}

// Percent with at most one decimal: 0.9 -> "90", 5/6 -> "83.3".
std::string percent(double fraction) { return trimmedFixed(fraction * 100.0, 1); }

// Interval in percent with one decimal: "[9.7, 70.0]".
std::string percentInterval(const Interval& ci) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "[%.1f, %.1f]", ci.low * 100.0, ci.high * 100.0);
  return buffer;
}

std::string signedPoints(double points) {
  const std::string s = trimmedFixed(points, 1);
  if (s == "0" || s[0] == '-') return s;
  return "+" + s;
}

std::string duration(double seconds) { return util::formatDuration(seconds); }

std::string markdownCell(const std::string& text) {
  std::string out;
  for (char ch : text) {
    if (ch == '|') out += '\\';
    out += (ch == '\n') ? ' ' : ch;
  }
  return out;
}

// The applied perturbations, for the conditions with injected ones ("" when none has any).
std::string perturbationTable(const ExperimentSummary& s) {
  bool any = false;
  for (const ConditionSummary& c : s.conditions) any = any || c.perturbation.n > 0;
  if (!any) return "";
  std::ostringstream out;
  char buf[256];
  out << "\nInjected perturbations as applied (theta: the condition's magnitude):\n\n"
      << "| " << markdownCell(s.column)
      << " | Hold | Injected | Median applied (rad) | Below theta/2 | Stopped by an obstacle | "
         "Below theta/2, not stopped | Axes Z_p / R_p / T_p |\n"
         "|---|---|---:|---:|---:|---:|---:|---:|\n";
  for (const ConditionSummary& c : s.conditions) {
    if (c.perturbation.n == 0) continue;
    const PerturbationStats& p = c.perturbation;
    std::snprintf(buf, sizeof buf,
                  " | %s | %d | %.4f | %.1f %% | %.1f %% | %.1f %% | %.2f / %.2f / %.2f |\n",
                  uncertainty::toString(c.config.perturbation.hold), p.n, p.median_applied,
                  100.0 * p.below_half, 100.0 * p.stopped, 100.0 * p.below_half_free, p.normal,
                  p.radial, p.tangent);
    out << "| " << markdownCell(c.label) << buf;
  }
  out << "\nHold contact draws the axis among those the receiving pads hold; attach draws all "
         "three and attaches the needle to the jaws. Outside obstacle stops the full drawn angle "
         "is applied.\n";
  return out.str();
}

// The snap table, for the conditions with physical releases ("" when none has any).
std::string releaseTable(const ExperimentSummary& s) {
  bool any = false;
  for (const ConditionSummary& c : s.conditions) any = any || c.releases.n > 0;
  if (!any) return "";
  std::ostringstream out;
  char buf[256];
  out << "\nNeedle motion in the receiving jaws at each release without an injected "
         "perturbation (the physical snap):\n\n"
      << "| " << markdownCell(s.column)
      << " | Calibration tip error (mm) | Releases | Median (rad) | p90 (rad) | Max (rad) | "
         "Axis shares Z_p / R_p / T_p | Median displacement (mm) | "
         "Closure re-orientation, median (rad) |\n"
         "|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const ConditionSummary& c : s.conditions) {
    if (c.releases.n == 0) continue;
    const ReleaseStats& r = c.releases;
    std::snprintf(buf, sizeof buf,
                  " | %.2f | %d | %.4f | %.4f | %.4f | %.2f / %.2f / %.2f | %.3f | %.4f |\n",
                  1e3 * c.means.calibration_tip_error, r.n, r.median, r.p90, r.max, r.normal,
                  r.radial, r.tangent, 1e3 * r.median_displacement, r.median_closure);
    out << "| " << markdownCell(c.label) << buf;
  }
  out << "\nAxis shares: squared components of each release's rotation axis in the needle's "
         "frame at the receiving grasp point, averaged with the rotation angles as weights. "
         "Closure re-orientation: how far the receiving jaws' own closure turned the needle in "
         "them, before the giver opened.\n";
  return out.str();
}

// The tracker in the loop, for experiments with a stereo-tracked condition ("" otherwise).
std::string trackingTable(const ExperimentSummary& s) {
  bool any = false;
  for (const ConditionSummary& c : s.conditions) {
    any = any || runner::looksAtImages(c.config.tracker.type);
  }
  if (!any) return "";
  std::ostringstream out;
  char buf[256];
  out << "\nThe tracker during these trials, against the simulated truth (means over the "
         "observations that were not lost):\n\n"
      << "| " << markdownCell(s.column)
      << " | Tracker | Observations | Lost | Depth (mm) | Lateral (mm) | Rotation (rad) |\n"
         "|---|---|---:|---:|---:|---:|---:|\n";
  for (const ConditionSummary& c : s.conditions) {
    const TrackingStats& t = c.tracking;
    const double lost = t.observations > 0 ? 100.0 * t.lost / t.observations : 0.0;
    std::snprintf(buf, sizeof buf, " | %s | %d | %.1f %% | %.2f | %.2f | %.4f |\n",
                  description::trackerTypeName(c.config.tracker.type), t.observations, lost,
                  1e3 * t.depth_error, 1e3 * t.lateral_error, t.rotation_error);
    out << "| " << markdownCell(c.label) << buf;
  }
  return out.str();
}

// Re-observation, for experiments with a condition whose executor re-observes ("" otherwise).
std::string reobservationTable(const ExperimentSummary& s) {
  bool any = false;
  for (const ConditionSummary& c : s.conditions) any = any || c.tracking.reobserving;
  if (!any) return "";
  std::ostringstream out;
  char buf[256];
  out << "\nRe-observation (`executor: {reobserve: true}`): the holding arm turned the needle "
         "into view after a look of low confidence; per trial, means:\n\n"
      << "| " << markdownCell(s.column)
      << " | Re-observations | Simulated time (s) | Declined | Trials with one |\n"
         "|---|---:|---:|---:|---:|\n";
  for (const ConditionSummary& c : s.conditions) {
    const TrackingStats& t = c.tracking;
    if (!t.reobserving || c.n == 0) {
      out << "| " << markdownCell(c.label)
          << (t.reobserving ? " | — | — | — | — |\n" : " | off | | | |\n");
      continue;
    }
    const double n = std::max(1, c.n);
    std::snprintf(buf, sizeof buf, " | %.2f | %.2f | %.2f | %d of %d |\n", t.reobservations / n,
                  t.reobservation_time / n, t.reobservations_declined / n, t.reobserved_trials,
                  c.n);
    out << "| " << markdownCell(c.label) << buf;
  }
  out << "Declined: looks that called for one when no motion was predicted to show more of the "
         "needle or none was plannable.\n";
  return out.str();
}

}  // namespace

std::string successesCell(int successes, const description::FailureCounts& failures) {
  std::string out = std::to_string(successes);
  std::string inner;
  for (std::size_t i = 0; i < description::kFailureCodes.size(); ++i) {
    if (failures[i] == 0) continue;
    if (!inner.empty()) inner += ", ";
    inner += std::to_string(failures[i]) + " " + description::kFailureCodes[i];
  }
  if (!inner.empty()) out += " (" + inner + ")";
  return out;
}

std::string markdownSummary(const ExperimentSummary& s) {
  bool any_paper = false;
  for (const ConditionSummary& c : s.conditions) any_paper = any_paper || c.paper.has_value();
  std::ostringstream out;
  out << "### " << markdownCell(s.title.empty() ? s.name : s.title) << "\n\n";
  out << "| " << markdownCell(s.column) << " | Successes | Success rate (%) | Wilson 95% CI |";
  if (s.change_column) out << " Change (%-points) |";
  if (any_paper) out << " Paper | Paper rate (%) |";
  out << "\n|---|---:|---:|---:|" << (s.change_column ? "---:|" : "")
      << (any_paper ? "---:|---:|" : "") << "\n";
  std::vector<std::string> incomplete;
  for (const ConditionSummary& c : s.conditions) {
    out << "| " << markdownCell(c.label) << " | ";
    if (c.n == 0) {
      out << "— | — | — |";
    } else {
      out << successesCell(c.successes, c.failures) << " | " << percent(c.rate) << " | "
          << percentInterval(c.wilson) << " |";
    }
    if (s.change_column) {
      out << " "
          << (c.is_control  ? "control"
              : c.change_pp ? signedPoints(*c.change_pp)
                            : "—")
          << " |";
    }
    if (any_paper) {
      if (c.paper) {
        out << " " << successesCell(c.paper->successes, c.paper->failures) << " | "
            << percent(static_cast<double>(c.paper->successes) / c.paper->trials) << " |";
      } else {
        out << " — | — |";
      }
    }
    out << "\n";
    if (c.n < c.trials) {
      incomplete.push_back(markdownCell(c.label) + ": " + std::to_string(c.n) + " of " +
                           std::to_string(c.trials));
    }
  }
  out << "\n";
  out << "`" << s.name << "` (" << s.source << "): " << s.trials
      << " trials per condition, master seed " << s.master_seed << ".";
  if (!incomplete.empty()) {
    out << " **Incomplete** (trials finished): ";
    for (std::size_t i = 0; i < incomplete.size(); ++i) out << (i ? "; " : "") << incomplete[i];
    out << ".";
  }
  out << "\n";
  if (s.control) {
    const ControlSummary& c = *s.control;
    out << "Change: %-points against " << markdownCell(c.label);
    if (c.source == "measured") {
      out << " as measured in this run (`" << c.experiment << "` condition " << c.condition << ": "
          << c.successes << " of " << c.trials << ", " << percent(c.rate) << "%)";
      if (c.paper_rate) out << "; the paper's: " << percent(*c.paper_rate) << "%";
    } else if (c.source == "paper") {
      out << " as published (" << c.successes << " of " << c.trials << ", " << percent(c.rate)
          << "%)";
    } else {
      out << ", the control row of this table (" << c.successes << " of " << c.trials << ", "
          << percent(c.rate) << "%)";
    }
    out << ".\n";
  }
  if (any_paper) {
    out << "Paper: the published successes and rate of the same condition (failure classes as "
           "the paper reports them).\n";
  }
  out << "Failures: F correction failed, I insecure grasp (the grasp slipped), M missed grasp, "
         "D dropped, T out of tolerance, E simulation error.\n";
  out << perturbationTable(s);
  std::string privileged;
  for (const ConditionSummary& c : s.conditions) {
    if (c.config.executor.privileged) privileged += (privileged.empty() ? "" : ", ") + c.label;
  }
  if (!privileged.empty()) {
    out << "**Privileged**: the executor of " << markdownCell(privileged)
        << " read the simulation's truth (`executor: {privileged: true}`), which no real robot "
           "has.\n";
  }
  for (const ConditionSummary& c : s.conditions) {
    if (c.refused == 0) continue;
    out << "**Refused**: " << c.refused << " E of " << markdownCell(c.label)
        << " asked for the simulation's truth without `executor: {privileged: true}`: "
        << markdownCell(c.refused_detail) << "\n";
  }
  out << releaseTable(s);
  out << trackingTable(s);
  out << reobservationTable(s);
  const runner::Metadata& m = s.metadata;
  out << "Run: git " << m.git_revision;
  if (!m.source_state.empty() && m.source_state != "clean") out << " (" << m.source_state << ")";
  out << ", physics " << s.physics_fingerprint;
  if (!m.settings.empty()) {
    out << ", --set";
    for (const std::string& setting : m.settings) out << " " << setting;
  }
  out << ", MuJoCo " << m.mujoco_version << ", OMPL " << m.ompl_version << ", " << m.compiler
      << ", " << m.jobs << " job" << (m.jobs == 1 ? "" : "s") << ", wall time "
      << duration(m.wall_time) << ", " << m.date << ".\n";
  return out.str();
}

std::string runReadme(const std::vector<ExperimentSummary>& summaries,
                      const std::vector<std::string>& other_tables) {
  std::ostringstream out;
  out << "# needlebench results\n\n";
  out << "Reproduction of Experiments I-III of Lu, Shkurti and Cavusoglu, \"Dual-Arm Needle "
         "Manipulation with the da Vinci Surgical Robot Under Uncertainty\". Each experiment's "
         "directory holds `trials.jsonl` (one line per trial) and `summary.{md,csv,json}`; "
         "`scripts/plot` draws `plots/`.\n\n";
  if (!summaries.empty()) {
    const runner::Metadata& m = summaries.front().metadata;
    out << "Written " << m.date << " by git " << m.git_revision << " (MuJoCo " << m.mujoco_version
        << ", OMPL " << m.ompl_version << ", " << m.compiler << ").\n\n";
  }
  for (const ExperimentSummary& s : summaries) {
    out << markdownSummary(s) << "\nFiles: [summary.md](" << s.name << "/summary.md), [csv]("
        << s.name << "/summary.csv), [json](" << s.name << "/summary.json), [trials](" << s.name
        << "/trials.jsonl).\n\n";
  }
  for (const std::string& table : other_tables) out << table << "\n";
  return out.str();
}

}  // namespace needlebench::reports
