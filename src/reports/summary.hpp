// A summary of one experiment's trials: per condition the successes with their failure classes,
// the rate, its Wilson 95% interval, the change in %-points against a control, the paper's
// figures, the means, the physical snap, the applied perturbations and the tracker in the loop
// (summarize); the writers of its tables are report.hpp's.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "description/config.hpp"
#include "reports/stats.hpp"
#include "runner/outcome.hpp"
#include "runner/provenance.hpp"

namespace needlebench::reports {

// Means over the finished trials of a condition.
struct TrialMeans {
  double final_position_error = 0;
  double final_rotation_error = 0;
  double grasp_position_error = 0;
  double grasp_rotation_error = 0;
  double handoffs = 0;
  double perturbations = 0;
  double corrections = 0;
  double sim_time = 0;
  double wall_time = 0;
  double planning_time = 0;
  double replanning_time = 0;
  double calibration_tip_error = 0;
};

// The needle's motion in the receiving jaws at the releases of a condition's trials where no
// perturbation was injected: the physical snap. Angles in rad, displacement in m; the axis
// shares are angle-weighted means of the per-release shares (sum 1).
struct ReleaseStats {
  int n = 0;         // physical releases
  int injected = 0;  // releases with an injected perturbation (not in the statistics)
  double median = 0, p90 = 0, max = 0;
  double normal = 0, radial = 0, tangent = 0;
  double median_displacement = 0;
  // rad: the median re-orientation of the needle in the receiving jaws during their own
  // closure (before the giver opens), at the same releases.
  double median_closure = 0;
};

// The injected perturbations of a condition's trials as applied (ReleaseMotion's perturbation):
// angles in rad, shares in [0, 1]. theta is the condition's perturbation.magnitude.
struct PerturbationStats {
  int n = 0;                   // injected releases
  double median_applied = 0;   // rad
  double below_half = 0;       // share applied < theta / 2
  double stopped = 0;          // share stopped by an obstacle
  double below_half_free = 0;  // share applied < theta / 2 among those not stopped (0 if none)
  double normal = 0, radial = 0, tangent = 0;  // shares of the applied axes Z_p / R_p / T_p
};

// The tracker in the loop over a condition's trials, as the runner measured it against the
// truth: every observation the executors made, the lost ones, and the mean errors of the others.
struct TrackingStats {
  int observations = 0;
  int lost = 0;
  double depth_error = 0;     // m, mean over tracked observations
  double lateral_error = 0;   // m
  double rotation_error = 0;  // rad
  // Re-observation (execution/reobserve.hpp), when the condition's executor re-observes: the
  // motions made, their simulated time, and the looks that called for one but got none (totals
  // over the trials; the reports give them per trial).
  bool reobserving = false;
  int reobservations = 0;
  double reobservation_time = 0;  // s
  int reobservations_declined = 0;
  int reobserved_trials = 0;  // trials with at least one re-observation motion
};

struct ConditionSummary {
  int index = 0;
  std::string label;
  int trials = 0;  // configured
  int n = 0;       // finished
  int successes = 0;
  description::FailureCounts failures{};  // order F, I, M, D, T, E
  double rate = 0;                        // successes / n (0 when n = 0)
  Interval wilson;
  std::optional<double> change_pp;  // (rate - control rate) * 100
  bool is_control = false;          // this row is the control (report.control_condition)
  // E trials whose method asked for the simulation's truth without `executor: {privileged:
  // true}` (error kind "privileged access"), and the first one's detail.
  int refused = 0;
  std::string refused_detail;
  std::optional<description::PaperFigures> paper;
  std::optional<double> paper_change_pp;  // the paper's rate against the paper's control
  TrialMeans means;
  ReleaseStats releases;
  PerturbationStats perturbation;
  TrackingStats tracking;
  description::ResolvedCondition config;
  std::string physics_fingerprint;  // conditionFingerprint (runner/provenance.hpp)
};

struct ControlSummary {
  std::string label;
  int successes = 0;
  int trials = 0;
  double rate = 0;
  // "paper" (the figures in the file), "measured" (experiment/condition of this run) or
  // "condition" (report.control_condition).
  std::string source;
  std::string experiment;  // for "measured"
  int condition = 0;       // for "measured" and "condition"
  // The paper's control rate, for paper_change_pp (absent when unknown).
  std::optional<double> paper_rate;
};

struct ExperimentSummary {
  std::string name;
  std::string title;
  std::string source;
  std::string column;
  std::uint64_t master_seed = 0;
  int trials = 0;
  bool complete = false;       // every condition has all its trials
  bool change_column = false;  // the configuration names a control (report.control[_condition])
  std::optional<ControlSummary> control;
  std::vector<ConditionSummary> conditions;
  std::vector<description::GridAxis>
      grid;                         // the experiment's grid axes, if its conditions came from one
  std::string physics_fingerprint;  // experimentFingerprint of the conditions'
  runner::Metadata metadata;
};

// Measured successes and finished trials of condition `condition` of experiment `experiment`, if
// known (used for report.control.experiment).
struct MeasuredCount {
  int successes = 0;
  int n = 0;
};
using ControlLookup =
    std::function<std::optional<MeasuredCount>(const std::string& experiment, int condition)>;

// Looks controls up among `summaries`, then in run_dir/<experiment>/summary.json.
ControlLookup makeControlLookup(const std::filesystem::path& run_dir,
                                const std::vector<ExperimentSummary>& summaries);

// Summarises the records of one experiment (records of other conditions or beyond the configured
// trials are ignored).
ExperimentSummary summarize(const description::ExperimentConfig& config,
                            const std::vector<runner::TrialRecord>& records,
                            const runner::Metadata& metadata, const ControlLookup& lookup = {});

}  // namespace needlebench::reports
