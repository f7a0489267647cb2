#include "runner/merge.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "reports/summary_writer.hpp"
#include "run_fixture.hpp"
#include "runner/batch.hpp"
#include "runner/provenance.hpp"
#include "runner/shard.hpp"
#include "sim/fingerprint.hpp"
#include "util/build_info.hpp"
#include "util/error.hpp"

namespace needlebench::runner {
namespace {

namespace fs = std::filesystem;

// Lines that hold the run's timing (date, jobs, wall time) replaced by a marker.
std::string withoutTiming(const std::string& markdown) {
  std::istringstream in(markdown);
  std::string out;
  for (std::string line; std::getline(in, line);) {
    const bool timing = line.rfind("Run: ", 0) == 0 || line.rfind("Written ", 0) == 0;
    out += (timing ? std::string("(timing)") : line) + "\n";
  }
  return out;
}

std::vector<std::string> sortedLines(const fs::path& file) {
  std::vector<std::string> lines = linesOf(file);
  std::sort(lines.begin(), lines.end());
  return lines;
}

// Two experiments: the second's control is measured by the first, and it is a grid.
class MergeTest : public RunDirTest {
 protected:
  void SetUp() override {
    RunDirTest::SetUp();
    fs::create_directories(dir_);
    std::ofstream(dir_ / "control.yaml") << "name: control_exp\nmaster_seed: 42\ntrials: 7\n"
                                            "conditions: [{label: level 0}]\n";
    std::ofstream(dir_ / "main.yaml")
        << "name: main_exp\nmaster_seed: 42\ntrials: 7\n"
           "report: {control: {label: Control, successes: 2, trials: 10,\n"
           "                   experiment: control_exp, condition: 0}}\n"
           "grid: {perturbation.magnitude: [0.1, 0.2, 0.3]}\n";
    std::ofstream(dir_ / "list.yaml") << "include: [control.yaml, main.yaml]\n";
    experiments_ = description::loadExperimentList((dir_ / "list.yaml").string());
    metadata_.git_revision = "abc";
    metadata_.mujoco_version = "2.2.2";
    metadata_.date = "2020-01-01T00:00:00Z";
  }

  // Runs shard `index` of `count` into dir_/name.
  fs::path runShard(const std::string& name, int index, int count,
                    const std::function<void(BatchOptions&)>& change = {}) {
    BatchOptions o = options(name, 1);
    o.shard = ShardSpec{index, count};
    if (change) change(o);
    reports::runExperiments(experiments_, fakeFactory(), o, metadata_);
    return dir_ / name;
  }
  std::vector<fs::path> runShards(int count) {
    std::vector<fs::path> dirs;
    for (int k = 0; k < count; ++k) dirs.push_back(runShard("shard" + std::to_string(k), k, count));
    return dirs;
  }
  std::string refusal(const std::vector<fs::path>& dirs, const std::string& out = "merged") {
    return inputErrorOf([&] { reports::mergeShards(dir_ / out, dirs); });
  }

  std::vector<description::ExperimentConfig> experiments_;
  Metadata metadata_;
};

TEST_F(MergeTest, ShardsJoinIntoTheUnshardedRunsFiles) {
  reports::runExperiments(experiments_, fakeFactory(), options("whole", 2), metadata_);
  const reports::MergeResult merged = reports::mergeShards(dir_ / "merged", runShards(3));
  EXPECT_EQ(merged.shards, 3);
  EXPECT_EQ(merged.trials, 28);
  ASSERT_EQ(merged.summaries.size(), 2u);
  EXPECT_EQ(merged.summaries[1].control->source, "measured");
  EXPECT_EQ(merged.summaries[1].metadata.jobs, 3);  // the shards' sum
  EXPECT_EQ(merged.summaries[1].metadata.git_revision, "abc");

  const fs::path whole = dir_ / "whole";
  const fs::path out = dir_ / "merged";
  for (const char* name : {"control_exp", "main_exp"}) {
    SCOPED_TRACE(name);
    // The same lines; merged ones sorted by condition, then trial.
    EXPECT_EQ(sortedLines(whole / name / "trials.jsonl"), sortedLines(out / name / "trials.jsonl"));
    int last = -1;
    for (const std::string& line : linesOf(out / name / "trials.jsonl")) {
      const TrialRecord r = parseTrialRecord(line);
      EXPECT_GT(r.condition * 100 + r.trial, last);
      last = r.condition * 100 + r.trial;
    }
    EXPECT_EQ(textOf(whole / name / "summary.csv"), textOf(out / name / "summary.csv"));
    EXPECT_EQ(withoutTiming(textOf(whole / name / "summary.md")),
              withoutTiming(textOf(out / name / "summary.md")));
    nlohmann::json a = nlohmann::json::parse(textOf(whole / name / "summary.json"));
    nlohmann::json b = nlohmann::json::parse(textOf(out / name / "summary.json"));
    for (const char* timing : {"jobs", "wall_time", "date"}) {
      a["metadata"].erase(timing);
      b["metadata"].erase(timing);
    }
    EXPECT_EQ(a, b);
  }
  EXPECT_EQ(withoutTiming(textOf(whole / "README.md")), withoutTiming(textOf(out / "README.md")));
  EXPECT_TRUE(fs::exists(out / "merge.json"));
}

TEST_F(MergeTest, RefusesShardsOfDifferentRuns) {
  std::vector<fs::path> dirs = runShards(3);
  const fs::path seed = runShard("seed", 2, 3, [](BatchOptions& o) { o.seed_override = 7; });
  EXPECT_NE(refusal({dirs[0], dirs[1], seed})
                .find("shards of different runs: master seed of 'control_exp': 7 in " +
                      seed.string() + ", 42 in " + dirs[0].string() + " (a different --seed)"),
            std::string::npos);
  const fs::path trials = runShard("trials", 2, 3, [](BatchOptions& o) { o.trials_override = 8; });
  EXPECT_NE(refusal({dirs[0], dirs[1], trials}).find("(a different --trials)"), std::string::npos);
  const fs::path two = runShard("two", 1, 2);
  EXPECT_NE(refusal({dirs[0], two}).find("shard count: 2 in"), std::string::npos);
  std::ofstream(dir_ / "main.yaml", std::ios::app) << "title: edited\n";
  experiments_ = description::loadExperimentList((dir_ / "list.yaml").string());
  const fs::path file = runShard("file", 2, 3);
  EXPECT_NE(refusal({dirs[0], dirs[1], file})
                .find("experiment 'main_exp': the content of " + (dir_ / "main.yaml").string() +
                      " in " + file.string() + " differs"),
            std::string::npos);
  EXPECT_NE(refusal({dirs[0], dir_}).find("shard.json: missing: not a shard's directory"),
            std::string::npos);
  EXPECT_NE(refusal({}).find("no shard directories given"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir_ / "merged"));
}

// Shards run with --set merge with the same settings; merge refuses shards of other physics
// (each other's, or this binary's).
TEST_F(MergeTest, AppliesTheShardsSettingsAndRefusesOtherPhysics) {
  metadata_.settings = {"grasp.squeeze=8"};
  for (description::ExperimentConfig& e : experiments_)
    description::applySetting(e, "grasp.squeeze=8");
  const std::vector<fs::path> dirs = runShards(2);
  const reports::MergeResult merged = reports::mergeShards(dir_ / "merged", dirs);
  EXPECT_EQ(merged.summaries[0].conditions[0].config.grasp.squeeze, 8.0);
  EXPECT_EQ(merged.summaries[0].metadata.settings, metadata_.settings);
  EXPECT_EQ(merged.summaries[0].physics_fingerprint, experimentFingerprint(experiments_[0]));

  auto setPhysics = [](const fs::path& dir, const std::string& fingerprint) {
    const fs::path manifest = shardManifestPath(dir);
    nlohmann::json j = nlohmann::json::parse(textOf(manifest));
    for (auto& e : j["experiments"]) e["physics_fingerprint"] = fingerprint;
    std::ofstream(manifest) << j.dump(2);
  };
  setPhysics(dirs[1], "fedcba9876543210");
  EXPECT_NE(refusal(dirs, "m3")
                .find("shards of different runs: physics fingerprint of "
                      "'control_exp': "),
            std::string::npos);
  setPhysics(dirs[0], "fedcba9876543210");
  EXPECT_NE(refusal(dirs, "m3")
                .find("merge: physics fingerprint of 'control_exp': "
                      "fedcba9876543210 in the shards, " +
                      experimentFingerprint(experiments_[0]) +
                      " in this needlebench (different physics)"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(dir_ / "m3"));
}

// The physics code of every shard must be this binary's; another revision or uncommitted tree
// of the same code is merged, with a warning, and recorded.
TEST_F(MergeTest, RefusesOtherPhysicsCodeAndWarnsOfOtherRevisions) {
  metadata_.git_revision = util::buildInfo().revision;
  metadata_.source_state = util::buildInfo().source_state;
  std::vector<fs::path> dirs = runShards(3);
  metadata_.git_revision = "def";
  metadata_.source_state = "diff:0000111122223333";
  const fs::path other = runShard("other", 2, 3);
  const reports::MergeResult merged =
      reports::mergeShards(dir_ / "merged", {dirs[0], dirs[1], other});
  ASSERT_EQ(merged.warnings.size(), 1u);
  EXPECT_EQ(merged.warnings[0], "shard 2/3 (" + other.string() +
                                    ") was run by git def (diff:0000111122223333), this "
                                    "needlebench is git " +
                                    util::buildInfo().revision +
                                    (util::buildInfo().source_state == "clean"
                                         ? ""
                                         : " (" + util::buildInfo().source_state + ")") +
                                    "; the physics code " + sim::physicsCodeHash() +
                                    " is the same");
  EXPECT_EQ(merged.summaries[0].metadata.git_revision, util::buildInfo().revision + " + def");
  const nlohmann::json record = nlohmann::json::parse(textOf(dir_ / "merged" / "merge.json"));
  EXPECT_EQ(record["physics_code"], sim::physicsCodeHash());
  EXPECT_EQ(record["shard_revisions"][2]["git_revision"], "def");
  EXPECT_EQ(record["shard_revisions"][2]["source_state"], "diff:0000111122223333");
  EXPECT_EQ(record["merged_by"]["git_revision"], util::buildInfo().revision);
  EXPECT_EQ(record["warnings"], merged.warnings);
  EXPECT_EQ(nlohmann::json::parse(textOf(dir_ / "merged" / "control_exp" /
                                         "summary.json"))["experiment"]["physics_code"],
            sim::physicsCodeHash());

  // Another physics code: refused, naming the shard and both hashes, whatever its revision.
  auto setCode = [](const fs::path& dir, const std::optional<std::string>& code) {
    nlohmann::json j = nlohmann::json::parse(textOf(shardManifestPath(dir)));
    if (code) {
      j["physics_code"] = *code;
    } else {
      j.erase("physics_code");
    }
    std::ofstream(shardManifestPath(dir)) << j.dump(2);
  };
  setCode(dirs[1], "fedcba9876543210");
  EXPECT_EQ(refusal(dirs, "m2"), "merge: " + dirs[1].string() +
                                     ": physics code fedcba9876543210 in the shard, " +
                                     sim::physicsCodeHash() +
                                     " in this needlebench (the physics code changed): merge "
                                     "with the needlebench that ran it");
  setCode(dirs[1], std::nullopt);  // a shard.json older than the code hash
  EXPECT_NE(refusal(dirs, "m2").find("physics code unrecorded (an older needlebench) in the shard"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(dir_ / "m2"));
}

// A trial twice in one shard's trials.jsonl is corruption: refused, not dropped.
TEST_F(MergeTest, RefusesATrialTwiceInOneShard) {
  const std::vector<fs::path> dirs = runShards(2);
  const fs::path log = dirs[1] / "main_exp" / "trials.jsonl";
  const std::vector<std::string> lines = linesOf(log);
  std::ofstream(log, std::ios::app) << lines[1] << "\n";
  const TrialRecord twice = parseTrialRecord(lines[1]);
  EXPECT_EQ(refusal(dirs), log.string() + ":" + std::to_string(lines.size() + 1) +
                               ": duplicated trial record: condition " +
                               std::to_string(twice.condition) + " trial " +
                               std::to_string(twice.trial) +
                               ", first on line 2 (keep one of the two lines)");
  EXPECT_FALSE(fs::exists(dir_ / "merged"));
}

TEST_F(MergeTest, RefusesMissingDuplicatedAndMisplacedTrials) {
  const std::vector<fs::path> dirs = runShards(3);
  // A shard not given: its trials are missing, listed compactly.
  const std::string absent = refusal({dirs[0], dirs[1]});
  EXPECT_NE(absent.find("merge: missing 3 of 7 trials of experiment 'control_exp' (shards 2/3 "
                        "not given): condition 0 trials 2, 4, 6"),
            std::string::npos)
      << absent;
  // A shard given twice; a trial in two shards.
  EXPECT_NE(refusal({dirs[0], dirs[1], dirs[1]})
                .find("merge: duplicated trials: shard 1/3 is given twice (" + dirs[1].string()),
            std::string::npos);
  const fs::path log0 = dirs[0] / "main_exp" / "trials.jsonl";
  const fs::path log1 = dirs[1] / "main_exp" / "trials.jsonl";
  const std::vector<std::string> lines0 = linesOf(log0);
  const std::string original1 = textOf(log1);
  std::ofstream(log1, std::ios::app) << lines0[0] << "\n";
  const TrialRecord moved = parseTrialRecord(lines0[0]);
  const std::string twice = refusal(dirs);
  EXPECT_NE(twice.find("merge: 1 duplicated trials of experiment 'main_exp': condition " +
                       std::to_string(moved.condition) + " trial " + std::to_string(moved.trial) +
                       " in " + dirs[0].string() + " and " + dirs[1].string()),
            std::string::npos)
      << twice;
  // The same trial only in the wrong shard.
  {
    std::ofstream out(log0, std::ios::trunc);
    for (std::size_t i = 1; i < lines0.size(); ++i) out << lines0[i] << "\n";
  }
  // (its line named: the appended one, after shard 1's own)
  EXPECT_NE(refusal(dirs).find(log1.string() + ":" + std::to_string(linesOf(log1).size()) +
                               ": trial " + std::to_string(moved.trial) + " of condition " +
                               std::to_string(moved.condition) + " belongs to shard 0/3, not 1/3"),
            std::string::npos);
  // Only missing now: an unfinished shard.
  std::ofstream(log1, std::ios::trunc) << original1;
  EXPECT_NE(
      refusal(dirs).find("merge: missing 1 of 21 trials of experiment 'main_exp' (shards "
                         "0/3 unfinished: run them again with --resume): condition " +
                         std::to_string(moved.condition) + " trial " + std::to_string(moved.trial)),
      std::string::npos);
  EXPECT_FALSE(fs::exists(dir_ / "merged"));
}

TEST_F(MergeTest, MissingTrialsAreListedAsRanges) {
  const fs::path one = runShard("one", 0, 1);  // jobs 1: the log is in (condition, trial) order
  const fs::path log = one / "control_exp" / "trials.jsonl";
  const std::vector<std::string> lines = linesOf(log);
  {
    std::ofstream out(log, std::ios::trunc);
    for (std::size_t i = 0; i < lines.size(); ++i) {
      if (i < 2 || i > 4) out << lines[i] << "\n";
    }
  }
  EXPECT_NE(refusal({one}).find("(shards 0/1 unfinished: run them again with --resume): "
                                "condition 0 trials 2-4"),
            std::string::npos);
}

TEST_F(MergeTest, NeverLeavesAPartialOrForeignOut) {
  const std::vector<fs::path> dirs = runShards(3);
  // Not an earlier merge: left alone.
  fs::create_directories(dir_ / "foreign");
  std::ofstream(dir_ / "foreign" / "notes.txt") << "mine\n";
  EXPECT_NE(refusal(dirs, "foreign").find("exists and was not written by needlebench merge"),
            std::string::npos);
  EXPECT_EQ(textOf(dir_ / "foreign" / "notes.txt"), "mine\n");
  // An OUT holding a shard would be replaced with it.
  EXPECT_NE(refusal(dirs, "").find("holds the shard directory"), std::string::npos);

  // A refused merge leaves the earlier result as it was; a new one replaces it whole.
  reports::mergeShards(dir_ / "merged", dirs);
  const std::string readme = textOf(dir_ / "merged" / "README.md");
  refusal({dirs[0], dirs[1]});
  EXPECT_EQ(textOf(dir_ / "merged" / "README.md"), readme);
  std::ofstream(dir_ / "merged" / "stale.txt") << "from before\n";
  reports::mergeShards(dir_ / "merged/", dirs);
  EXPECT_FALSE(fs::exists(dir_ / "merged" / "stale.txt"));
  EXPECT_TRUE(fs::exists(dir_ / "merged" / "main_exp" / "summary.json"));
  // An empty OUT is fine too.
  fs::create_directories(dir_ / "empty");
  reports::mergeShards(dir_ / "empty", dirs);
  EXPECT_TRUE(fs::exists(dir_ / "empty" / "README.md"));
  for (const auto& entry : fs::directory_iterator(dir_)) {
    const std::string name = entry.path().filename().string();
    EXPECT_EQ(name.find(".merging."), std::string::npos) << name;
    EXPECT_EQ(name.find(".old."), std::string::npos) << name;
  }
}

}  // namespace
}  // namespace needlebench::runner
