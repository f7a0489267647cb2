#include "runner/merge.hpp"

#include <fcntl.h>
#include <stdio.h>  // renameat2, RENAME_EXCHANGE
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <system_error>
#include <utility>

#include "execution/registry.hpp"
#include "runner/atomic_file.hpp"
#include "runner/batch.hpp"
#include "runner/provenance.hpp"
#include "runner/shard.hpp"
#include "sim/fingerprint.hpp"
#include "util/build_info.hpp"
#include "util/error.hpp"

namespace needlebench::runner {

namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

// How many trials a message lists before it says how many more there are.
constexpr std::size_t kListedTrials = 24;

struct Shard {
  fs::path dir;
  ShardManifest manifest;
};

// Absolute, without "..", links resolved and no trailing separator.
fs::path normalised(const fs::path& p) {
  fs::path n = fs::weakly_canonical(fs::absolute(p));
  return n.filename().empty() ? n.parent_path() : n;
}

// `outer` is `inner` or one of its ancestors (both normalised).
bool contains(const fs::path& outer, const fs::path& inner) {
  auto i = inner.begin();
  for (auto o = outer.begin(); o != outer.end(); ++o, ++i) {
    if (i == inner.end() || *i != *o) return false;
  }
  return true;
}

// "condition 0 trials 1, 5-7; condition 2 trial 3", listing at most kListedTrials trials.
std::string trialList(const std::vector<std::pair<int, int>>& sorted) {
  std::string out;
  std::size_t listed = 0;
  std::size_t i = 0;
  while (i < sorted.size() && listed < kListedTrials) {
    const int condition = sorted[i].first;
    std::string items;
    std::size_t count = 0;
    while (i < sorted.size() && sorted[i].first == condition && listed < kListedTrials) {
      std::size_t j = i;
      while (j + 1 < sorted.size() && sorted[j + 1].first == condition &&
             sorted[j + 1].second == sorted[j].second + 1) {
        ++j;
      }
      items += (items.empty() ? "" : ", ") + std::to_string(sorted[i].second);
      if (j > i) items += "-" + std::to_string(sorted[j].second);
      count += j - i + 1;
      listed += j - i + 1;
      i = j + 1;
    }
    out += (out.empty() ? "" : "; ") + std::string("condition ") + std::to_string(condition) +
           (count == 1 ? " trial " : " trials ") + items;
  }
  if (i < sorted.size()) out += "; and " + std::to_string(sorted.size() - i) + " more";
  return out;
}

// The line of trials.jsonl that holds trial `trial` of condition `condition` (0 if none does).
std::size_t lineOfTrial(const fs::path& log, int condition, int trial) {
  std::ifstream in(log, std::ios::binary);
  std::size_t n = 0;
  for (std::string line; std::getline(in, line);) {
    ++n;
    try {
      const TrialRecord r = parseTrialRecord(line);
      if (r.condition == condition && r.trial == trial) return n;
    } catch (const std::exception&) {
      // readTrials has accepted the file: only a torn last line can fail here
    }
  }
  return 0;
}

// Refuses an OUT that merging could damage: one holding a shard, or anything but an earlier
// merge's result.
void checkOut(const fs::path& out, const std::vector<Shard>& shards) {
  const fs::path target = normalised(out);
  for (const Shard& s : shards) {
    if (contains(target, normalised(s.dir))) {
      throw util::InputError(out.string() + ": holds the shard directory " + s.dir.string() +
                             ", which merging would replace: choose another OUT");
    }
  }
  checkOutputDirectory(target.parent_path(), "merge OUT " + out.string());
  std::error_code ec;
  if (!fs::exists(out, ec)) return;
  if (!fs::is_directory(out, ec)) {
    throw util::InputError(out.string() + ": exists and is not a directory: choose another OUT");
  }
  if (!fs::is_empty(out, ec) && !fs::exists(out / "merge.json", ec)) {
    throw util::InputError(out.string() +
                           ": exists and was not written by needlebench merge: choose another "
                           "OUT, or remove it");
  }
}

// A directory beside OUT that receives the whole result and is then renamed to OUT; removed
// unless committed, so that a failure never leaves a partial OUT.
class StagingDir {
 public:
  explicit StagingDir(const fs::path& out)
      : out_(normalised(out)),
        path_(out_.parent_path() /
              ("." + out_.filename().string() + ".merging." + std::to_string(::getpid()))) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~StagingDir() {
    std::error_code ec;
    if (!committed_) fs::remove_all(path_, ec);
  }
  StagingDir(const StagingDir&) = delete;
  StagingDir& operator=(const StagingDir&) = delete;

  const fs::path& path() const { return path_; }

  // An earlier OUT is swapped with the new one in one step where the filesystem can
  // (RENAME_EXCHANGE), else replaced by two renames; then removed.
  void commit() {
    std::error_code ec;
    if (!fs::exists(out_, ec) || fs::is_empty(out_, ec)) {
      fs::rename(path_, out_);  // rename(2) replaces an empty directory
    } else if (::renameat2(AT_FDCWD, path_.c_str(), AT_FDCWD, out_.c_str(), RENAME_EXCHANGE) == 0) {
      fs::remove_all(path_);
    } else {
      const fs::path old = out_.string() + ".old." + std::to_string(::getpid());
      fs::rename(out_, old);
      fs::rename(path_, out_);
      fs::remove_all(old);
    }
    committed_ = true;
  }

 private:
  fs::path out_;
  fs::path path_;
  bool committed_ = false;
};

std::vector<Shard> readShards(const std::vector<fs::path>& dirs) {
  if (dirs.empty()) throw util::InputError("merge: no shard directories given");
  std::vector<Shard> shards;
  for (const fs::path& dir : dirs) {
    std::optional<ShardManifest> manifest = readShardManifest(dir);
    if (!manifest) {
      throw util::InputError(shardManifestPath(dir).string() +
                             ": missing: not a shard's directory (needlebench run --shard K/N "
                             "--out DIR)");
    }
    // This binary writes the summaries: its physics code must be the one that ran the trials.
    if (manifest->physics_code != sim::physicsCodeHash()) {
      const std::string& code = manifest->physics_code;
      throw util::InputError("merge: " + dir.string() + ": physics code " +
                             (code.empty() ? "unrecorded (an older needlebench)" : code) +
                             " in the shard, " + sim::physicsCodeHash() +
                             " in this needlebench (the physics code changed): merge with the "
                             "needlebench that ran it");
    }
    shards.push_back(Shard{dir, std::move(*manifest)});
  }
  const Shard& first = shards.front();
  for (const Shard& s : shards) {
    // Another revision of the same physics code is allowed (revisionWarnings says so).
    const std::string difference =
        manifestDifference(s.manifest, s.dir.string(), first.manifest, first.dir.string(),
                           /*compare_trials=*/true, /*compare_revision=*/false);
    if (!difference.empty()) {
      throw util::InputError("merge: shards of different runs: " + difference);
    }
  }
  std::map<int, fs::path> by_index;
  for (const Shard& s : shards) {
    const auto [it, fresh] = by_index.emplace(s.manifest.shard.index, s.dir);
    if (!fresh) {
      throw util::InputError("merge: duplicated trials: shard " + shardText(s.manifest.shard) +
                             " is given twice (" + it->second.string() + ", " + s.dir.string() +
                             ")");
    }
  }
  return shards;
}

// "git REVISION" and " (STATE)" unless clean: how a revision is written in the warnings.
std::string revisionText(const std::string& revision, const std::string& state) {
  return "git " + revision + (state.empty() || state == "clean" ? "" : " (" + state + ")");
}

// One line for each shard run from another revision or source state than this binary's.
std::vector<std::string> revisionWarnings(const std::vector<Shard>& shards) {
  const util::BuildInfo& self = util::buildInfo();
  std::vector<std::string> warnings;
  for (const Shard& s : shards) {
    const ShardManifest& m = s.manifest;
    if (m.git_revision == self.revision && m.source_state == self.source_state) continue;
    warnings.push_back("shard " + shardText(m.shard) + " (" + s.dir.string() + ") was run by " +
                       revisionText(m.git_revision, m.source_state) + ", this needlebench is " +
                       revisionText(self.revision, self.source_state) + "; the physics code " +
                       m.physics_code + " is the same");
  }
  return warnings;
}

// The shards' revisions (or source states) in shard order, each once: "a + b" when they differ.
std::string joinedDistinct(const std::vector<Shard>& shards, std::string ShardManifest::*field) {
  std::vector<std::string> seen;
  std::string out;
  for (const Shard& s : shards) {
    const std::string& value = s.manifest.*field;
    if (std::find(seen.begin(), seen.end(), value) != seen.end()) continue;
    seen.push_back(value);
    out += (out.empty() ? "" : " + ") + value;
  }
  return out;
}

// The records of experiment `e` from every shard, checked to be one complete, disjoint split.
BatchResult gatherExperiment(std::size_t index, const std::vector<Shard>& shards,
                             const execution::ExecutorRegistry& registry) {
  const ShardExperiment& e = shards.front().manifest.experiments[index];
  BatchResult batch;
  try {
    batch.config = description::parseExperimentText(e.source, e.source_text, registry);
    for (const std::string& setting : e.settings)
      description::applySetting(batch.config, setting, registry);
    description::applyOverrides(batch.config, e.trials, e.master_seed);
  } catch (const util::InputError& error) {
    // The text, settings and overrides are the manifest's, whatever file the message names.
    throw util::InputError(shardManifestPath(shards.front().dir).string() + ": key 'experiments[" +
                           std::to_string(index) + "]' ('" + e.name + "'): " + error.what());
  }
  if (batch.config.name != e.name ||
      static_cast<int>(batch.config.conditions.size()) != e.conditions) {
    throw util::InputError(
        shardManifestPath(shards.front().dir).string() + ": key 'experiments[" +
        std::to_string(index) + "]': its source_text is experiment '" + batch.config.name +
        "' of " + std::to_string(batch.config.conditions.size()) +
        " conditions, the manifest says '" + e.name + "' of " + std::to_string(e.conditions));
  }
  description::ExperimentConfig& config = batch.config;
  // The summaries are written by this binary: its physics must be the shards'.
  const std::string fingerprint = experimentFingerprint(config);
  if (fingerprint != e.physics_fingerprint) {
    throw util::InputError("merge: physics fingerprint of '" + e.name +
                           "': " + e.physics_fingerprint + " in the shards, " + fingerprint +
                           " in this needlebench (different physics): merge with the "
                           "needlebench that ran them");
  }
  const int conditions = static_cast<int>(config.conditions.size());
  const int count = shards.front().manifest.shard.count;

  std::map<std::pair<int, int>, const Shard*> owner;
  std::vector<std::string> duplicates;
  for (const Shard& s : shards) {
    const fs::path log = s.dir / e.name / "trials.jsonl";
    for (TrialRecord& r : readTrials(log, config)) {
      const auto [it, fresh] = owner.emplace(std::make_pair(r.condition, r.trial), &s);
      if (!fresh) {
        duplicates.push_back("condition " + std::to_string(r.condition) + " trial " +
                             std::to_string(r.trial) + " in " + it->second->dir.string() + " and " +
                             s.dir.string());
        continue;
      }
      const int expected = shardOfTrial(r.condition, r.trial, conditions, count);
      if (expected != s.manifest.shard.index) {
        throw util::InputError(
            log.string() + ":" + std::to_string(lineOfTrial(log, r.condition, r.trial)) +
            ": trial " + std::to_string(r.trial) + " of condition " + std::to_string(r.condition) +
            " belongs to shard " + std::to_string(expected) + "/" + std::to_string(count) +
            ", not " + shardText(s.manifest.shard));
      }
      batch.records.push_back(std::move(r));
    }
  }
  if (!duplicates.empty()) {
    std::string list;
    for (std::size_t i = 0; i < duplicates.size() && i < kListedTrials; ++i) {
      list += (i ? "; " : "") + duplicates[i];
    }
    if (duplicates.size() > kListedTrials) {
      list += "; and " + std::to_string(duplicates.size() - kListedTrials) + " more";
    }
    throw util::InputError("merge: " + std::to_string(duplicates.size()) +
                           " duplicated trials of experiment '" + e.name + "': " + list);
  }

  std::vector<std::pair<int, int>> missing;
  std::set<int> missing_shards;
  for (int k = 0; k < conditions; ++k) {
    for (int i = 0; i < config.trials; ++i) {
      if (owner.count({k, i})) continue;
      missing.emplace_back(k, i);
      missing_shards.insert(shardOfTrial(k, i, conditions, count));
    }
  }
  if (!missing.empty()) {
    std::set<int> given;
    for (const Shard& s : shards) given.insert(s.manifest.shard.index);
    std::string absent;
    std::string unfinished;
    for (int k : missing_shards) {
      std::string& list = given.count(k) ? unfinished : absent;
      list += (list.empty() ? "" : ", ") + std::to_string(k) + "/" + std::to_string(count);
    }
    std::string why;
    if (!absent.empty()) why += "shards " + absent + " not given";
    if (!unfinished.empty()) {
      why += (why.empty() ? "" : "; ") + std::string("shards ") + unfinished +
             " unfinished: run them again with --resume";
    }
    throw util::InputError("merge: missing " + std::to_string(missing.size()) + " of " +
                           std::to_string(conditions * config.trials) + " trials of experiment '" +
                           e.name + "' (" + why + "): " + trialList(missing));
  }

  std::sort(batch.records.begin(), batch.records.end(),
            [](const TrialRecord& a, const TrialRecord& b) {
              return std::make_pair(a.condition, a.trial) < std::make_pair(b.condition, b.trial);
            });
  for (const Shard& s : shards) {
    for (const ShardExperiment& x : s.manifest.experiments) {
      if (x.name == e.name) batch.wall_time = std::max(batch.wall_time, x.wall_time);
    }
  }
  batch.resumed = static_cast<int>(batch.records.size());
  return batch;
}

}  // namespace

MergeResult mergeShards(const fs::path& out, const std::vector<fs::path>& shard_dirs,
                        const execution::ExecutorRegistry& registry, RunReporter& reporter) {
  const std::vector<Shard> shards = readShards(shard_dirs);
  checkOut(out, shards);
  const ShardManifest& first = shards.front().manifest;
  std::vector<BatchResult> batches;
  for (std::size_t e = 0; e < first.experiments.size(); ++e) {
    batches.push_back(gatherExperiment(e, shards, registry));
  }

  // Everything is checked; from here on only writing can fail.
  StagingDir staging(out);
  Metadata metadata;
  // Shards of one physics code may come from several revisions: the summaries name them all.
  metadata.git_revision = joinedDistinct(shards, &ShardManifest::git_revision);
  metadata.source_state = joinedDistinct(shards, &ShardManifest::source_state);
  if (!first.experiments.empty()) metadata.settings = first.experiments.front().settings;
  metadata.mujoco_version = first.mujoco_version;
  metadata.ompl_version = first.ompl_version;
  metadata.compiler = first.compiler;
  metadata.jobs = 0;
  for (const Shard& s : shards) metadata.jobs += s.manifest.jobs;
  metadata.date = utcNow();
  MergeResult result;
  result.shards = first.shard.count;
  result.warnings = revisionWarnings(shards);
  for (BatchResult& batch : batches) {
    batch.dir = staging.path() / batch.config.name;
    fs::create_directories(batch.dir);
    std::string lines;
    for (const TrialRecord& r : batch.records) {
      const std::string& label =
          batch.config.conditions[static_cast<std::size_t>(r.condition)].label;
      lines += trialRecordJson(r, batch.config.name, label) + "\n";
    }
    writeFileAtomic(batch.dir / "trials.jsonl", lines);
    result.trials += static_cast<int>(batch.records.size());
    reporter.experimentDone(batch, metadata, staging.path());
  }
  reporter.runDone(staging.path());
  json record;
  record["format"] = "needlebench-merge-1";
  record["shards"] = first.shard.count;
  record["dirs"] = json::array();
  for (const Shard& s : shards) record["dirs"].push_back(s.dir.string());
  record["git_revision"] = metadata.git_revision;
  record["source_state"] = metadata.source_state;
  record["physics_code"] = first.physics_code;
  record["shard_revisions"] = json::array();
  for (const Shard& s : shards) {
    record["shard_revisions"].push_back({{"dir", s.dir.string()},
                                         {"shard", shardText(s.manifest.shard)},
                                         {"git_revision", s.manifest.git_revision},
                                         {"source_state", s.manifest.source_state}});
  }
  record["merged_by"] = {{"git_revision", util::buildInfo().revision},
                         {"source_state", util::buildInfo().source_state}};
  record["warnings"] = result.warnings;
  record["date"] = metadata.date;
  writeFileAtomic(staging.path() / "merge.json",
                  record.dump(2, ' ', false, json::error_handler_t::replace) + "\n");
  staging.commit();
  return result;
}

}  // namespace needlebench::runner
