#include "runner/shard.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <functional>
#include <nlohmann/json.hpp>

#include "execution/registry.hpp"
#include "reports/summary_writer.hpp"
#include "run_fixture.hpp"
#include "runner/batch.hpp"
#include "runner/provenance.hpp"
#include "sim/fingerprint.hpp"
#include "util/error.hpp"
#include "util/hash.hpp"
#include "util/seed.hpp"

namespace needlebench::runner {
namespace {

namespace fs = std::filesystem;

TEST(ShardSplit, EveryTrialInOneShardBalancedPerConditionAndOverall) {
  for (int conditions = 1; conditions <= 7; ++conditions) {
    for (int shards = 1; shards <= 9; ++shards) {
      for (int trials : {1, 5, 12, 23}) {
        std::vector<std::vector<int>> count(shards, std::vector<int>(conditions, 0));
        for (int k = 0; k < conditions; ++k) {
          for (int i = 0; i < trials; ++i) {
            const int s = shardOfTrial(k, i, conditions, shards);
            ASSERT_GE(s, 0);
            ASSERT_LT(s, shards);
            ++count[s][k];
          }
        }
        const std::string where = std::to_string(conditions) + " conditions, " +
                                  std::to_string(shards) + " shards, " + std::to_string(trials) +
                                  " trials";
        std::vector<int> totals(shards, 0);
        for (int k = 0; k < conditions; ++k) {
          int lo = trials;
          int hi = 0;
          for (int s = 0; s < shards; ++s) {
            lo = std::min(lo, count[s][k]);
            hi = std::max(hi, count[s][k]);
            totals[s] += count[s][k];
          }
          EXPECT_LE(hi - lo, 1) << "condition " << k << ", " << where;
        }
        const auto [lo, hi] = std::minmax_element(totals.begin(), totals.end());
        EXPECT_LE(*hi - *lo, 1) << where;
      }
    }
  }
}

// The split is part of the on-disk format (resumed shards rely on it), so it is pinned here.
TEST(ShardSplit, AssignmentIsFixed) {
  auto table = [](int conditions, int shards, int trials) {
    std::string out;
    for (int i = 0; i < trials; ++i) {
      if (i > 0) out += ' ';
      for (int k = 0; k < conditions; ++k) {
        out += std::to_string(shardOfTrial(k, i, conditions, shards));
      }
    }
    return out;
  };
  // Plain round robin over (trial, condition) would give "012 012 012 012" and "01 23 01 23":
  // each condition in one or two shards only.
  EXPECT_EQ(table(3, 3, 4), "012 120 201 012");
  EXPECT_EQ(table(2, 4, 6), "01 23 12 30 23 01");
  EXPECT_EQ(table(3, 4, 4), "012 301 230 123");
  EXPECT_EQ(table(1, 1, 3), "0 0 0");
}

TEST(ShardSpec, ParsesKOfNStrictly) {
  const ShardSpec a = parseShardSpec("0/1");
  EXPECT_EQ(a.index, 0);
  EXPECT_EQ(a.count, 1);
  const ShardSpec b = parseShardSpec("3/4");
  EXPECT_EQ(b.index, 3);
  EXPECT_EQ(b.count, 4);
  EXPECT_EQ(shardText(b), "3/4");
  for (const char* bad : {"4/4", "5/4", "-1/4", "1/0", "1/-2", "x", "", "1", "1/", "/4", "1/4/5",
                          " 1/4", "1/4 ", "+1/4", "1.0/4", "99999999999999999999/3", "0/100001"}) {
    const std::string message = inputErrorOf([&] { parseShardSpec(bad); });
    EXPECT_EQ(message.rfind("--shard '" + std::string(bad) + "': ", 0), 0u) << message;
  }
  EXPECT_NE(inputErrorOf([] { parseShardSpec("4/4"); }).find("K must be in [0, N-1] = [0, 3]"),
            std::string::npos);
}

using ShardedBatch = RunDirTest;

TEST_F(ShardedBatch, ShardsAreDisjointKeepTheirSeedsAndJoinToTheUnshardedRun) {
  const description::ExperimentConfig config = testConfig(10);
  const BatchResult whole = runBatch(config, fakeFactory(), options("whole", 2));
  std::vector<TrialRecord> joined;
  for (int k = 0; k < 4; ++k) {
    BatchOptions o = options("shard" + std::to_string(k), 2);
    o.shard = ShardSpec{k, 4};
    const BatchResult part = runBatch(config, fakeFactory(), o);
    EXPECT_EQ(part.ran, static_cast<int>(part.records.size()));
    EXPECT_GE(part.ran, 7);  // 30 trials over 4 shards
    EXPECT_LE(part.ran, 8);
    for (const TrialRecord& r : part.records) {
      EXPECT_EQ(shardOfTrial(r.condition, r.trial, 3, 4), k);
      EXPECT_EQ(r.seed, util::trialSeed(42, r.condition, r.trial));
    }
    joined.insert(joined.end(), part.records.begin(), part.records.end());
  }
  std::sort(joined.begin(), joined.end(), [](const TrialRecord& a, const TrialRecord& b) {
    return std::make_pair(a.condition, a.trial) < std::make_pair(b.condition, b.trial);
  });
  expectSameRecords(whole.records, joined);  // same size: disjoint; same trials: complete
}

class ShardRun : public RunDirTest {
 protected:
  void SetUp() override {
    RunDirTest::SetUp();
    fs::create_directories(dir_);
    std::ofstream(dir_ / "exp.yaml") << "name: exp\nmaster_seed: 42\ntrials: 6\n"
                                        "grid: {perturbation.magnitude: [0.1, 0.2, 0.3]}\n";
    experiments_ = description::loadExperimentList((dir_ / "exp.yaml").string());
    metadata_.git_revision = "abc";
    metadata_.date = "2020-01-01T00:00:00Z";
  }
  reports::RunResult run(const BatchOptions& o, std::atomic<bool>* stop = nullptr) {
    return reports::runExperiments(experiments_, fakeFactory(), o, metadata_, stop);
  }
  BatchOptions shard(const std::string& sub, int index, int count) const {
    BatchOptions o = options(sub, 2);
    o.shard = ShardSpec{index, count};
    return o;
  }

  std::vector<description::ExperimentConfig> experiments_;
  Metadata metadata_;
};

TEST_F(ShardRun, WritesAManifestThatReadsBack) {
  BatchOptions o = shard("s", 1, 3);
  o.seed_override = 7;
  const reports::RunResult r = run(o);
  EXPECT_FALSE(r.stopped);
  const std::optional<ShardManifest> m = readShardManifest(dir_ / "s");
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->shard.index, 1);
  EXPECT_EQ(m->shard.count, 3);
  EXPECT_EQ(m->git_revision, "abc");
  EXPECT_EQ(m->physics_code, sim::physicsCodeHash());
  EXPECT_EQ(m->jobs, 2);
  ASSERT_EQ(m->experiments.size(), 1u);
  EXPECT_EQ(m->experiments[0].name, "exp");
  EXPECT_EQ(m->experiments[0].source, (dir_ / "exp.yaml").string());
  EXPECT_EQ(m->experiments[0].source_text, experiments_[0].source_text);
  EXPECT_EQ(m->experiments[0].master_seed, 7u);  // --seed applied
  EXPECT_EQ(m->experiments[0].trials, 6);
  EXPECT_EQ(m->experiments[0].conditions, 3);
  EXPECT_GT(m->experiments[0].wall_time, 0);
  EXPECT_EQ(r.batches[0].records.size(), 6u);  // 18 trials over 3 shards
  EXPECT_FALSE(readShardManifest(dir_ / "nothing_here").has_value());
  fs::create_directories(dir_ / "bad");
  std::ofstream(dir_ / "bad" / "shard.json") << "{\"format\": 3}";
  EXPECT_NE(inputErrorOf([&] {
              readShardManifest(dir_ / "bad");
            }).find("bad/shard.json: key 'format': expected a string, got integer 3"),
            std::string::npos);
}

TEST_F(ShardRun, RefusesAnotherRunsDirectoryWithoutTouchingIt) {
  run(shard("s", 1, 3));
  const std::string manifest = textOf(dir_ / "s" / "shard.json");
  const std::string log = textOf(dir_ / "s" / "exp" / "trials.jsonl");

  BatchOptions again = shard("s", 1, 3);
  EXPECT_NE(inputErrorOf([&] {
              run(again);
            }).find("shard.json already holds shard 1/3 of an earlier run: pass --resume"),
            std::string::npos);
  again.resume = true;
  again.seed_override = 9;
  EXPECT_NE(inputErrorOf([&] {
              run(again);
            }).find("another run's shard: master seed of 'exp': 9 in this run, 42 in"),
            std::string::npos);
  BatchOptions other = shard("s", 2, 3);
  other.resume = true;
  EXPECT_NE(inputErrorOf([&] { run(other); }).find("holds shard 1/3, not 2/3"), std::string::npos);
  BatchOptions unsharded = options("s", 2);
  unsharded.resume = true;
  EXPECT_NE(inputErrorOf([&] { run(unsharded); }).find("holds shard 1/3: pass --shard 1/3"),
            std::string::npos);
  Metadata newer = metadata_;
  newer.git_revision = "def";
  BatchOptions resume = shard("s", 1, 3);
  resume.resume = true;
  EXPECT_NE(inputErrorOf([&] {
              reports::runExperiments(experiments_, fakeFactory(), resume, newer);
            }).find("git revision: def in this run, abc in"),
            std::string::npos);
  EXPECT_EQ(textOf(dir_ / "s" / "shard.json"), manifest);
  EXPECT_EQ(textOf(dir_ / "s" / "exp" / "trials.jsonl"), log);

  // A shard into an unsharded run's directory.
  run(options("whole", 2));
  BatchOptions into_whole = shard("whole", 0, 3);
  into_whole.resume = true;
  EXPECT_NE(inputErrorOf([&] { run(into_whole); }).find("holds trials of an unsharded run"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(dir_ / "whole" / "shard.json"));
}

TEST_F(ShardRun, StoppedShardResumesToTheSameRecords) {
  const reports::RunResult full = run(shard("full", 2, 3));
  std::atomic<bool> stop{false};
  std::atomic<int> counter{0};
  TrialRunnerFactory stopping = [&] {
    return std::make_unique<FakeRunner>(-1, &stop, &counter, 2);
  };
  const reports::RunResult first =
      reports::runExperiments(experiments_, stopping, shard("s", 2, 3), metadata_, &stop);
  EXPECT_TRUE(first.stopped);
  const double first_wall = readShardManifest(dir_ / "s")->experiments[0].wall_time;
  EXPECT_GT(first_wall, 0);
  BatchOptions resume = shard("s", 2, 3);
  resume.resume = true;
  const reports::RunResult rest = run(resume);
  EXPECT_FALSE(rest.stopped);
  EXPECT_GT(rest.batches[0].resumed, 0);
  expectSameRecords(full.batches[0].records, rest.batches[0].records);
  EXPECT_GT(readShardManifest(dir_ / "s")->experiments[0].wall_time, first_wall);  // summed
}

TEST(ManifestDifference, NamesTheFirstDifference) {
  ShardManifest a;
  a.shard = {0, 4};
  a.git_revision = "abc";
  ShardExperiment smoke;
  smoke.name = "smoke";
  smoke.source = "experiments/smoke.yaml";
  smoke.source_text = "name: smoke\n";
  smoke.master_seed = 2020;
  smoke.trials = 6;
  smoke.conditions = 3;
  smoke.physics_fingerprint = "0123456789abcdef";
  smoke.executor_files = {{"/x/as_planned.py", "00000000000000aa"}};
  smoke.wall_time = 1.0;
  a.source_state = "clean";
  a.experiments.push_back(smoke);
  ShardManifest b = a;
  b.shard.index = 3;
  b.jobs = 8;
  b.experiments[0].wall_time = 5;
  EXPECT_EQ(manifestDifference(b, "B", a, "A", true), "");  // index, jobs, wall time: same run

  ShardManifest seed = b;
  seed.experiments[0].master_seed = 7;
  EXPECT_EQ(manifestDifference(seed, "B", a, "A", true),
            "master seed of 'smoke': 7 in B, 2020 in A (a different --seed)");
  ShardManifest file = b;
  file.experiments[0].source_text = "name: smoke\ntrials: 6\n";
  EXPECT_EQ(manifestDifference(file, "B", a, "A", true),
            "experiment 'smoke': the content of experiments/smoke.yaml in B differs from that of "
            "experiments/smoke.yaml in A (a different experiment file)");
  ShardManifest trials = b;
  trials.experiments[0].trials = 10;
  EXPECT_EQ(manifestDifference(trials, "B", a, "A", false), "");
  EXPECT_EQ(manifestDifference(trials, "B", a, "A", true),
            "trials per condition of 'smoke': 10 in B, 6 in A (a different --trials)");
  ShardManifest count = b;
  count.shard.count = 5;
  EXPECT_NE(manifestDifference(count, "B", a, "A", true).find("shard count: 5 in B, 4 in A"),
            std::string::npos);
  ShardManifest revision = b;
  revision.git_revision = "def-dirty";
  EXPECT_EQ(manifestDifference(revision, "B", a, "A", true),
            "git revision: def-dirty in B, abc in A (a different code revision)");
  ShardManifest list = b;
  list.experiments.push_back(list.experiments[0]);
  list.experiments[1].name = "other";
  EXPECT_EQ(manifestDifference(list, "B", a, "A", true),
            "experiments: [smoke, other] in B, [smoke] in A (a different experiment file)");
  ShardManifest path = b;
  path.experiments[0].source = "/abs/smoke.yaml";
  EXPECT_NE(manifestDifference(path, "B", a, "A", true).find("path of 'smoke'"), std::string::npos);
  ShardManifest settings = b;
  settings.experiments[0].settings = {"grasp.squeeze=8"};
  EXPECT_EQ(manifestDifference(settings, "B", a, "A", true),
            "--set of 'smoke': ['grasp.squeeze=8'] in B, [] in A (different settings)");
  ShardManifest physics = b;
  physics.experiments[0].physics_fingerprint = "fedcba9876543210";
  EXPECT_EQ(manifestDifference(physics, "B", a, "A", true),
            "physics fingerprint of 'smoke': fedcba9876543210 in B, 0123456789abcdef in A "
            "(different physics)");
  ShardManifest module = b;
  module.experiments[0].executor_files[0].hash = "00000000000000bb";
  EXPECT_EQ(manifestDifference(module, "B", a, "A", true),
            "executor file '/x/as_planned.py' of 'smoke': 00000000000000bb in B, "
            "00000000000000aa in A (the file changed)");
  ShardManifest moved = b;  // the same module elsewhere (another host's checkout)
  moved.experiments[0].executor_files[0].path = "/y/as_planned.py";
  EXPECT_EQ(manifestDifference(moved, "B", a, "A", true), "");
  ShardManifest state = b;
  state.source_state = "diff:1111222233334444";
  EXPECT_EQ(manifestDifference(state, "B", a, "A", true),
            "source state: diff:1111222233334444 in B, clean in A (a different uncommitted tree)");
  // Without compare_revision (merge) revision and source state do not count; the code does.
  EXPECT_EQ(manifestDifference(revision, "B", a, "A", true, false), "");
  EXPECT_EQ(manifestDifference(state, "B", a, "A", true, false), "");
  ShardManifest code = b;
  code.physics_code = "00000000000000cc";
  EXPECT_EQ(manifestDifference(code, "B", a, "A", true, false),
            "physics code: 00000000000000cc in B, unrecorded in A (different physics code)");
}

// An unsharded run's manifest: --resume refuses every difference with one line, before touching
// the trials.
class UnshardedRun : public ShardRun {
 protected:
  std::string refusal(const std::function<void()>& change) {
    const std::string before = textOf(dir_ / "u" / "exp" / "trials.jsonl");
    const std::string message = inputErrorOf(change);
    EXPECT_EQ(textOf(dir_ / "u" / "exp" / "trials.jsonl"), before);
    return message;
  }
  BatchOptions resume() const {
    BatchOptions o = options("u", 2);
    o.resume = true;
    return o;
  }
};

TEST_F(UnshardedRun, WritesAManifestAndResumesOnlyTheSameRun) {
  metadata_.source_state = "clean";
  run(options("u", 2));
  const std::optional<ShardManifest> m = readRunManifest(dir_ / "u" / "exp");
  ASSERT_TRUE(m.has_value());
  ASSERT_EQ(m->experiments.size(), 1u);
  EXPECT_EQ(m->experiments[0].source_text, experiments_[0].source_text);
  EXPECT_EQ(m->experiments[0].physics_fingerprint, experimentFingerprint(experiments_[0]));
  EXPECT_EQ(m->experiments[0].physics_fingerprint.size(), 16u);
  EXPECT_EQ(m->source_state, "clean");
  EXPECT_FALSE(fs::exists(dir_ / "u" / "shard.json"));
  EXPECT_FALSE(run(resume()).stopped);  // the same run resumes

  EXPECT_NE(refusal([&] { run(options("u", 2)); }).find("pass --resume"), std::string::npos);
  Metadata newer = metadata_;
  newer.git_revision = "def";
  EXPECT_NE(refusal([&] { reports::runExperiments(experiments_, fakeFactory(), resume(), newer); })
                .find("exp/manifest.json: another run's trials: git revision: def in this run, "
                      "abc in"),
            std::string::npos);
  Metadata dirty = metadata_;
  dirty.source_state = "diff:0000111122223333";
  EXPECT_NE(refusal([&] {
              reports::runExperiments(experiments_, fakeFactory(), resume(), dirty);
            }).find("source state: diff:0000111122223333 in this run, clean in"),
            std::string::npos);
  Metadata set = metadata_;
  set.settings = {"grasp.squeeze=8"};
  std::vector<description::ExperimentConfig> squeezed = experiments_;
  description::applySetting(squeezed[0], "grasp.squeeze=8");
  EXPECT_NE(refusal([&] {
              reports::runExperiments(squeezed, fakeFactory(), resume(), set);
            }).find("--set of 'exp': ['grasp.squeeze=8'] in this run, [] in"),
            std::string::npos);
  std::ofstream(dir_ / "exp.yaml", std::ios::app) << "title: edited\n";
  const auto edited = description::loadExperimentList((dir_ / "exp.yaml").string());
  EXPECT_NE(refusal([&] {
              reports::runExperiments(edited, fakeFactory(), resume(), metadata_);
            }).find("differs from that of"),
            std::string::npos);
  // Another binary's physics (the text and settings the same): as if the physics had changed.
  const fs::path manifest = runManifestPath(dir_ / "u" / "exp");
  nlohmann::json j = nlohmann::json::parse(textOf(manifest));
  j["experiments"][0]["physics_fingerprint"] = "fedcba9876543210";
  std::ofstream(manifest) << j.dump(2);
  EXPECT_NE(refusal([&] { run(resume()); })
                .find("physics fingerprint of 'exp': " + experimentFingerprint(experiments_[0]) +
                      " in this run, fedcba9876543210 in"),
            std::string::npos);
  // A manifest written before the physics code hash was recorded: of unknown code.
  j["experiments"][0]["physics_fingerprint"] = experimentFingerprint(experiments_[0]);
  j.erase("physics_code");
  std::ofstream(manifest) << j.dump(2);
  EXPECT_NE(refusal([&] { run(resume()); })
                .find("physics code: " + sim::physicsCodeHash() + " in this run, unrecorded in " +
                      manifest.string() + " (different physics code)"),
            std::string::npos);
  fs::remove(manifest);
  EXPECT_NE(refusal([&] { run(resume()); }).find("trials without"), std::string::npos);
}

// A trial twice in trials.jsonl is corruption: --resume refuses it, naming the line, before it
// writes anything (the file and the manifest stay as they are).
TEST_F(UnshardedRun, ResumeRefusesATrialTwice) {
  std::atomic<bool> stop{false};
  std::atomic<int> counter{0};
  TrialRunnerFactory stopping = [&] {
    return std::make_unique<FakeRunner>(-1, &stop, &counter, 4);
  };
  reports::runExperiments(experiments_, stopping, options("u", 1), metadata_, &stop);
  const fs::path log = dir_ / "u" / "exp" / "trials.jsonl";
  const std::vector<std::string> lines = linesOf(log);
  ASSERT_GE(lines.size(), 2u);
  std::ofstream(log, std::ios::app) << lines[0] << "\n";
  const std::string manifest = textOf(runManifestPath(dir_ / "u" / "exp"));
  const TrialRecord twice = parseTrialRecord(lines[0]);
  EXPECT_EQ(refusal([&] { run(resume()); }), log.string() + ":" + std::to_string(lines.size() + 1) +
                                                 ": duplicated trial record: condition " +
                                                 std::to_string(twice.condition) + " trial " +
                                                 std::to_string(twice.trial) +
                                                 ", first on line 1 (keep one of the two lines)");
  EXPECT_EQ(textOf(runManifestPath(dir_ / "u" / "exp")), manifest);
  // With the copy removed it resumes to the whole run.
  {
    std::ofstream out(log, std::ios::trunc);
    for (const std::string& line : lines) out << line << "\n";
  }
  const reports::RunResult rest = run(resume());
  EXPECT_FALSE(rest.stopped);
  EXPECT_EQ(rest.batches[0].records.size(), 18u);
}

// A file an executor parameter names (a Python module) is hashed into the manifest; a changed
// file is refused on --resume.
TEST_F(UnshardedRun, RefusesAChangedExecutorFile) {
  execution::ExecutorRegistry registry = execution::ExecutorRegistry::withBuiltins();
  execution::ExecutorDescription d = *registry.find("open_loop");
  d.name = "scripted";
  d.parameters.push_back(execution::ParameterSpec::path("module", "the script"));
  registry.add(d);
  std::ofstream(dir_ / "policy.py") << "x = 1\n";
  std::ofstream(dir_ / "scripted.yaml")
      << "name: exp\nmaster_seed: 42\ntrials: 2\nexecutor: {type: scripted, module: policy.py}\n"
         "conditions: [{label: a}]\n";
  experiments_ = description::loadExperimentList((dir_ / "scripted.yaml").string(), registry);
  BatchOptions o = options("u", 2);
  o.registry = &registry;
  run(o);
  const std::optional<ShardManifest> m = readRunManifest(dir_ / "u" / "exp");
  ASSERT_TRUE(m.has_value());
  ASSERT_EQ(m->experiments[0].executor_files.size(), 1u);
  EXPECT_EQ(m->experiments[0].executor_files[0].path, (dir_ / "policy.py").string());
  EXPECT_EQ(m->experiments[0].executor_files[0].hash, util::contentHash("x = 1\n"));
  std::ofstream(dir_ / "policy.py") << "x = 2\n";
  o.resume = true;
  EXPECT_NE(refusal([&] {
              run(o);
            }).find("executor file '" + (dir_ / "policy.py").string() + "' of 'exp'"),
            std::string::npos);
}

}  // namespace
}  // namespace needlebench::runner
