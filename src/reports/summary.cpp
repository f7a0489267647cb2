#include "reports/summary.hpp"

#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <utility>

#include "runner/provenance.hpp"

namespace needlebench::reports {

namespace {

using json = nlohmann::ordered_json;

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

}  // namespace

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

}  // namespace needlebench::reports
