#include "experiment/shard.hpp"

#include <charconv>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numeric>

#include "util/error.hpp"

namespace needlebench::experiment {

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
                                const std::vector<ExperimentConfig>& experiments,
                                const Metadata& metadata, int jobs,
                                const execution::ExecutorRegistry& registry) {
  ShardManifest m;
  m.shard = shard;
  m.git_revision = metadata.git_revision;
  m.source_state = metadata.source_state;
  m.mujoco_version = metadata.mujoco_version;
  m.ompl_version = metadata.ompl_version;
  m.compiler = metadata.compiler;
  m.jobs = jobs;
  for (const ExperimentConfig& config : experiments) {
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
  std::ifstream in(path, std::ios::binary);
  if (!in) throw util::InputError(path.string() + ": cannot open");
  const char* format = sharded ? kShardFormat : kRunFormat;
  try {
    const json j = json::parse(in);
    if (j.at("format").get<std::string>() != format) {
      throw util::InputError(path.string() + ": format '" + j.at("format").get<std::string>() +
                             "', expected '" + format +
                             "' (written by another needlebench: choose another --out)");
    }
    ShardManifest m;
    if (sharded) {
      m.shard.index = j.at("shard").at("index").get<int>();
      m.shard.count = j.at("shard").at("count").get<int>();
      if (m.shard.count < 1 || m.shard.index < 0 || m.shard.index >= m.shard.count) {
        throw util::InputError(path.string() + ": shard " + shardText(m.shard) + " is not a shard");
      }
    }
    m.git_revision = j.at("git_revision").get<std::string>();
    m.source_state = j.at("source_state").get<std::string>();
    m.mujoco_version = j.at("mujoco_version").get<std::string>();
    m.ompl_version = j.at("ompl_version").get<std::string>();
    m.compiler = j.at("compiler").get<std::string>();
    m.jobs = j.at("jobs").get<int>();
    for (const json& e : j.at("experiments")) {
      ShardExperiment x;
      x.name = e.at("name").get<std::string>();
      x.source = e.at("source").get<std::string>();
      x.source_text = e.at("source_text").get<std::string>();
      x.settings = e.at("settings").get<std::vector<std::string>>();
      x.master_seed = e.at("master_seed").get<std::uint64_t>();
      x.trials = e.at("trials").get<int>();
      x.conditions = e.at("conditions").get<int>();
      x.physics_fingerprint = e.at("physics_fingerprint").get<std::string>();
      for (const json& f : e.at("executor_files")) {
        x.executor_files.push_back(
            {f.at("path").get<std::string>(), f.at("hash").get<std::string>()});
      }
      x.wall_time = e.at("wall_time").get<double>();
      m.experiments.push_back(std::move(x));
    }
    return m;
  } catch (const json::exception& e) {
    throw util::InputError(path.string() + ": not a " + (sharded ? "shard" : "run") +
                           " manifest (" + e.what() + ")");
  }
}

}  // namespace

void writeShardManifest(const std::filesystem::path& run_dir, const ShardManifest& m) {
  std::filesystem::create_directories(run_dir);
  writeFileAtomic(shardManifestPath(run_dir), manifestJson(m, true).dump(2) + "\n");
}

std::optional<ShardManifest> readShardManifest(const std::filesystem::path& run_dir) {
  return readManifest(shardManifestPath(run_dir), true);
}

std::filesystem::path runManifestPath(const std::filesystem::path& experiment_dir) {
  return experiment_dir / "manifest.json";
}

void writeRunManifest(const std::filesystem::path& experiment_dir, const ShardManifest& m) {
  std::filesystem::create_directories(experiment_dir);
  writeFileAtomic(runManifestPath(experiment_dir), manifestJson(m, false).dump(2) + "\n");
}

std::optional<ShardManifest> readRunManifest(const std::filesystem::path& experiment_dir) {
  return readManifest(runManifestPath(experiment_dir), false);
}

std::string manifestDifference(const ShardManifest& a, const std::string& a_name,
                               const ShardManifest& b, const std::string& b_name,
                               bool compare_trials) {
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
  if (a.git_revision != b.git_revision) {
    return differs("git revision", a.git_revision, b.git_revision, "a different code revision");
  }
  if (a.source_state != b.source_state) {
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

}  // namespace needlebench::experiment
