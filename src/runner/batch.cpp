#include "runner/batch.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <new>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <utility>

#include "execution/registry.hpp"
#include "runner/atomic_file.hpp"
#include "runner/json_fields.hpp"
#include "util/duration.hpp"
#include "util/error.hpp"
#include "util/seed.hpp"
#include "util/utf8.hpp"

namespace needlebench::runner {

TrialRunner::~TrialRunner() = default;

namespace {

using json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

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

// The append-only trial log: one O_APPEND descriptor under an exclusive advisory lock, so that a
// second needlebench process cannot interleave lines into the same file.
class TrialLog {
 public:
  explicit TrialLog(const std::filesystem::path& path) : path_(path) {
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
  ~TrialLog() {
    if (fd_ >= 0) ::close(fd_);  // closing releases the lock
  }
  TrialLog(const TrialLog&) = delete;
  TrialLog& operator=(const TrialLog&) = delete;

  void append(const std::string& line) {
    if (!writeAll(fd_, line + "\n")) {
      throw std::runtime_error(path_.string() + ": write failed: " + std::strerror(errno));
    }
    // A finished trial is on disk before the next one starts (a trial takes ~1 s; this ~ms).
    if (::fdatasync(fd_) != 0) {
      throw std::runtime_error(path_.string() + ": fdatasync failed: " + std::strerror(errno));
    }
  }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
};

std::string formatEta(double s) { return s < 0 ? "?" : util::formatDuration(s); }

bool byConditionTrial(const TrialRecord& a, const TrialRecord& b) {
  return a.condition != b.condition ? a.condition < b.condition : a.trial < b.trial;
}

}  // namespace

namespace {

// The options that do not depend on OUT: an output directory, --jobs and --condition.
void checkBatchOptions(const description::ExperimentConfig& config, const BatchOptions& options) {
  if (options.out_dir.empty()) throw util::InputError("no output directory given");
  if (options.jobs < 0) {
    throw util::InputError("--jobs: must be >= 0, got " + std::to_string(options.jobs));
  }
  for (int k : options.only_conditions) {
    if (k < 0 || k >= static_cast<int>(config.conditions.size())) {
      throw util::InputError("--condition " + std::to_string(k) + ": not in experiment '" +
                             config.name + "' (it has " + std::to_string(config.conditions.size()) +
                             ", numbered from 0)");
    }
  }
}

}  // namespace

std::uint64_t seedOf(const description::ExperimentConfig& config, int condition, int trial) {
  return util::trialSeed(config.master_seed, condition, trial);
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

TrialRecord runOneTrial(TrialRunner& runner, const description::ResolvedCondition& condition,
                        int trial_index, std::uint64_t seed, bool* runner_failed) {
  const Clock::time_point start = Clock::now();
  TrialRecord r;
  bool failed = true;
  try {
    r = runner.run(condition, trial_index, seed);
    failed = false;
  } catch (const std::bad_alloc& e) {
    r = TrialRecord{};
    r.outcome = Outcome::kSimulationError;
    r.detail = std::string("out of memory: ") + e.what();
    r.error_kind = "out of memory";
  } catch (const std::exception& e) {
    r = TrialRecord{};
    r.outcome = Outcome::kSimulationError;
    r.detail = std::string("exception: ") + e.what();
    r.error_kind = "exception";
  } catch (...) {
    r = TrialRecord{};
    r.outcome = Outcome::kSimulationError;
    r.detail = "exception: (not a std::exception)";
    r.error_kind = "exception";
  }
  if (runner_failed) *runner_failed = failed;
  r.condition = condition.index;
  r.trial = trial_index;
  r.seed = seed;
  if (r.wall_time <= 0) r.wall_time = seconds(Clock::now() - start);
  return r;
}

BatchResult runBatch(const description::ExperimentConfig& config_in,
                     const TrialRunnerFactory& factory, const BatchOptions& options,
                     std::atomic<bool>* stop) {
  const Clock::time_point start = Clock::now();
  BatchResult result;
  result.config = config_in;
  description::ExperimentConfig& config = result.config;
  description::applyOverrides(config, options.trials_override, options.seed_override);
  if (!factory) throw std::invalid_argument("runBatch: no trial runner factory");
  checkBatchOptions(config, options);
  std::vector<bool> selected(config.conditions.size(), options.only_conditions.empty());
  for (int k : options.only_conditions) selected[static_cast<std::size_t>(k)] = true;

  result.dir = std::filesystem::path(options.out_dir) / config.name;
  std::error_code ec;
  std::filesystem::create_directories(result.dir, ec);
  if (ec) {
    throw util::InputError(result.dir.string() + ": cannot create directory: " + ec.message());
  }
  const std::filesystem::path log_path = result.dir / "trials.jsonl";
  if (!options.resume && std::filesystem::exists(log_path) &&
      std::filesystem::file_size(log_path) > 0) {
    throw util::InputError(log_path.string() +
                           " already holds trials of an earlier run: pass --resume to continue "
                           "it, or choose another --out");
  }
  TrialLog log(log_path);  // locked from here on
  std::vector<TrialRecord> records = readTrials(log_path, config, /*repair=*/true);
  result.resumed = static_cast<int>(records.size());

  std::set<std::pair<int, int>> done;
  for (const TrialRecord& r : records) done.insert({r.condition, r.trial});
  std::vector<std::pair<int, int>> work;
  int selected_total = 0;
  int selected_done = 0;
  const int conditions = static_cast<int>(config.conditions.size());
  for (int k = 0; k < conditions; ++k) {
    if (!selected[static_cast<std::size_t>(k)]) continue;
    for (int i = 0; i < config.trials; ++i) {
      if (options.shard &&
          shardOfTrial(k, i, conditions, options.shard->count) != options.shard->index) {
        continue;
      }
      ++selected_total;
      if (done.count({k, i})) {
        ++selected_done;
      } else {
        work.emplace_back(k, i);
      }
    }
  }

  int jobs =
      options.jobs == 0 ? static_cast<int>(std::thread::hardware_concurrency()) : options.jobs;
  jobs = std::max(1, std::min(jobs, static_cast<int>(work.size())));
  const bool progress = !options.quiet && ::isatty(STDERR_FILENO) == 1;

  std::mutex mutex;  // guards log, records, counters, progress and first_error
  std::atomic<std::size_t> next{0};
  std::atomic<bool> abort{false};
  std::exception_ptr first_error;
  int ran = 0;
  Clock::time_point last_draw = start;
  auto stopRequested = [&] { return abort.load() || (stop != nullptr && stop->load()); };
  auto draw = [&](bool force) {
    const Clock::time_point now = Clock::now();
    if (!force && seconds(now - last_draw) < 0.2) return;
    last_draw = now;
    const double elapsed = seconds(now - start);
    const double rate = elapsed > 0 ? ran / elapsed : 0.0;
    const int finished = selected_done + ran;
    const double eta =
        rate > 0 ? (selected_total - finished) / rate : std::numeric_limits<double>::infinity();
    std::fprintf(stderr, "\r[%s] %d/%d trials  %.1f trials/s  ETA %s\033[K", config.name.c_str(),
                 finished, selected_total, rate, formatEta(eta).c_str());
    std::fflush(stderr);
  };

  auto worker = [&] {
    try {
      std::unique_ptr<TrialRunner> runner;
      while (!stopRequested()) {
        const std::size_t w = next.fetch_add(1);
        if (w >= work.size()) break;
        if (!runner) {
          runner = factory();
          if (!runner) throw std::runtime_error("the trial runner factory returned no runner");
        }
        const auto [k, i] = work[w];
        const description::ResolvedCondition& condition =
            config.conditions[static_cast<std::size_t>(k)];
        bool runner_failed = false;
        TrialRecord r = runOneTrial(*runner, condition, i, seedOf(config, k, i), &runner_failed);
        // A runner that threw may hold the failed trial's half-updated state: the worker's next
        // trial gets a new one, as a fresh worker would.
        if (runner_failed) runner.reset();
        const std::string line = trialRecordJson(r, config.name, condition.label);
        std::lock_guard<std::mutex> lock(mutex);
        log.append(line);
        records.push_back(std::move(r));
        ++ran;
        if (progress) draw(false);
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex);
      if (!first_error) first_error = std::current_exception();
      abort = true;
    }
  };

  if (progress && !work.empty()) draw(true);
  std::vector<std::thread> threads;
  if (!work.empty()) {
    for (int t = 1; t < jobs; ++t) threads.emplace_back(worker);
    worker();  // the calling thread is worker 0
  }
  for (std::thread& t : threads) t.join();
  if (progress && !work.empty()) {
    draw(true);
    std::fprintf(stderr, "\n");
  }
  if (first_error) std::rethrow_exception(first_error);

  std::sort(records.begin(), records.end(), byConditionTrial);
  result.records = std::move(records);
  result.ran = ran;
  result.pending = selected_total - selected_done - ran;
  result.stopped = result.pending > 0;
  result.wall_time = seconds(Clock::now() - start);
  return result;
}

reports::ExperimentSummary writeBatchSummaries(
    const BatchResult& batch, Metadata metadata, const std::filesystem::path& run_dir,
    const std::vector<reports::ExperimentSummary>& earlier) {
  metadata.master_seed = batch.config.master_seed;
  metadata.trials = batch.config.trials;
  metadata.wall_time = batch.wall_time;
  if (metadata.date.empty()) metadata.date = utcNow();
  reports::ExperimentSummary summary = reports::summarize(
      batch.config, batch.records, metadata, reports::makeControlLookup(run_dir, earlier));
  reports::writeSummaries(batch.dir, summary);
  return summary;
}

namespace {

int workerCount(const BatchOptions& options) {
  return options.jobs == 0 ? static_cast<int>(std::thread::hardware_concurrency()) : options.jobs;
}

bool holdsTrials(const std::filesystem::path& log) {
  std::error_code ec;
  return std::filesystem::exists(log, ec) && std::filesystem::file_size(log, ec) > 0;
}

const execution::ExecutorRegistry& registryOf(const BatchOptions& options) {
  return options.registry != nullptr ? *options.registry : execution::ExecutorRegistry::builtins();
}

// The experiment file's text and the --set settings are kept in the run's JSON manifests and
// summaries: they must be UTF-8 (refused naming the file, line and column of the first bad byte).
void checkUtf8(const description::ExperimentConfig& config, const Metadata& metadata) {
  auto hex = [](unsigned char c) {
    char buf[8];
    std::snprintf(buf, sizeof(buf), "0x%02X", c);
    return std::string(buf);
  };
  if (const std::optional<std::size_t> at = util::firstInvalidUtf8(config.source_text)) {
    throw util::InputError(config.source + ":" + util::lineColumnOf(config.source_text, *at) +
                           ": invalid UTF-8 byte " +
                           hex(static_cast<unsigned char>(config.source_text[*at])) +
                           " (an experiment file must be UTF-8: its text is kept in the run's "
                           "JSON manifest)");
  }
  for (const std::string& setting : metadata.settings) {
    if (const std::optional<std::size_t> at = util::firstInvalidUtf8(setting)) {
      throw util::InputError("--set '" + setting.substr(0, *at) + "...': invalid UTF-8 byte " +
                             hex(static_cast<unsigned char>(setting[*at])) + " at byte " +
                             std::to_string(*at + 1));
    }
  }
}

// The trials an experiment's directory already holds, read as the run will read them (--resume):
// a corrupt record or one of another experiment, label or seed is refused here.
void checkTrials(const std::filesystem::path& dir, const description::ExperimentConfig& config,
                 const BatchOptions& options) {
  const std::filesystem::path log = dir / "trials.jsonl";
  if (!holdsTrials(log)) return;
  if (!options.resume) {
    throw util::InputError(log.string() +
                           " already holds trials of an earlier run: pass --resume to "
                           "continue it, or choose another --out");
  }
  readTrials(log, config);
}

// Unsharded: checks each experiment's directory against the run about to start; returns the
// manifests to write (wall times carried over from the run being resumed). Writes nothing.
std::vector<ShardManifest> checkUnshardedRun(
    const std::filesystem::path& run_dir,
    const std::vector<description::ExperimentConfig>& effective, const BatchOptions& options,
    const Metadata& metadata) {
  std::vector<ShardManifest> manifests;
  for (const description::ExperimentConfig& config : effective) {
    const std::filesystem::path dir = run_dir / config.name;
    const std::filesystem::path log = dir / "trials.jsonl";
    ShardManifest manifest = makeShardManifest(ShardSpec{}, {config}, metadata,
                                               workerCount(options), registryOf(options));
    if (holdsTrials(log)) {
      if (!options.resume) checkTrials(dir, config, options);  // refuses without --resume
      const std::string path = runManifestPath(dir).string();
      const std::optional<ShardManifest> recorded = readRunManifest(dir);
      if (!recorded) {
        throw util::InputError(log.string() + ": trials without " + path +
                               " (an older needlebench's run): nothing to check them against; "
                               "choose another --out");
      }
      const std::string difference =
          manifestDifference(manifest, "this run", *recorded, path, /*compare_trials=*/false);
      if (!difference.empty()) {
        throw util::InputError(path + ": another run's trials: " + difference +
                               "; choose another --out");
      }
      manifest.experiments.front().wall_time = recorded->experiments.front().wall_time;
      checkTrials(dir, config, options);
    }
    manifests.push_back(std::move(manifest));
  }
  return manifests;
}

// Everything a run checks before its first trial, writing nothing: the options of every
// experiment, OUT against the run about to start (a shard's directory for an unsharded run or the
// reverse, another shard, another run's manifest, the trials a --resume reads), and returns the
// manifests the run writes: OUT/shard.json (sharded) or each experiment's manifest.json.
std::vector<ShardManifest> checkRun(const std::filesystem::path& run_dir,
                                    const std::vector<description::ExperimentConfig>& experiments,
                                    const BatchOptions& options, const Metadata& metadata) {
  if (options.out_dir.empty()) throw util::InputError("no output directory given");
  checkOutputDirectory(run_dir, "--out " + run_dir.string());
  std::vector<description::ExperimentConfig> effective = experiments;
  for (description::ExperimentConfig& config : effective) {
    description::applyOverrides(config, options.trials_override, options.seed_override);
    checkBatchOptions(config, options);
    checkUtf8(config, metadata);
  }
  const std::string path = shardManifestPath(run_dir).string();
  const std::optional<ShardManifest> recorded = readShardManifest(run_dir);
  if (!options.shard) {
    if (recorded) {
      throw util::InputError(path + ": this directory holds shard " + shardText(recorded->shard) +
                             ": pass --shard " + shardText(recorded->shard) +
                             " (and --resume to continue it), or choose another --out");
    }
    return checkUnshardedRun(run_dir, effective, options, metadata);
  }
  ShardManifest manifest = makeShardManifest(*options.shard, effective, metadata,
                                             workerCount(options), registryOf(options));
  // As with trials.jsonl, a directory without trials holds no earlier run.
  bool any_trials = false;
  std::string unsharded_log;
  for (const description::ExperimentConfig& config : effective) {
    const std::filesystem::path log = run_dir / config.name / "trials.jsonl";
    if (holdsTrials(log)) {
      any_trials = true;
      if (unsharded_log.empty()) unsharded_log = log.string();
    }
  }
  if (recorded && (options.resume || any_trials)) {
    if (!options.resume) {
      throw util::InputError(path + " already holds shard " + shardText(recorded->shard) +
                             " of an earlier run: pass --resume to continue it, or choose "
                             "another --out");
    }
    if (!(recorded->shard == manifest.shard)) {
      throw util::InputError(path + ": this directory holds shard " + shardText(recorded->shard) +
                             ", not " + shardText(manifest.shard) + ": choose another --out");
    }
    const std::string difference =
        manifestDifference(manifest, "this run", *recorded, path, /*compare_trials=*/false);
    if (!difference.empty()) {
      throw util::InputError(path + ": another run's shard: " + difference +
                             "; choose another --out");
    }
    for (std::size_t i = 0; i < manifest.experiments.size(); ++i) {
      manifest.experiments[i].wall_time = recorded->experiments[i].wall_time;
    }
    for (const description::ExperimentConfig& config : effective) {
      checkTrials(run_dir / config.name, config, options);
    }
  } else if (!recorded && any_trials) {
    throw util::InputError(unsharded_log +
                           " holds trials of an unsharded run: choose another "
                           "--out for shard " +
                           shardText(manifest.shard));
  }
  return {manifest};
}

// Checks (checkRun), then writes the manifests, before the first trial.
std::vector<ShardManifest> prepareRun(const std::filesystem::path& run_dir,
                                      const std::vector<description::ExperimentConfig>& experiments,
                                      const BatchOptions& options, const Metadata& metadata) {
  std::vector<ShardManifest> manifests = checkRun(run_dir, experiments, options, metadata);
  if (options.shard) {
    writeShardManifest(run_dir, manifests.front());
  } else {
    for (std::size_t e = 0; e < experiments.size(); ++e) {
      writeRunManifest(run_dir / experiments[e].name, manifests[e]);
    }
  }
  return manifests;
}

}  // namespace

RunResult runExperiments(const std::vector<description::ExperimentConfig>& experiments,
                         const TrialRunnerFactory& factory, const BatchOptions& options,
                         const Metadata& metadata, std::atomic<bool>* stop) {
  RunResult run;
  const std::filesystem::path out(options.out_dir);
  std::vector<ShardManifest> manifests = prepareRun(out, experiments, options, metadata);
  for (std::size_t e = 0; e < experiments.size(); ++e) {
    if (stop != nullptr && stop->load()) {
      run.stopped = true;
      break;
    }
    BatchResult batch = runBatch(experiments[e], factory, options, stop);
    if (options.shard) {
      manifests.front().experiments[e].wall_time += batch.wall_time;
      writeShardManifest(out, manifests.front());
    } else {
      manifests[e].experiments.front().wall_time += batch.wall_time;
      writeRunManifest(batch.dir, manifests[e]);
    }
    Metadata m = metadata;
    m.jobs = workerCount(options);
    reports::ExperimentSummary summary = writeBatchSummaries(batch, m, out, run.summaries);
    run.stopped = run.stopped || batch.stopped;
    run.summaries.push_back(std::move(summary));
    run.batches.push_back(std::move(batch));
    if (run.stopped) break;
  }
  reports::writeRunReadme(out, run.summaries);
  return run;
}

void checkOutputDirectory(const std::filesystem::path& dir, const std::string& what) {
  std::error_code ec;
  for (std::filesystem::path p = dir; !p.empty(); p = p.parent_path()) {
    const std::filesystem::file_status st = std::filesystem::status(p, ec);
    if (st.type() == std::filesystem::file_type::not_found) {
      if (p == p.parent_path()) break;
      continue;
    }
    if (st.type() != std::filesystem::file_type::directory) {
      throw util::InputError(what + ": " + p.string() + " exists and is not a directory");
    }
    if (::access(p.c_str(), W_OK | X_OK) != 0) {
      throw util::InputError(what + ": " + p.string() + " is not writable (" +
                             std::strerror(errno) + ")");
    }
    return;
  }
}

void validateRun(const std::vector<description::ExperimentConfig>& experiments,
                 const BatchOptions& options, const Metadata& metadata) {
  checkRun(std::filesystem::path(options.out_dir), experiments, options, metadata);
}

}  // namespace needlebench::runner
