#include "runner/trial_log.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <exception>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "runner/atomic_file.hpp"
#include "runner/batch.hpp"
#include "runner/json_fields.hpp"
#include "util/error.hpp"

namespace needlebench::runner {

namespace {

using json = nlohmann::ordered_json;

namespace f = json_fields;

// An optional number (absent or null: fallback; NaN is written as null).
double numberOr(const json& j, const std::string& prefix, const char* key, double fallback) {
  const auto it = j.find(key);
  if (it == j.end() || it->is_null()) return fallback;
  return f::number(j, prefix, key);
}

int intOr(const json& j, const char* key, int fallback) {
  const auto it = j.find(key);
  if (it == j.end() || it->is_null()) return fallback;
  return f::integer32(j, "", key, 0, std::numeric_limits<int>::max());
}

std::string textOr(const json& j, const std::string& prefix, const char* key) {
  return j.contains(key) ? f::text(j, prefix, key) : std::string();
}

json axisMotionJson(const AxisMotion& m) {
  return {{"angle", m.angle},
          {"normal", m.normal},
          {"radial", m.radial},
          {"tangent", m.tangent},
          {"displacement", m.displacement}};
}

AxisMotion parseAxisMotion(const json& j, const std::string& at) {
  AxisMotion m;
  m.angle = f::number(j, at, "angle");
  m.normal = f::number(j, at, "normal");
  m.radial = f::number(j, at, "radial");
  m.tangent = f::number(j, at, "tangent");
  m.displacement = f::number(j, at, "displacement");
  return m;
}

}  // namespace

TrialLog::TrialLog(const std::filesystem::path& path) : path_(path) {
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    throw util::InputError(path.string() + ": cannot open for writing: " + std::strerror(errno));
  }
  syncDirectory(path.parent_path());  // the new file's entry
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd_);
    throw util::InputError(path.string() + ": another needlebench process is writing it");
  }
}

TrialLog::~TrialLog() {
  if (fd_ >= 0) ::close(fd_);  // closing releases the lock
}

void TrialLog::append(const std::string& line) {
  if (!writeAll(fd_, line + "\n")) {
    throw std::runtime_error(path_.string() + ": write failed: " + std::strerror(errno));
  }
  // A finished trial is on disk before the next one starts (a trial takes ~1 s; this ~ms).
  if (::fdatasync(fd_) != 0) {
    throw std::runtime_error(path_.string() + ": fdatasync failed: " + std::strerror(errno));
  }
}

bool byConditionTrial(const TrialRecord& a, const TrialRecord& b) {
  return a.condition != b.condition ? a.condition < b.condition : a.trial < b.trial;
}

std::string trialRecordJson(const TrialRecord& r, const std::string& experiment,
                            const std::string& label) {
  json j;
  j["experiment"] = experiment;
  j["condition"] = r.condition;
  j["label"] = label;
  j["trial"] = r.trial;
  j["seed"] = r.seed;
  j["outcome"] = std::string(1, outcomeCode(r.outcome));
  j["outcome_name"] = outcomeName(r.outcome);
  j["detail"] = r.detail;
  j["final_position_error"] = r.final_position_error;
  j["final_rotation_error"] = r.final_rotation_error;
  j["grasp_position_error"] = r.grasp_position_error;
  j["grasp_rotation_error"] = r.grasp_rotation_error;
  j["handoffs"] = r.handoffs;
  j["perturbations"] = r.perturbations;
  j["corrections"] = r.corrections;
  j["sim_time"] = r.sim_time;
  j["wall_time"] = r.wall_time;
  j["planning_time"] = r.planning_time;
  j["replanning_time"] = r.replanning_time;
  j["calibration_tip_error"] = r.calibration_tip_error;
  j["observations"] = r.observations;
  j["lost_observations"] = r.lost_observations;
  j["tracking_depth_error"] = r.tracking_depth_error;
  j["tracking_lateral_error"] = r.tracking_lateral_error;
  j["tracking_rotation_error"] = r.tracking_rotation_error;
  if (r.reobserving) {
    j["reobservations"] = r.reobservations;
    j["reobservation_time"] = r.reobservation_time;
    j["reobservations_declined"] = r.reobservations_declined;
  }
  if (r.tool_localizing) {
    j["tool_looks"] = r.tool_looks;
    j["tool_tip_error"] = r.tool_tip_error;
  }
  json releases = json::array();
  for (const ReleaseMotion& m : r.releases) {
    json release = {{"handoff", m.handoff},
                    {"arm", m.arm},
                    {"injected", m.injected},
                    {"released", m.released},
                    {"stopped", m.stopped},
                    {"angle", m.angle},
                    {"normal", m.normal},
                    {"radial", m.radial},
                    {"tangent", m.tangent},
                    {"displacement", m.displacement},
                    {"closure", axisMotionJson(m.closure)},
                    {"closure_world", axisMotionJson(m.closure_world)}};
    if (m.injected) {
      release["perturbation"] = {{"axis", m.axis},
                                 {"drawn", m.drawn},
                                 {"applied", m.applied},
                                 {"axis_tilt", m.axis_tilt},
                                 {"stopped_by", m.stopped_by}};
    }
    releases.push_back(std::move(release));
  }
  j["releases"] = releases;
  if (!r.error_kind.empty()) {
    // Only E records from a simulation error carry these: every other line is unchanged.
    j["error"] = {{"kind", r.error_kind}, {"dof", r.error_dof}, {"joint", r.error_joint}};
    json events = json::array();
    for (const TrialEvent& e : r.events) events.push_back({{"t", e.time}, {"text", e.text}});
    j["events"] = events;
  }
  // Replace invalid UTF-8 in the detail rather than failing the whole run.
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

TrialRecord parseTrialRecord(const std::string& line, std::string* experiment, std::string* label) {
  json j;
  try {
    j = json::parse(line);
  } catch (const json::parse_error& e) {
    throw std::runtime_error("malformed JSON at byte " + std::to_string(e.byte));
  }
  if (!j.is_object()) throw std::runtime_error("not a JSON object");
  TrialRecord r;
  const int max_int = std::numeric_limits<int>::max();
  r.condition = f::integer32(j, "", "condition", 0, max_int);
  r.trial = f::integer32(j, "", "trial", 0, max_int);
  r.seed = f::unsigned64(j, "", "seed");
  const std::string code = f::text(j, "", "outcome");
  const std::optional<Outcome> outcome = code.size() == 1 ? outcomeFromCode(code[0]) : std::nullopt;
  if (!outcome) throw std::runtime_error("key 'outcome': unknown outcome '" + code + "'");
  r.outcome = *outcome;
  r.detail = textOr(j, "", "detail");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  r.final_position_error = numberOr(j, "", "final_position_error", nan);
  r.final_rotation_error = numberOr(j, "", "final_rotation_error", nan);
  r.grasp_position_error = numberOr(j, "", "grasp_position_error", nan);
  r.grasp_rotation_error = numberOr(j, "", "grasp_rotation_error", nan);
  r.handoffs = intOr(j, "handoffs", 0);
  r.perturbations = intOr(j, "perturbations", 0);
  r.corrections = intOr(j, "corrections", 0);
  r.sim_time = numberOr(j, "", "sim_time", nan);
  r.wall_time = numberOr(j, "", "wall_time", nan);
  r.planning_time = numberOr(j, "", "planning_time", nan);
  r.replanning_time = numberOr(j, "", "replanning_time", nan);
  r.calibration_tip_error = numberOr(j, "", "calibration_tip_error", 0.0);
  r.observations = intOr(j, "observations", 0);
  r.lost_observations = intOr(j, "lost_observations", 0);
  r.tracking_depth_error = numberOr(j, "", "tracking_depth_error", 0.0);
  r.tracking_lateral_error = numberOr(j, "", "tracking_lateral_error", 0.0);
  r.tracking_rotation_error = numberOr(j, "", "tracking_rotation_error", 0.0);
  r.reobserving = j.contains("reobservations");
  if (r.reobserving) {
    r.reobservations = intOr(j, "reobservations", 0);
    r.reobservation_time = numberOr(j, "", "reobservation_time", 0.0);
    r.reobservations_declined = intOr(j, "reobservations_declined", 0);
  }
  r.tool_localizing = j.contains("tool_looks");
  if (r.tool_localizing) {
    r.tool_looks = intOr(j, "tool_looks", 0);
    r.tool_tip_error = numberOr(j, "", "tool_tip_error", 0.0);
  }
  if (j.contains("releases")) {
    const json& releases = f::array(j, "", "releases");
    for (std::size_t n = 0; n < releases.size(); ++n) {
      const json& m = releases[n];
      const std::string at = f::element("", "releases", n);
      ReleaseMotion motion;
      motion.handoff = f::integer32(m, at, "handoff", 0, max_int);
      motion.arm = f::integer32(m, at, "arm", 0, 1);
      motion.injected = f::boolean(m, at, "injected");
      motion.angle = f::number(m, at, "angle");
      motion.normal = f::number(m, at, "normal");
      motion.radial = f::number(m, at, "radial");
      motion.tangent = f::number(m, at, "tangent");
      motion.displacement = f::number(m, at, "displacement");
      // Records written before the closure's re-orientation was logged: releases only.
      motion.released = m.contains("released") ? f::boolean(m, at, "released") : true;
      motion.stopped = textOr(m, at, "stopped");
      if (m.contains("closure")) motion.closure = parseAxisMotion(m.at("closure"), at + "closure.");
      if (m.contains("closure_world")) {
        motion.closure_world = parseAxisMotion(m.at("closure_world"), at + "closure_world.");
      }
      if (m.contains("perturbation")) {
        const json& p = m.at("perturbation");
        const std::string pat = at + "perturbation.";
        motion.axis = f::text(p, pat, "axis");
        motion.drawn = f::number(p, pat, "drawn");
        motion.applied = f::number(p, pat, "applied");
        motion.axis_tilt = f::number(p, pat, "axis_tilt");
        motion.stopped_by = f::text(p, pat, "stopped_by");
      }
      r.releases.push_back(motion);
    }
  }
  if (j.contains("error")) {
    const json& e = j.at("error");
    r.error_kind = f::text(e, "error.", "kind");
    r.error_dof = f::integer32(e, "error.", "dof", -1, max_int);
    r.error_joint = f::text(e, "error.", "joint");
  }
  if (j.contains("events")) {
    const json& events = f::array(j, "", "events");
    for (std::size_t n = 0; n < events.size(); ++n) {
      const std::string at = f::element("", "events", n);
      r.events.push_back({f::number(events[n], at, "t"), f::text(events[n], at, "text")});
    }
  }
  if (experiment) *experiment = f::text(j, "", "experiment");
  if (label) *label = f::text(j, "", "label");
  return r;
}

std::vector<TrialRecord> readTrials(const std::filesystem::path& file,
                                    const description::ExperimentConfig& config, bool repair) {
  std::vector<TrialRecord> records;
  std::ifstream in(file, std::ios::binary);
  if (!in) return records;
  std::ostringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  in.close();

  // Split into lines; a last piece without '\n' is torn (the process died while writing it).
  std::vector<std::pair<std::size_t, std::size_t>> lines;  // [begin, end) without the newline
  std::size_t begin = 0;
  while (begin < text.size()) {
    const std::size_t end = text.find('\n', begin);
    if (end == std::string::npos) break;
    lines.emplace_back(begin, end);
    begin = end + 1;
  }
  std::size_t keep = begin;  // bytes of complete lines
  const std::string name = file.string();
  std::map<std::pair<int, int>, std::size_t> seen;  // (condition, trial) -> its line
  for (std::size_t n = 0; n < lines.size(); ++n) {
    const std::string line = text.substr(lines[n].first, lines[n].second - lines[n].first);
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::string where = name + ":" + std::to_string(n + 1);
    TrialRecord r;
    std::string experiment;
    std::string label;
    try {
      r = parseTrialRecord(line, &experiment, &label);
    } catch (const std::exception& e) {
      if (n + 1 == lines.size()) {  // a torn last line that happens to end in a newline
        keep = lines[n].first;
        break;
      }
      throw util::InputError(where + ": corrupt trial record (" + e.what() + ")");
    }
    if (experiment != config.name) {
      throw util::InputError(where + ": record of experiment '" + experiment + "', not '" +
                             config.name + "': use another --out");
    }
    if (r.condition < 0 || r.condition >= static_cast<int>(config.conditions.size()) ||
        r.trial < 0) {
      throw util::InputError(where + ": condition " + std::to_string(r.condition) + " trial " +
                             std::to_string(r.trial) + " is not in this experiment (" +
                             std::to_string(config.conditions.size()) +
                             " conditions): a different experiment file; use another --out");
    }
    const std::string& expected_label =
        config.conditions[static_cast<std::size_t>(r.condition)].label;
    if (label != expected_label) {
      throw util::InputError(where + ": condition " + std::to_string(r.condition) +
                             " was labelled '" + label + "', the experiment file says '" +
                             expected_label + "': a different experiment file; use another --out");
    }
    const std::uint64_t seed = seedOf(config, r.condition, r.trial);
    if (r.seed != seed) {
      throw util::InputError(where + ": trial " + std::to_string(r.trial) + " of condition " +
                             std::to_string(r.condition) + " ran with seed " +
                             std::to_string(r.seed) + " but master seed " +
                             std::to_string(config.master_seed) + " gives " + std::to_string(seed) +
                             ": a different experiment or --seed; use another --out");
    }
    // The runner writes each trial once: a second line is corruption, not to be dropped silently.
    const auto [first, fresh] = seen.emplace(std::make_pair(r.condition, r.trial), n + 1);
    if (!fresh) {
      throw util::InputError(where + ": duplicated trial record: condition " +
                             std::to_string(r.condition) + " trial " + std::to_string(r.trial) +
                             ", first on line " + std::to_string(first->second) +
                             " (keep one of the two lines)");
    }
    if (r.trial >= config.trials) continue;  // kept in the file, outside this run's trials
    records.push_back(std::move(r));
  }
  if (repair && keep < text.size()) std::filesystem::resize_file(file, keep);
  std::sort(records.begin(), records.end(), byConditionTrial);
  return records;
}

}  // namespace needlebench::runner
