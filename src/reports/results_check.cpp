#include "reports/results_check.hpp"

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "description/config.hpp"
#include "execution/registry.hpp"
#include "runner/provenance.hpp"
#include "sim/fingerprint.hpp"
#include "util/error.hpp"

namespace needlebench::reports {

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

std::string trim(const std::string& s) {
  const std::size_t b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

std::string readText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// The reason of the nearest README.md from `dir` up to, not including, `results_dir`.
std::optional<std::string> historicalReason(const fs::path& dir, const fs::path& results_dir) {
  const fs::path top = fs::weakly_canonical(results_dir);
  for (fs::path d = fs::weakly_canonical(dir); d != top && d.has_relative_path();
       d = d.parent_path()) {
    std::error_code ec;
    const fs::path readme = d / "README.md";
    if (!fs::exists(readme, ec)) continue;
    if (std::optional<std::string> reason = historicalRecordReason(readText(readme))) {
      return reason;
    }
  }
  return std::nullopt;
}

// Why the scene fingerprints of the summary are not this binary's; empty when they are.
std::string sceneStaleness(const json& summary, const fs::path& root,
                           const execution::ExecutorRegistry& registry) {
  const json& experiment = summary.value("experiment", json::object());
  const std::string recorded = experiment.value("physics_fingerprint", std::string());
  if (recorded.empty()) {
    return "no physics fingerprint (written before needlebench recorded them): re-run it";
  }
  const std::string source = experiment.value("source", std::string());
  if (source.empty()) return "names no experiment file";
  const fs::path file = fs::path(source).is_absolute() ? fs::path(source) : root / source;
  std::error_code ec;
  if (!fs::exists(file, ec)) return "its experiment file " + source + " is gone";
  description::ExperimentConfig config;
  try {
    config = description::loadExperiment(file.string(), registry);
    const json& metadata = summary.value("metadata", json::object());
    for (const std::string& setting : metadata.value("settings", std::vector<std::string>())) {
      description::applySetting(config, setting, registry);
    }
  } catch (const util::InputError& e) {
    return std::string("its experiment file no longer loads: ") + e.what();
  }
  const json& rows = summary.value("conditions", json::array());
  if (rows.size() != config.conditions.size()) {
    return source + " has " + std::to_string(config.conditions.size()) +
           " conditions, the result " + std::to_string(rows.size());
  }
  std::vector<std::string> fingerprints;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const description::ResolvedCondition& c = config.conditions[k];
    const std::string now = runner::conditionFingerprint(c);
    const std::string then = rows[k].value("physics_fingerprint", std::string());
    if (now != then) {
      return "condition " + std::to_string(k) + " (" + c.label + "): physics " +
             (then.empty() ? "unrecorded" : then) + ", this needlebench's " + now;
    }
    fingerprints.push_back(now);
  }
  const std::string now = runner::experimentFingerprint(fingerprints);
  if (now != recorded) return "physics " + recorded + ", this needlebench's " + now;
  return "";
}

// The state of a summary that is not a historical record: the scene first, then the code.
ResultStatus assess(const fs::path& summary_path, const fs::path& root,
                    const execution::ExecutorRegistry& registry) {
  ResultStatus s;
  s.dir = summary_path.parent_path();
  json summary;
  try {
    summary = json::parse(readText(summary_path));
  } catch (const json::exception& e) {
    s.detail = std::string("not a summary (") + e.what() + ")";
    return s;
  }
  s.detail = sceneStaleness(summary, root, registry);
  if (!s.detail.empty()) return s;
  const json& experiment = summary["experiment"];
  const std::string fingerprint = experiment["physics_fingerprint"];
  const json* code = experiment.contains("physics_code") ? &experiment["physics_code"] : nullptr;
  if (code == nullptr) {
    s.state = ResultStatus::State::kPredatesCode;
    s.detail = fingerprint + " (scene fingerprint matches; no physics code recorded)";
  } else if (!code->is_string() || *code != sim::physicsCodeHash()) {
    const std::string then = code->is_string() ? code->get<std::string>() : code->dump();
    s.detail = "the physics code changed: code " + then + ", this needlebench's " +
               sim::physicsCodeHash() + " (scene fingerprint " + fingerprint +
               " matches): re-run it";
  } else {
    s.state = ResultStatus::State::kFresh;
    s.detail = fingerprint + ", code " + sim::physicsCodeHash();
  }
  return s;
}

}  // namespace

std::optional<std::string> historicalRecordReason(const std::string& readme_text) {
  std::istringstream in(readme_text);
  const std::string marker = kHistoricalMarker;
  for (std::string line; std::getline(in, line);) {
    const std::size_t b = line.find_first_not_of(" \t>-*");
    if (b == std::string::npos || line.compare(b, marker.size(), marker) != 0) continue;
    const std::string reason = trim(line.substr(b + marker.size()));
    if (!reason.empty()) return reason;
  }
  return std::nullopt;
}

std::vector<ResultStatus> checkResults(const fs::path& results_dir, const fs::path& root,
                                       const execution::ExecutorRegistry& registry) {
  std::error_code ec;
  if (!fs::is_directory(results_dir, ec)) {
    throw util::InputError(results_dir.string() + ": not a directory");
  }
  std::vector<fs::path> summaries;
  for (const auto& entry : fs::recursive_directory_iterator(results_dir, ec)) {
    if (entry.is_regular_file() && entry.path().filename() == "summary.json") {
      summaries.push_back(entry.path());
    }
  }
  if (summaries.empty()) {
    throw util::InputError(results_dir.string() + ": holds no summary.json to check");
  }
  std::sort(summaries.begin(), summaries.end());
  std::vector<ResultStatus> statuses;
  for (const fs::path& summary : summaries) {
    if (std::optional<std::string> reason = historicalReason(summary.parent_path(), results_dir)) {
      statuses.push_back({summary.parent_path(), ResultStatus::State::kHistorical, *reason});
    } else {
      statuses.push_back(assess(summary, root, registry));
    }
  }
  return statuses;
}

}  // namespace needlebench::reports
