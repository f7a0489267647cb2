#include "runner/shard.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <numeric>

#include "runner/atomic_file.hpp"
#include "runner/json_fields.hpp"
#include "sim/fingerprint.hpp"
#include "util/error.hpp"

namespace needlebench::runner {

namespace {

using json = nlohmann::ordered_json;

constexpr const char* kShardFormat = "needlebench-shard-2";
constexpr const char* kRunFormat = "needlebench-run-1";

// A whole decimal number without sign or spaces, as from_chars reads it.
std::optional<long long> wholeNumber(const std::string& text) {
  long long value = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (text.empty() || ec != std::errc() || ptr != end || text[0] == '-') return std::nullopt;
  return value;
}

std::string quoted(const std::string& s) { return "'" + s + "'"; }

std::string names(const ShardManifest& m) {
  std::string out;
  for (const ShardExperiment& e : m.experiments) out += (out.empty() ? "" : ", ") + e.name;
  return "[" + out + "]";
}

std::string list(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& item : items) out += (out.empty() ? "" : " ") + quoted(item);
  return "[" + out + "]";
}

}  // namespace

ShardSpec parseShardSpec(const std::string& text) {
  const std::size_t slash = text.find('/');
  const std::string what = "--shard '" + text + "': ";
  if (slash == std::string::npos) throw util::InputError(what + "expected K/N, e.g. 0/4");
  const std::optional<long long> k = wholeNumber(text.substr(0, slash));
  const std::optional<long long> n = wholeNumber(text.substr(slash + 1));
  if (!k || !n) throw util::InputError(what + "expected K/N with whole numbers, e.g. 0/4");
  if (*n < 1 || *n > kMaxShards) {
    throw util::InputError(what + "N must be in [1, " + std::to_string(kMaxShards) + "]");
  }
  if (*k >= *n)
    throw util::InputError(what + "K must be in [0, N-1] = [0, " + std::to_string(*n - 1) + "]");
  return ShardSpec{static_cast<int>(*k), static_cast<int>(*n)};
}

std::string shardText(const ShardSpec& shard) {
  return std::to_string(shard.index) + "/" + std::to_string(shard.count);
}

int shardOfTrial(int condition, int trial, int conditions, int shards) {
  const long long c = conditions;
  const long long n = shards;
  const long long g = std::gcd(c, n);
  const long long i = trial;
  return static_cast<int>((i * c + condition + i * g / n) % n);
}

ShardManifest makeShardManifest(const ShardSpec& shard,
                                const std::vector<description::ExperimentConfig>& experiments,
                                const Metadata& metadata, int jobs,
                                const execution::ExecutorRegistry& registry) {
  ShardManifest m;
  m.shard = shard;
  m.git_revision = metadata.git_revision;
  m.source_state = metadata.source_state;
  m.physics_code = sim::physicsCodeHash();
  m.mujoco_version = metadata.mujoco_version;
  m.ompl_version = metadata.ompl_version;
  m.compiler = metadata.compiler;
  m.jobs = jobs;
  for (const description::ExperimentConfig& config : experiments) {
    ShardExperiment e;
    e.name = config.name;
    e.source = config.source;
    e.source_text = config.source_text;
    e.settings = metadata.settings;
    e.master_seed = config.master_seed;
    e.trials = config.trials;
    e.conditions = static_cast<int>(config.conditions.size());
    e.physics_fingerprint = experimentFingerprint(config);
    e.executor_files = executorFiles(config, registry);
    m.experiments.push_back(std::move(e));
  }
  return m;
}

std::filesystem::path shardManifestPath(const std::filesystem::path& run_dir) {
  return run_dir / "shard.json";
}

namespace {

json manifestJson(const ShardManifest& m, bool sharded) {
  json j;
  j["format"] = sharded ? kShardFormat : kRunFormat;
  if (sharded) j["shard"] = {{"index", m.shard.index}, {"count", m.shard.count}};
  j["git_revision"] = m.git_revision;
  j["source_state"] = m.source_state;
  j["physics_code"] = m.physics_code;
  j["mujoco_version"] = m.mujoco_version;
  j["ompl_version"] = m.ompl_version;
  j["compiler"] = m.compiler;
  j["jobs"] = m.jobs;
  json experiments = json::array();
  for (const ShardExperiment& e : m.experiments) {
    json files = json::array();
    for (const FileHash& f : e.executor_files)
      files.push_back({{"path", f.path}, {"hash", f.hash}});
    experiments.push_back({{"name", e.name},
                           {"source", e.source},
                           {"source_text", e.source_text},
                           {"settings", e.settings},
                           {"master_seed", e.master_seed},
                           {"trials", e.trials},
                           {"conditions", e.conditions},
                           {"physics_fingerprint", e.physics_fingerprint},
                           {"executor_files", std::move(files)},
                           {"wall_time", e.wall_time}});
  }
  j["experiments"] = std::move(experiments);
  return j;
}

std::optional<ShardManifest> readManifest(const std::filesystem::path& path, bool sharded) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return std::nullopt;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw util::InputError(path.string() + ": not a " + (sharded ? "shard" : "run") +
                           " manifest (not a regular file)");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw util::InputError(path.string() + ": cannot open");
  const char* format = sharded ? kShardFormat : kRunFormat;
  namespace f = json_fields;
  const std::string where = path.string() + ": ";
  json j;
  try {
    j = json::parse(in);
  } catch (const json::parse_error& e) {
    // e.byte is the offset where parsing stopped: name its line.
    in.clear();
    in.seekg(0);
    std::size_t line = 1;
    char c = 0;
    for (std::size_t n = 1; n < e.byte && in.get(c); ++n) line += c == '\n' ? 1 : 0;
    throw util::InputError(path.string() + ":" + std::to_string(line) + ": not a " +
                           (sharded ? "shard" : "run") + " manifest (malformed JSON)");
  }
  try {
    const std::string found = f::text(j, "", "format");
    if (found != format) {
      throw util::InputError(where + "key 'format': '" + found + "', expected '" + format +
                             "' (written by another needlebench: choose another --out)");
    }
    ShardManifest m;
    if (sharded) {
      const json& shard = f::at(j, "", "shard");
      m.shard.count = f::integer32(shard, "shard.", "count", 1, kMaxShards);
      m.shard.index = f::integer32(shard, "shard.", "index", 0, m.shard.count - 1);
    }
    m.git_revision = f::text(j, "", "git_revision");
    m.source_state = f::text(j, "", "source_state");
    // Absent in manifests written before it was recorded: empty, so that it differs from any.
    if (j.contains("physics_code")) m.physics_code = f::text(j, "", "physics_code");
    m.mujoco_version = f::text(j, "", "mujoco_version");
    m.ompl_version = f::text(j, "", "ompl_version");
    m.compiler = f::text(j, "", "compiler");
    m.jobs = f::integer32(j, "", "jobs", 0, std::numeric_limits<int>::max());
    const json& experiments = f::array(j, "", "experiments");
    if (experiments.empty()) {
      throw JsonFieldError("key 'experiments': expected at least one experiment, got none");
    }
    for (std::size_t i = 0; i < experiments.size(); ++i) {
      const json& e = experiments[i];
      const std::string at = f::element("", "experiments", i);
      ShardExperiment x;
      x.name = f::text(e, at, "name");
      x.source = f::text(e, at, "source");
      x.source_text = f::text(e, at, "source_text");
      x.settings = f::texts(e, at, "settings");
      x.master_seed = f::unsigned64(e, at, "master_seed");
      x.trials = f::integer32(e, at, "trials", 1, description::kMaxTrials);
      x.conditions = f::integer32(e, at, "conditions", 1, std::numeric_limits<int>::max());
      x.physics_fingerprint = f::text(e, at, "physics_fingerprint");
      const json& files = f::array(e, at, "executor_files");
      for (std::size_t k = 0; k < files.size(); ++k) {
        const std::string file_at = f::element(at, "executor_files", k);
        x.executor_files.push_back(
            {f::text(files[k], file_at, "path"), f::text(files[k], file_at, "hash")});
      }
      x.wall_time = f::number(e, at, "wall_time");
      if (!(x.wall_time >= 0) || !std::isfinite(x.wall_time)) {
        throw JsonFieldError("key '" + at + "wall_time': expected a number >= 0, got " +
                             f::typeOf(e.at("wall_time")));
      }
      m.experiments.push_back(std::move(x));
    }
    return m;
  } catch (const JsonFieldError& e) {
    throw util::InputError(where + e.what() + " (not a " + (sharded ? "shard" : "run") +
                           " manifest)");
  }
}

}  // namespace

void writeShardManifest(const std::filesystem::path& run_dir, const ShardManifest& m) {
  std::filesystem::create_directories(run_dir);
  writeFileAtomic(shardManifestPath(run_dir),
                  manifestJson(m, true).dump(2, ' ', false, json::error_handler_t::replace) + "\n");
}

std::optional<ShardManifest> readShardManifest(const std::filesystem::path& run_dir) {
  return readManifest(shardManifestPath(run_dir), true);
}

std::filesystem::path runManifestPath(const std::filesystem::path& experiment_dir) {
  return experiment_dir / "manifest.json";
}

void writeRunManifest(const std::filesystem::path& experiment_dir, const ShardManifest& m) {
  std::filesystem::create_directories(experiment_dir);
  writeFileAtomic(
      runManifestPath(experiment_dir),
      manifestJson(m, false).dump(2, ' ', false, json::error_handler_t::replace) + "\n");
}

std::optional<ShardManifest> readRunManifest(const std::filesystem::path& experiment_dir) {
  return readManifest(runManifestPath(experiment_dir), false);
}

std::string manifestDifference(const ShardManifest& a, const std::string& a_name,
                               const ShardManifest& b, const std::string& b_name,
                               bool compare_trials, bool compare_revision) {
  // "<what>: <x> in A, <y> in B (<why>)"
  auto differs = [&](const std::string& what, const std::string& x, const std::string& y,
                     const std::string& why) {
    return what + ": " + x + " in " + a_name + ", " + y + " in " + b_name + " (" + why + ")";
  };
  if (a.shard.count != b.shard.count) {
    return differs("shard count", std::to_string(a.shard.count), std::to_string(b.shard.count),
                   "split differently");
  }
  if (a.experiments.size() != b.experiments.size()) {
    return differs("experiments", names(a), names(b), "a different experiment file");
  }
  for (std::size_t i = 0; i < a.experiments.size(); ++i) {
    const ShardExperiment& x = a.experiments[i];
    const ShardExperiment& y = b.experiments[i];
    if (x.name != y.name) return differs("experiments", names(a), names(b), "a different file");
    const std::string of = " of " + quoted(x.name);
    if (x.source_text != y.source_text) {
      return "experiment " + quoted(x.name) + ": the content of " + x.source + " in " + a_name +
             " differs from that of " + y.source + " in " + b_name +
             " (a different experiment file)";
    }
    if (x.source != y.source) {
      return differs("path" + of, quoted(x.source), quoted(y.source),
                     "the summaries name the file as given");
    }
    if (x.settings != y.settings) {
      return differs("--set" + of, list(x.settings), list(y.settings), "different settings");
    }
    if (x.master_seed != y.master_seed) {
      return differs("master seed" + of, std::to_string(x.master_seed),
                     std::to_string(y.master_seed), "a different --seed");
    }
    if (compare_trials && x.trials != y.trials) {
      return differs("trials per condition" + of, std::to_string(x.trials),
                     std::to_string(y.trials), "a different --trials");
    }
    if (x.physics_fingerprint != y.physics_fingerprint) {
      return differs("physics fingerprint" + of, x.physics_fingerprint, y.physics_fingerprint,
                     "different physics");
    }
    if (x.executor_files.size() != y.executor_files.size()) {
      return differs("executor files" + of, std::to_string(x.executor_files.size()),
                     std::to_string(y.executor_files.size()), "a different executor");
    }
    for (std::size_t f = 0; f < x.executor_files.size(); ++f) {
      const FileHash& p = x.executor_files[f];
      const FileHash& q = y.executor_files[f];
      if (p.hash != q.hash) {
        return differs("executor file " + quoted(p.path) + of, p.hash, q.hash, "the file changed");
      }
    }
  }
  if (a.physics_code != b.physics_code) {
    auto code = [](const std::string& c) { return c.empty() ? std::string("unrecorded") : c; };
    return differs("physics code", code(a.physics_code), code(b.physics_code),
                   "different physics code");
  }
  if (compare_revision && a.git_revision != b.git_revision) {
    return differs("git revision", a.git_revision, b.git_revision, "a different code revision");
  }
  if (compare_revision && a.source_state != b.source_state) {
    return differs("source state", a.source_state, b.source_state, "a different uncommitted tree");
  }
  if (a.mujoco_version != b.mujoco_version || a.ompl_version != b.ompl_version ||
      a.compiler != b.compiler) {
    return differs(
        "MuJoCo, OMPL and compiler", a.mujoco_version + ", " + a.ompl_version + ", " + a.compiler,
        b.mujoco_version + ", " + b.ompl_version + ", " + b.compiler, "a different build");
  }
  return "";
}

}  // namespace needlebench::runner
