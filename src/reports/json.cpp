#include <algorithm>
#include <nlohmann/json.hpp>
#include <string>
#include <variant>

#include "description/schema.hpp"
#include "reports/report.hpp"
#include "sim/fingerprint.hpp"

namespace needlebench::reports {

namespace {

using json = nlohmann::ordered_json;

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

}  // namespace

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

}  // namespace needlebench::reports
