#include "reports/report.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <variant>

#include "description/schema.hpp"
#include "runner/atomic_file.hpp"
#include "runner/provenance.hpp"
#include "runner/tracker_factory.hpp"
#include "sim/fingerprint.hpp"
#include "util/duration.hpp"
#include "util/error.hpp"

namespace needlebench::reports {

namespace {

using json = nlohmann::ordered_json;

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

std::string csvField(const std::string& text) {
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string out = "\"";
  for (char ch : text) {
    if (ch == '"') out += '"';
    out += ch;
  }
  return out + "\"";
}

std::string number(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.10g", value);
  return buffer;
}

json failuresJson(const description::FailureCounts& failures) {
  json j = json::object();
  for (std::size_t i = 0; i < description::kFailureCodes.size(); ++i) {
    j[std::string(1, description::kFailureCodes[i])] = failures[i];
  }
  return j;
}

json schemaValueJson(const description::SchemaValue& v) {
  struct Visitor {
    json operator()(std::monostate) const { return nullptr; }
    json operator()(double x) const { return x; }
    json operator()(long long x) const { return x; }
    json operator()(bool x) const { return x; }
    json operator()(const std::string& x) const { return x; }
    json operator()(const std::vector<double>& x) const { return x; }
  };
  return std::visit(Visitor{}, v);
}

// Every key the schema echoes (description/schema.hpp), by section, in SI units.
json conditionConfigJson(const description::ResolvedCondition& c) {
  json j = json::object();
  for (const description::EchoedSection& section : description::echoCondition(c)) {
    json values = json::object();
    for (const auto& [key, value] : section.values) values[key] = schemaValueJson(value);
    j[section.name] = std::move(values);
  }
  return j;
}

json metadataJson(const runner::Metadata& m) {
  return {{"git_revision", m.git_revision},
          {"source_state", m.source_state},
          {"settings", m.settings},
          {"mujoco_version", m.mujoco_version},
          {"ompl_version", m.ompl_version},
          {"compiler", m.compiler},
          {"master_seed", m.master_seed},
          {"trials", m.trials},
          {"jobs", m.jobs},
          {"wall_time", m.wall_time},
          {"date", m.date},
          {"command", m.command}};
}

json optionalNumber(const std::optional<double>& value) {
  return value ? json(*value) : json(nullptr);
}

ReleaseStats releaseStats(const std::vector<runner::ReleaseMotion>& releases, int injected) {
  ReleaseStats st;
  st.n = static_cast<int>(releases.size());
  st.injected = injected;
  if (releases.empty()) return st;
  std::vector<double> angles, displacements, closures;
  double weight = 0.0;
  for (const runner::ReleaseMotion& r : releases) {
    angles.push_back(r.angle);
    closures.push_back(r.closure.angle);
    displacements.push_back(r.displacement);
    st.normal += r.angle * r.normal;
    st.radial += r.angle * r.radial;
    st.tangent += r.angle * r.tangent;
    weight += r.angle;
  }
  if (weight > 0.0) {
    st.normal /= weight;
    st.radial /= weight;
    st.tangent /= weight;
  }
  st.median = quantile(angles, 0.5);
  st.p90 = quantile(angles, 0.9);
  st.max = quantile(angles, 1.0);
  st.median_displacement = quantile(displacements, 0.5);
  st.median_closure = quantile(closures, 0.5);
  return st;
}

json releaseJson(const ReleaseStats& r) {
  return {{"n", r.n},
          {"injected", r.injected},
          {"median_angle", r.median},
          {"p90_angle", r.p90},
          {"max_angle", r.max},
          {"share_normal", r.normal},
          {"share_radial", r.radial},
          {"share_tangent", r.tangent},
          {"median_displacement", r.median_displacement},
          {"median_closure_angle", r.median_closure}};
}

PerturbationStats perturbationStats(const std::vector<runner::ReleaseMotion>& injected,
                                    double theta) {
  PerturbationStats st;
  st.n = static_cast<int>(injected.size());
  if (injected.empty()) return st;
  std::vector<double> applied;
  int below = 0, stopped = 0, below_free = 0, normal = 0, radial = 0, tangent = 0;
  for (const runner::ReleaseMotion& r : injected) {
    applied.push_back(r.applied);
    const bool low = r.applied < 0.5 * theta;
    below += low ? 1 : 0;
    if (!r.stopped_by.empty()) {
      ++stopped;
    } else {
      below_free += low ? 1 : 0;
    }
    normal += r.axis == "normal" ? 1 : 0;
    radial += r.axis == "radial" ? 1 : 0;
    tangent += r.axis == "tangent" ? 1 : 0;
  }
  const double n = static_cast<double>(st.n);
  st.median_applied = quantile(applied, 0.5);
  st.below_half = below / n;
  st.stopped = stopped / n;
  st.below_half_free = stopped < st.n ? below_free / static_cast<double>(st.n - stopped) : 0.0;
  st.normal = normal / n;
  st.radial = radial / n;
  st.tangent = tangent / n;
  return st;
}

json perturbationJson(const PerturbationStats& p) {
  return {{"n", p.n},
          {"median_applied", p.median_applied},
          {"share_below_half", p.below_half},
          {"share_stopped", p.stopped},
          {"share_below_half_free", p.below_half_free},
          {"share_normal", p.normal},
          {"share_radial", p.radial},
          {"share_tangent", p.tangent}};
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

ControlLookup makeControlLookup(const std::filesystem::path& run_dir,
                                const std::vector<ExperimentSummary>& summaries) {
  // Copies the counts so that the lookup stays valid after `summaries` changes.
  std::map<std::pair<std::string, int>, MeasuredCount> known;
  for (const ExperimentSummary& s : summaries) {
    for (const ConditionSummary& c : s.conditions) {
      known[{s.name, c.index}] = MeasuredCount{c.successes, c.n};
    }
  }
  return [run_dir, known](const std::string& experiment,
                          int condition) -> std::optional<MeasuredCount> {
    const auto it = known.find({experiment, condition});
    if (it != known.end()) return it->second;
    std::ifstream in(run_dir / experiment / "summary.json");
    if (!in) return std::nullopt;
    try {
      const json j = json::parse(in);
      for (const json& c : j.at("conditions")) {
        if (c.at("index").get<int>() == condition) {
          return MeasuredCount{c.at("successes").get<int>(), c.at("n").get<int>()};
        }
      }
    } catch (const std::exception&) {
      return std::nullopt;
    }
    return std::nullopt;
  };
}

ExperimentSummary summarize(const description::ExperimentConfig& config,
                            const std::vector<runner::TrialRecord>& records,
                            const runner::Metadata& metadata, const ControlLookup& lookup) {
  ExperimentSummary s;
  s.name = config.name;
  s.title = config.title;
  s.source = config.source;
  s.column = config.report.column;
  s.master_seed = config.master_seed;
  s.trials = config.trials;
  s.change_column =
      config.report.control.has_value() || config.report.control_condition.has_value();
  s.grid = config.grid;
  s.metadata = metadata;

  for (const description::ResolvedCondition& rc : config.conditions) {
    ConditionSummary c;
    c.index = rc.index;
    c.label = rc.label;
    c.trials = config.trials;
    c.paper = rc.paper;
    c.config = rc;
    c.tracking.reobserving = description::reobserves(rc.executor);
    c.physics_fingerprint = runner::conditionFingerprint(rc);
    s.conditions.push_back(std::move(c));
  }
  {
    std::vector<std::string> fingerprints;
    for (const ConditionSummary& c : s.conditions) fingerprints.push_back(c.physics_fingerprint);
    s.physics_fingerprint = runner::experimentFingerprint(fingerprints);
  }
  // Count each (condition, trial) once.
  std::set<std::pair<int, int>> seen;
  std::vector<std::vector<runner::ReleaseMotion>> physical(s.conditions.size());
  std::vector<std::vector<runner::ReleaseMotion>> injected(s.conditions.size());
  for (const runner::TrialRecord& r : records) {
    if (r.condition < 0 || r.condition >= static_cast<int>(s.conditions.size())) continue;
    if (r.trial < 0 || r.trial >= config.trials) continue;
    if (!seen.insert({r.condition, r.trial}).second) continue;
    ConditionSummary& c = s.conditions[static_cast<std::size_t>(r.condition)];
    ++c.n;
    if (r.outcome == runner::Outcome::kSuccess) {
      ++c.successes;
    } else {
      const char code = runner::outcomeCode(r.outcome);
      for (std::size_t i = 0; i < description::kFailureCodes.size(); ++i) {
        if (description::kFailureCodes[i] == code) ++c.failures[i];
      }
      if (r.error_kind == "privileged access" && c.refused++ == 0) c.refused_detail = r.detail;
    }
    TrialMeans& m = c.means;
    m.final_position_error += r.final_position_error;
    m.final_rotation_error += r.final_rotation_error;
    m.grasp_position_error += r.grasp_position_error;
    m.grasp_rotation_error += r.grasp_rotation_error;
    m.handoffs += r.handoffs;
    m.perturbations += r.perturbations;
    m.corrections += r.corrections;
    m.sim_time += r.sim_time;
    m.wall_time += r.wall_time;
    m.planning_time += r.planning_time;
    m.replanning_time += r.replanning_time;
    m.calibration_tip_error += r.calibration_tip_error;
    TrackingStats& t = c.tracking;
    const int tracked = r.observations - r.lost_observations;
    t.observations += r.observations;
    t.lost += r.lost_observations;
    t.depth_error += tracked * r.tracking_depth_error;  // sums until the end
    t.lateral_error += tracked * r.tracking_lateral_error;
    t.rotation_error += tracked * r.tracking_rotation_error;
    t.reobserving = t.reobserving || r.reobserving;  // e.g. a Python executor that turned it on
    t.reobservations += r.reobservations;
    t.reobservation_time += r.reobservation_time;
    t.reobservations_declined += r.reobservations_declined;
    if (r.reobservations > 0) ++t.reobserved_trials;
    for (const runner::ReleaseMotion& release : r.releases) {
      if (!release.released) continue;  // a missed closure: no release, no snap
      if (release.injected) {
        ++c.releases.injected;
        injected[static_cast<std::size_t>(r.condition)].push_back(release);
      } else {
        physical[static_cast<std::size_t>(r.condition)].push_back(release);
      }
    }
  }
  for (std::size_t k = 0; k < s.conditions.size(); ++k) {
    s.conditions[k].releases = releaseStats(physical[k], s.conditions[k].releases.injected);
    s.conditions[k].perturbation =
        perturbationStats(injected[k], s.conditions[k].config.perturbation.magnitude);
  }
  s.complete = true;
  for (ConditionSummary& c : s.conditions) {
    if (c.n < c.trials) s.complete = false;
    c.rate = c.n > 0 ? static_cast<double>(c.successes) / c.n : 0.0;
    c.wilson = wilson(c.successes, c.n);
    if (const int tracked = c.tracking.observations - c.tracking.lost; tracked > 0) {
      c.tracking.depth_error /= tracked;
      c.tracking.lateral_error /= tracked;
      c.tracking.rotation_error /= tracked;
    }
    if (c.n > 0) {
      const double n = static_cast<double>(c.n);
      TrialMeans& m = c.means;
      for (double* v :
           {&m.final_position_error, &m.final_rotation_error, &m.grasp_position_error,
            &m.grasp_rotation_error, &m.handoffs, &m.perturbations, &m.corrections, &m.sim_time,
            &m.wall_time, &m.planning_time, &m.replanning_time, &m.calibration_tip_error}) {
        *v /= n;
      }
    }
  }

  // The control row.
  if (config.report.control) {
    const description::ControlConfig& cc = *config.report.control;
    ControlSummary control;
    control.label = cc.label;
    control.paper_rate = static_cast<double>(cc.successes) / cc.trials;
    std::optional<MeasuredCount> measured;
    if (cc.experiment && lookup) measured = lookup(*cc.experiment, cc.condition);
    if (measured && measured->n > 0) {
      control.successes = measured->successes;
      control.trials = measured->n;
      control.source = "measured";
      control.experiment = *cc.experiment;
      control.condition = cc.condition;
    } else {
      control.successes = cc.successes;
      control.trials = cc.trials;
      control.source = "paper";
    }
    control.rate = static_cast<double>(control.successes) / control.trials;
    s.control = control;
  } else if (config.report.control_condition) {
    const int k = *config.report.control_condition;
    ConditionSummary& row = s.conditions[static_cast<std::size_t>(k)];
    row.is_control = true;
    if (row.n > 0) {
      ControlSummary control;
      control.label = row.label;
      control.successes = row.successes;
      control.trials = row.n;
      control.rate = row.rate;
      control.source = "condition";
      control.condition = k;
      if (row.paper) {
        control.paper_rate = static_cast<double>(row.paper->successes) / row.paper->trials;
      }
      s.control = control;
    }
  }
  for (ConditionSummary& c : s.conditions) {
    if (s.control && c.n > 0) c.change_pp = (c.rate - s.control->rate) * 100.0;
    if (s.control && s.control->paper_rate && c.paper) {
      c.paper_change_pp =
          (static_cast<double>(c.paper->successes) / c.paper->trials - *s.control->paper_rate) *
          100.0;
    }
  }
  return s;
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

std::string csvSummary(const ExperimentSummary& s) {
  // rate, wilson_low, wilson_high as fractions; change_pp in %-points; empty cell = unknown.
  std::ostringstream out;
  out << "experiment,condition,label,trials,n,successes";
  for (char code : description::kFailureCodes) out << ',' << code;
  out << ",rate,wilson_low,wilson_high,change_pp,control_label,control_source,control_rate,"
         "paper_trials,paper_successes";
  for (char code : description::kFailureCodes) out << ",paper_" << code;
  out << ",paper_rate,paper_change_pp,mean_handoffs,mean_perturbations,mean_corrections,"
         "mean_final_position_error,mean_final_rotation_error,mean_wall_time,perturbation_hold,"
         "injected,median_applied,share_below_half,share_stopped,share_below_half_free,"
         "share_normal,share_radial,share_tangent,physics_fingerprint,privileged,"
         "mean_reobservations,mean_reobservation_time\n";
  for (const ConditionSummary& c : s.conditions) {
    out << csvField(s.name) << ',' << c.index << ',' << csvField(c.label) << ',' << c.trials << ','
        << c.n << ',' << c.successes;
    for (int f : c.failures) out << ',' << f;
    out << ',' << number(c.rate) << ',' << number(c.wilson.low) << ',' << number(c.wilson.high)
        << ',' << (c.change_pp ? number(*c.change_pp) : "") << ','
        << (s.control ? csvField(s.control->label) : "") << ','
        << (s.control ? s.control->source : "") << ',' << (s.control ? number(s.control->rate) : "")
        << ',';
    if (c.paper) {
      out << c.paper->trials << ',' << c.paper->successes;
      for (int f : c.paper->failures) out << ',' << f;
      out << ',' << number(static_cast<double>(c.paper->successes) / c.paper->trials);
    } else {
      out << ',';
      for (std::size_t i = 0; i < description::kFailureCodes.size(); ++i) out << ',';
      out << ',';
    }
    out << ',' << (c.paper_change_pp ? number(*c.paper_change_pp) : "") << ','
        << number(c.means.handoffs) << ',' << number(c.means.perturbations) << ','
        << number(c.means.corrections) << ',' << number(c.means.final_position_error) << ','
        << number(c.means.final_rotation_error) << ',' << number(c.means.wall_time) << ','
        << uncertainty::toString(c.config.perturbation.hold) << ',' << c.perturbation.n << ','
        << number(c.perturbation.median_applied) << ',' << number(c.perturbation.below_half) << ','
        << number(c.perturbation.stopped) << ',' << number(c.perturbation.below_half_free) << ','
        << number(c.perturbation.normal) << ',' << number(c.perturbation.radial) << ','
        << number(c.perturbation.tangent) << ',' << c.physics_fingerprint << ','
        << (c.config.executor.privileged ? "true" : "false") << ',';
    // Empty cells: the condition does not re-observe.
    if (c.tracking.reobserving && c.n > 0) {
      out << number(c.tracking.reobservations / static_cast<double>(c.n)) << ','
          << number(c.tracking.reobservation_time / c.n);
    } else {
      out << ',';
    }
    out << '\n';
  }
  return out.str();
}

std::string jsonSummary(const ExperimentSummary& s) {
  bool privileged = false;  // some condition's executor read the truth
  for (const ConditionSummary& c : s.conditions) {
    privileged = privileged || c.config.executor.privileged;
  }
  json j;
  j["format"] = "needlebench-summary-1";
  j["experiment"] = {{"name", s.name},
                     {"title", s.title},
                     {"source", s.source},
                     {"column", s.column},
                     {"master_seed", s.master_seed},
                     {"trials", s.trials},
                     {"complete", s.complete},
                     {"change_column", s.change_column},
                     {"physics_fingerprint", s.physics_fingerprint},
                     {"physics_code", sim::physicsCodeHash()},
                     {"privileged", privileged}};
  // Only for grids, so that other experiments' summaries keep their shape. Condition k is the
  // cell whose index along axis a is (k / product of the later axes' sizes) % size of a.
  if (!s.grid.empty()) {
    json grid = json::array();
    for (const description::GridAxis& axis : s.grid) {
      grid.push_back({{"key", axis.key}, {"values", axis.values}});
    }
    j["experiment"]["grid"] = std::move(grid);
  }
  j["metadata"] = metadataJson(s.metadata);
  if (s.control) {
    const ControlSummary& c = *s.control;
    j["control"] = {{"label", c.label},
                    {"successes", c.successes},
                    {"trials", c.trials},
                    {"rate", c.rate},
                    {"source", c.source},
                    {"experiment", c.source == "measured" ? json(c.experiment) : json(nullptr)},
                    {"condition", c.source == "paper" ? json(nullptr) : json(c.condition)},
                    {"paper_rate", optionalNumber(c.paper_rate)}};
  } else {
    j["control"] = nullptr;
  }
  json conditions = json::array();
  for (const ConditionSummary& c : s.conditions) {
    json row;
    row["index"] = c.index;
    row["label"] = c.label;
    row["trials"] = c.trials;
    row["n"] = c.n;
    row["successes"] = c.successes;
    row["failures"] = failuresJson(c.failures);
    row["successes_cell"] = successesCell(c.successes, c.failures);
    row["rate"] = c.rate;
    row["wilson"] = {{"low", c.wilson.low}, {"high", c.wilson.high}, {"z", 1.96}};
    row["change_pp"] = optionalNumber(c.change_pp);
    row["is_control"] = c.is_control;
    if (c.paper) {
      row["paper"] = {{"successes", c.paper->successes},
                      {"trials", c.paper->trials},
                      {"failures", failuresJson(c.paper->failures)},
                      {"successes_cell", successesCell(c.paper->successes, c.paper->failures)},
                      {"rate", static_cast<double>(c.paper->successes) / c.paper->trials},
                      {"change_pp", optionalNumber(c.paper_change_pp)}};
    } else {
      row["paper"] = nullptr;
    }
    const TrialMeans& m = c.means;
    row["means"] = {{"final_position_error", m.final_position_error},
                    {"final_rotation_error", m.final_rotation_error},
                    {"grasp_position_error", m.grasp_position_error},
                    {"grasp_rotation_error", m.grasp_rotation_error},
                    {"handoffs", m.handoffs},
                    {"perturbations", m.perturbations},
                    {"corrections", m.corrections},
                    {"sim_time", m.sim_time},
                    {"wall_time", m.wall_time},
                    {"planning_time", m.planning_time},
                    {"replanning_time", m.replanning_time},
                    {"calibration_tip_error", m.calibration_tip_error}};
    row["releases"] = releaseJson(c.releases);
    row["perturbation"] = perturbationJson(c.perturbation);
    row["tracking"] = {{"observations", c.tracking.observations},
                       {"lost", c.tracking.lost},
                       {"depth_error", c.tracking.depth_error},
                       {"lateral_error", c.tracking.lateral_error},
                       {"rotation_error", c.tracking.rotation_error}};
    if (c.tracking.reobserving) {
      const double n = std::max(1, c.n);
      row["tracking"]["reobservation"] = {{"reobservations", c.tracking.reobservations},
                                          {"time", c.tracking.reobservation_time},
                                          {"declined", c.tracking.reobservations_declined},
                                          {"trials", c.tracking.reobserved_trials},
                                          {"per_trial", c.tracking.reobservations / n},
                                          {"time_per_trial", c.tracking.reobservation_time / n}};
    }
    row["physics_fingerprint"] = c.physics_fingerprint;
    row["config"] = conditionConfigJson(c.config);
    conditions.push_back(std::move(row));
  }
  j["conditions"] = std::move(conditions);
  // replace: a path in argv (the command) may hold any byte; JSON holds UTF-8 only.
  return j.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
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

void writeSummaries(const std::filesystem::path& experiment_dir, const ExperimentSummary& summary) {
  std::filesystem::create_directories(experiment_dir);
  runner::writeFileAtomic(experiment_dir / "summary.md", markdownSummary(summary));
  runner::writeFileAtomic(experiment_dir / "summary.csv", csvSummary(summary));
  runner::writeFileAtomic(experiment_dir / "summary.json", jsonSummary(summary));
}

void writeRunReadme(const std::filesystem::path& run_dir,
                    const std::vector<ExperimentSummary>& summaries) {
  std::set<std::string> names;
  for (const ExperimentSummary& s : summaries) names.insert(s.name);
  std::vector<std::filesystem::path> others;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(run_dir, ec)) {
    const std::filesystem::path md = entry.path() / "summary.md";
    if (entry.is_directory() && !names.count(entry.path().filename().string()) &&
        std::filesystem::exists(md)) {
      others.push_back(md);
    }
  }
  std::sort(others.begin(), others.end());
  std::vector<std::string> tables;
  for (const auto& md : others) {
    std::ifstream in(md);
    std::ostringstream text;
    text << in.rdbuf();
    tables.push_back(text.str());
  }
  std::filesystem::create_directories(run_dir);
  runner::writeFileAtomic(run_dir / "README.md", runReadme(summaries, tables));
}

}  // namespace needlebench::reports
