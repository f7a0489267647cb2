#include "runner/batch.hpp"
#include "reports/report.hpp"
#include "reports/summary_writer.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>

#include "run_fixture.hpp"
#include "util/error.hpp"
#include "util/seed.hpp"

namespace needlebench::runner {
namespace {

namespace fs = std::filesystem;

// The summary tables without the parts that legitimately differ between runs.
std::string tablesOf(const description::ExperimentConfig& config,
                     const std::vector<TrialRecord>& records) {
  Metadata m;
  m.git_revision = "test";
  reports::ExperimentSummary s = reports::summarize(config, records, m);
  for (reports::ConditionSummary& c : s.conditions) c.means.wall_time = 0;
  return reports::markdownSummary(s) + reports::csvSummary(s);
}

using BatchTest = RunDirTest;

TEST_F(BatchTest, SeedsFollowTrialSeed) {
  const description::ExperimentConfig config = testConfig(4);
  const BatchResult r = runBatch(config, fakeFactory(), options("a"));
  ASSERT_EQ(r.records.size(), 12u);
  for (const TrialRecord& t : r.records) {
    EXPECT_EQ(t.seed, util::trialSeed(42, t.condition, t.trial));
  }
  EXPECT_EQ(r.ran, 12);
  EXPECT_EQ(r.resumed, 0);
  EXPECT_FALSE(r.stopped);
  EXPECT_EQ(linesOf(r.dir / "trials.jsonl").size(), 12u);
}

TEST_F(BatchTest, JobsDoNotChangeResults) {
  const description::ExperimentConfig config = testConfig(15);
  const BatchResult one = runBatch(config, fakeFactory(), options("one", 1));
  const BatchResult two = runBatch(config, fakeFactory(), options("two", 2));
  const BatchResult four = runBatch(config, fakeFactory(), options("four", 4));
  expectSameRecords(one.records, two.records);
  expectSameRecords(one.records, four.records);
  EXPECT_EQ(tablesOf(config, one.records), tablesOf(config, four.records));
  // Records are sorted by (condition, trial) whatever order they finished in.
  for (std::size_t i = 0; i < four.records.size(); ++i) {
    EXPECT_EQ(four.records[i].condition, static_cast<int>(i) / 15);
    EXPECT_EQ(four.records[i].trial, static_cast<int>(i) % 15);
  }
}

TEST_F(BatchTest, ResumeAfterTornLineMatchesUninterruptedRun) {
  const description::ExperimentConfig config = testConfig(10);
  const BatchResult full = runBatch(config, fakeFactory(), options("full", 2));

  BatchResult partial = runBatch(config, fakeFactory(), options("torn", 2));
  const fs::path log = partial.dir / "trials.jsonl";
  // Cut the file in the middle of line 13.
  std::string text;
  {
    std::ifstream in(log);
    std::ostringstream s;
    s << in.rdbuf();
    text = s.str();
  }
  std::size_t cut = 0;
  for (int i = 0; i < 12; ++i) cut = text.find('\n', cut) + 1;
  cut += 25;
  ASSERT_NE(text[cut - 1], '\n');
  fs::resize_file(log, cut);

  BatchOptions o = options("torn", 3);
  EXPECT_THROW(runBatch(config, fakeFactory(), o), util::InputError);  // no --resume
  o.resume = true;
  const BatchResult resumed = runBatch(config, fakeFactory(), o);
  EXPECT_EQ(resumed.resumed, 12);
  EXPECT_EQ(resumed.ran, 18);
  expectSameRecords(full.records, resumed.records);
  EXPECT_EQ(tablesOf(config, full.records), tablesOf(config, resumed.records));
  // The torn line is gone and every line parses.
  const auto lines = linesOf(log);
  EXPECT_EQ(lines.size(), 30u);
  for (const std::string& line : lines) EXPECT_NO_THROW(parseTrialRecord(line)) << line;

  // Resuming a finished run runs nothing.
  const BatchResult again = runBatch(config, fakeFactory(), o);
  EXPECT_EQ(again.ran, 0);
  EXPECT_EQ(again.resumed, 30);
}

TEST_F(BatchTest, StopFlagEndsCleanlyAndResumeFinishes) {
  const description::ExperimentConfig config = testConfig(8);
  const BatchResult full = runBatch(config, fakeFactory(), options("full"));

  std::atomic<bool> stop{false};
  std::atomic<int> counter{0};
  TrialRunnerFactory stopping = [&] {
    return std::make_unique<FakeRunner>(-1, &stop, &counter, 5);
  };
  const BatchResult first = runBatch(config, stopping, options("stopped", 2), &stop);
  EXPECT_TRUE(first.stopped);
  EXPECT_GT(first.pending, 0);
  EXPECT_GE(first.ran, 5);
  EXPECT_LE(first.ran, 6);  // each of the two workers finishes its current trial
  EXPECT_EQ(linesOf(first.dir / "trials.jsonl").size(), static_cast<std::size_t>(first.ran));

  BatchOptions o = options("stopped", 2);
  o.resume = true;
  const BatchResult rest = runBatch(config, fakeFactory(), o);
  EXPECT_FALSE(rest.stopped);
  EXPECT_EQ(rest.resumed + rest.ran, 24);
  expectSameRecords(full.records, rest.records);
}

TEST_F(BatchTest, AnyTrialCanBeRerunAloneFromItsIndex) {
  const description::ExperimentConfig config = testConfig(6);
  const BatchResult r = runBatch(config, fakeFactory(), options("one", 3));
  FakeRunner runner;
  for (const TrialRecord& t : r.records) {
    const TrialRecord again =
        runOneTrial(runner, config.conditions[static_cast<std::size_t>(t.condition)], t.trial,
                    seedOf(config, t.condition, t.trial));
    expectSameRecords({t}, {again});
  }
}

TEST_F(BatchTest, ThrowingRunnerGivesSimulationErrorAndRunGoesOn) {
  const description::ExperimentConfig config = testConfig(6);
  const BatchResult r = runBatch(config, fakeFactory(/*throw_on_trial=*/3), options("e", 2));
  ASSERT_EQ(r.records.size(), 18u);
  int errors = 0;
  for (const TrialRecord& t : r.records) {
    if (t.trial == 3) {
      ++errors;
      EXPECT_EQ(t.outcome, Outcome::kSimulationError);
      EXPECT_NE(t.detail.find("mjWARN_BADQACC at t=0.25"), std::string::npos) << t.detail;
      EXPECT_EQ(t.seed, util::trialSeed(42, t.condition, 3));
    } else {
      EXPECT_NE(t.detail.find("exception"), 0u);
    }
  }
  EXPECT_EQ(errors, 3);
  const reports::ExperimentSummary s = reports::summarize(r.config, r.records, Metadata{});
  for (const reports::ConditionSummary& c : s.conditions) EXPECT_GE(c.failures[5], 1);
}

TEST_F(BatchTest, FactoryFailureIsRethrown) {
  TrialRunnerFactory bad = []() -> std::unique_ptr<TrialRunner> {
    throw std::runtime_error("cannot load model");
  };
  EXPECT_THROW(runBatch(testConfig(3), bad, options("f", 2)), std::runtime_error);
  TrialRunnerFactory null = []() -> std::unique_ptr<TrialRunner> { return nullptr; };
  EXPECT_THROW(runBatch(testConfig(3), null, options("g", 1)), std::runtime_error);
}

TEST_F(BatchTest, ResumeRefusesADifferentSeedOrExperiment) {
  const description::ExperimentConfig config = testConfig(3);
  runBatch(config, fakeFactory(), options("s"));
  BatchOptions o = options("s");
  o.resume = true;
  o.seed_override = 43;
  try {
    runBatch(config, fakeFactory(), o);
    FAIL();
  } catch (const util::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("a different experiment or --seed"), std::string::npos)
        << e.what();
  }
  description::ExperimentConfig relabelled = config;
  relabelled.conditions[1].label = "other";
  o.seed_override.reset();
  EXPECT_THROW(runBatch(relabelled, fakeFactory(), o), util::InputError);
  description::ExperimentConfig fewer = config;
  fewer.conditions.pop_back();
  EXPECT_THROW(runBatch(fewer, fakeFactory(), o), util::InputError);
}

TEST_F(BatchTest, MoreTrialsExtendsAndOnlyConditionsSelects) {
  const description::ExperimentConfig config = testConfig(4);
  BatchOptions o = options("x");
  o.only_conditions = {1};
  BatchResult r = runBatch(config, fakeFactory(), o);
  EXPECT_EQ(r.ran, 4);
  for (const TrialRecord& t : r.records) EXPECT_EQ(t.condition, 1);

  o.only_conditions = {5};
  o.resume = true;
  EXPECT_THROW(runBatch(config, fakeFactory(), o), util::InputError);

  o.only_conditions.clear();
  o.trials_override = 6;
  r = runBatch(config, fakeFactory(), o);
  EXPECT_EQ(r.resumed, 4);
  EXPECT_EQ(r.ran, 14);
  EXPECT_EQ(r.config.trials, 6);

  // Fewer trials than recorded: the extra ones stay in the file but outside the summary.
  o.trials_override = 2;
  r = runBatch(config, fakeFactory(), o);
  EXPECT_EQ(r.ran, 0);
  EXPECT_EQ(r.records.size(), 6u);

  const BatchResult reference = runBatch(config, fakeFactory(), [&] {
    BatchOptions p = options("ref");
    p.trials_override = 6;
    return p;
  }());
  o.trials_override = 6;
  r = runBatch(config, fakeFactory(), o);
  expectSameRecords(reference.records, r.records);
}

TEST_F(BatchTest, EmptyExistingLogIsNotAnEarlierRun) {
  const description::ExperimentConfig config = testConfig(2);
  fs::create_directories(dir_ / "e" / config.name);
  std::ofstream(dir_ / "e" / config.name / "trials.jsonl").close();
  EXPECT_NO_THROW(runBatch(config, fakeFactory(), options("e")));
}

TEST_F(BatchTest, CorruptMiddleLineIsAnError) {
  const description::ExperimentConfig config = testConfig(3);
  const BatchResult r = runBatch(config, fakeFactory(), options("c"));
  auto lines = linesOf(r.dir / "trials.jsonl");
  lines[2] = "{not json";
  {
    std::ofstream out(r.dir / "trials.jsonl", std::ios::trunc);
    for (const std::string& line : lines) out << line << "\n";
  }
  BatchOptions o = options("c");
  o.resume = true;
  try {
    runBatch(config, fakeFactory(), o);
    FAIL();
  } catch (const util::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("trials.jsonl:3: corrupt trial record"), std::string::npos)
        << e.what();
  }
}

TEST_F(BatchTest, RecordJsonRoundTrip) {
  TrialRecord r;
  r.condition = 2;
  r.trial = 17;
  r.seed = 18446744073709551615ull;
  r.outcome = Outcome::kInsecureGrasp;
  r.detail = "grasp 3 mm from the tip \"quoted\"\n";
  r.final_position_error = 1.25e-3;
  r.final_rotation_error = 0.5;
  r.grasp_position_error = 2e-4;
  r.grasp_rotation_error = 0.01;
  r.handoffs = 3;
  r.perturbations = 2;
  r.corrections = 1;
  r.sim_time = 12.5;
  r.wall_time = 3.25;
  r.planning_time = 0.75;
  r.replanning_time = 0.125;
  ReleaseMotion injected;
  injected.handoff = 1;
  injected.injected = true;
  injected.angle = 0.21;
  injected.axis = "radial";
  injected.drawn = 0.205;
  injected.applied = 0.125;
  injected.axis_tilt = 0.003;
  injected.stopped_by = "psm2_clevis";
  ReleaseMotion physical;
  physical.handoff = 2;
  physical.angle = 0.002;
  r.releases = {injected, physical};
  const std::string line = trialRecordJson(r, "exp", "0.2 ± 0.01");
  EXPECT_EQ(line.find('\n'), std::string::npos);
  EXPECT_NE(line.find("\"outcome\":\"I\""), std::string::npos);
  EXPECT_NE(line.find("\"outcome_name\":\"insecure grasp\""), std::string::npos);
  std::string experiment;
  std::string label;
  const TrialRecord back = parseTrialRecord(line, &experiment, &label);
  EXPECT_EQ(experiment, "exp");
  EXPECT_EQ(label, "0.2 ± 0.01");
  EXPECT_EQ(back.condition, 2);
  EXPECT_EQ(back.trial, 17);
  EXPECT_EQ(back.seed, r.seed);
  EXPECT_EQ(back.outcome, r.outcome);
  EXPECT_EQ(back.detail, r.detail);
  EXPECT_EQ(back.final_position_error, r.final_position_error);
  EXPECT_EQ(back.grasp_rotation_error, r.grasp_rotation_error);
  EXPECT_EQ(back.handoffs, 3);
  EXPECT_EQ(back.corrections, 1);
  EXPECT_EQ(back.replanning_time, r.replanning_time);
  ASSERT_EQ(back.releases.size(), 2u);
  EXPECT_EQ(back.releases[0].axis, "radial");
  EXPECT_EQ(back.releases[0].drawn, 0.205);
  EXPECT_EQ(back.releases[0].applied, 0.125);
  EXPECT_EQ(back.releases[0].axis_tilt, 0.003);
  EXPECT_EQ(back.releases[0].stopped_by, "psm2_clevis");
  EXPECT_FALSE(back.releases[1].injected);
  EXPECT_EQ(back.releases[1].axis, "");
  EXPECT_EQ(line.find("\"perturbation\"", line.find("\"handoff\":2")), std::string::npos)
      << "a physical release has no perturbation";
  EXPECT_THROW(parseTrialRecord("{\"condition\": 1}"), std::runtime_error);
  EXPECT_THROW(parseTrialRecord("[1,2"), std::runtime_error);
}

// A release entry keeps how its handoff ended and the closure's own re-orientation; an entry of
// a file written before those were logged reads as a release that ran to its end.
TEST(TrialRecordJson, ReleasesRoundTripWithTheClosuresReorientation) {
  TrialRecord r;
  ReleaseMotion m;
  m.handoff = 2;
  m.arm = 1;
  m.angle = 0.03;
  m.normal = 0.9;
  m.displacement = 2e-4;
  m.released = true;
  m.stopped = "I";
  m.closure = {0.004, 0.7, 0.2, 0.1, 5e-5};
  m.closure_world = {0.002, 0.1, 0.3, 0.6, 1e-5};
  ReleaseMotion missed;
  missed.released = false;
  missed.stopped = "M";
  r.releases = {m, missed};
  const TrialRecord back = parseTrialRecord(trialRecordJson(r, "exp", "x"));
  ASSERT_EQ(back.releases.size(), 2u);
  EXPECT_EQ(back.releases[0].stopped, "I");
  EXPECT_TRUE(back.releases[0].released);
  EXPECT_EQ(back.releases[0].angle, 0.03);
  EXPECT_EQ(back.releases[0].closure.angle, 0.004);
  EXPECT_EQ(back.releases[0].closure.tangent, 0.1);
  EXPECT_EQ(back.releases[0].closure_world.displacement, 1e-5);
  EXPECT_FALSE(back.releases[1].released);
  EXPECT_EQ(back.releases[1].stopped, "M");
  const TrialRecord old = parseTrialRecord(
      "{\"experiment\":\"e\",\"label\":\"l\",\"condition\":0,\"trial\":0,\"seed\":1,"
      "\"outcome\":\"S\",\"releases\":[{\"handoff\":1,\"arm\":0,\"injected\":false,"
      "\"angle\":0.01,\"normal\":1,\"radial\":0,\"tangent\":0,\"displacement\":0.0001}]}");
  ASSERT_EQ(old.releases.size(), 1u);
  EXPECT_TRUE(old.releases[0].released);
  EXPECT_EQ(old.releases[0].stopped, "");
  EXPECT_EQ(old.releases[0].closure.angle, 0.0);
}

TEST_F(BatchTest, RunExperimentsWritesLayoutAndMeasuredControl) {
  description::ExperimentConfig control = testConfig(5);
  control.name = "control_exp";
  control.report.control.reset();
  control.conditions.resize(1);
  description::ExperimentConfig main = testConfig(5);
  main.name = "main_exp";
  main.report.control = description::ControlConfig{"Control", 2, 10, std::string("control_exp"), 0};
  for (description::ResolvedCondition& c : main.conditions)
    c.paper = description::PaperFigures{18, 20, {2, 0, 0, 0, 0, 0}};

  Metadata m;
  m.git_revision = "abc";
  BatchOptions o = options("run", 2);
  const reports::RunResult run = reports::runExperiments({control, main}, fakeFactory(), o, m);
  ASSERT_EQ(run.summaries.size(), 2u);
  EXPECT_FALSE(run.stopped);
  const fs::path out = dir_ / "run";
  for (const char* name : {"control_exp", "main_exp"}) {
    for (const char* file : {"trials.jsonl", "summary.md", "summary.csv", "summary.json"}) {
      EXPECT_TRUE(fs::exists(out / name / file)) << name << "/" << file;
    }
  }
  EXPECT_TRUE(fs::exists(out / "README.md"));
  for (const auto& entry : fs::recursive_directory_iterator(out)) {
    EXPECT_EQ(entry.path().string().find(".tmp."), std::string::npos) << entry.path();
  }
  const reports::ExperimentSummary& s = run.summaries[1];
  ASSERT_TRUE(s.control.has_value());
  EXPECT_EQ(s.control->source, "measured");
  EXPECT_EQ(s.control->trials, 5);
  EXPECT_EQ(s.control->successes, run.summaries[0].conditions[0].successes);
  EXPECT_EQ(s.metadata.master_seed, 42u);
  EXPECT_EQ(s.metadata.trials, 5);
  EXPECT_EQ(s.metadata.jobs, 2);
  ASSERT_TRUE(s.conditions[0].paper_change_pp.has_value());
  EXPECT_NEAR(*s.conditions[0].paper_change_pp, 70.0, 1e-9);

  // The main experiment alone, into the same directory later: the control comes from disk.
  BatchOptions again = o;
  again.resume = true;
  const reports::RunResult alone = reports::runExperiments({main}, fakeFactory(), again, m);
  EXPECT_EQ(alone.summaries[0].control->source, "measured");
  EXPECT_EQ(alone.summaries[0].control->successes, s.control->successes);
  // The README still shows both experiments.
  std::ifstream readme(out / "README.md");
  std::ostringstream text;
  text << readme.rdbuf();
  EXPECT_NE(text.str().find("`main_exp`"), std::string::npos);
  EXPECT_NE(text.str().find("`control_exp`"), std::string::npos);
}

// Everything run checks before its first trial, without writing or running anything
// (needlebench run --validate), and runExperiments refusing before it writes: a bad --condition
// of a later experiment of a list, an --out under a regular file, a corrupt trials.jsonl that
// --resume would read.
TEST_F(BatchTest, ValidateRunChecksEverythingAndWritesNothing) {
  int ran = 0;
  const TrialRunnerFactory counting = [&ran] {
    ++ran;
    return std::make_unique<FakeRunner>();
  };
  description::ExperimentConfig one = testConfig(2);
  one.name = "one";
  description::ExperimentConfig two = testConfig(2);
  two.name = "two";
  two.conditions.resize(1);
  Metadata m;
  m.git_revision = "abc";
  BatchOptions o = options("v");
  EXPECT_NO_THROW(validateRun({one, two}, o, m));
  EXPECT_FALSE(fs::exists(dir_ / "v")) << "validateRun wrote the run directory";

  o.only_conditions = {2};  // in 'one' (3 conditions), not in 'two' (1)
  EXPECT_NE(inputErrorOf([&] {
              validateRun({one, two}, o, m);
            }).find("--condition 2: not in experiment 'two'"),
            std::string::npos);
  EXPECT_NE(inputErrorOf([&] {
              reports::runExperiments({one, two}, counting, o, m);
            }).find("--condition 2: not in experiment 'two'"),
            std::string::npos);
  EXPECT_EQ(ran, 0) << "a trial ran before the refusal";
  EXPECT_FALSE(fs::exists(dir_ / "v")) << "a refused run wrote its directory";

  BatchOptions bad_jobs = options("v");
  bad_jobs.jobs = -1;
  EXPECT_NE(inputErrorOf([&] { validateRun({one}, bad_jobs, m); }).find("--jobs"),
            std::string::npos);
  BatchOptions bad_trials = options("v");
  bad_trials.trials_override = 0;
  EXPECT_NE(inputErrorOf([&] { validateRun({one}, bad_trials, m); }).find("--trials"),
            std::string::npos);

  fs::create_directories(dir_);
  std::ofstream(dir_ / "file") << "x";
  BatchOptions under_file = options("file/sub");
  EXPECT_NE(inputErrorOf([&] {
              reports::runExperiments({one}, counting, under_file, m);
            }).find("file exists and is not a directory"),
            std::string::npos);

  // A run, then its trials.jsonl corrupted in the middle: --resume is refused by validateRun
  // and by runExperiments before either writes (the manifest is left as it was).
  reports::runExperiments({one}, fakeFactory(), options("r"), m);
  const fs::path log = dir_ / "r" / "one" / "trials.jsonl";
  auto lines = linesOf(log);
  ASSERT_GE(lines.size(), 3u);
  lines[1] = "{\"condition\": \"zero\"}";
  {
    std::ofstream out(log, std::ios::trunc);
    for (const std::string& line : lines) out << line << "\n";
  }
  const std::string manifest = textOf(dir_ / "r" / "one" / "manifest.json");
  BatchOptions resume = options("r");
  resume.resume = true;
  resume.trials_override = 4;  // more trials: the run would append
  const std::string refused = inputErrorOf([&] { validateRun({one}, resume, m); });
  EXPECT_NE(refused.find("trials.jsonl:2: corrupt trial record (key 'condition': expected an "
                         "integer in [0, 2147483647], got string)"),
            std::string::npos)
      << refused;
  EXPECT_EQ(inputErrorOf([&] { reports::runExperiments({one}, counting, resume, m); }), refused);
  EXPECT_EQ(ran, 0);
  EXPECT_EQ(textOf(dir_ / "r" / "one" / "manifest.json"), manifest);
}

// A corrupt record names the key and what it expected, never the JSON library's raw message.
TEST(TrialRecordJson, CorruptFieldsNameTheirKey) {
  TrialRecord r;
  r.releases.push_back(ReleaseMotion{});
  const std::string good = trialRecordJson(r, "exp", "x");
  const auto messageOf = [](const std::string& line) {
    try {
      std::string experiment;
      std::string label;
      parseTrialRecord(line, &experiment, &label);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string line = good;
    const std::size_t at = line.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return line.replace(at, from.size(), to);
  };
  EXPECT_EQ(messageOf(replaced("\"trial\":0", "\"trial\":-3")),
            "key 'trial': expected an integer in [0, 2147483647], got integer -3");
  EXPECT_EQ(messageOf(replaced("\"seed\":0", "\"seed\":\"7\"")),
            "key 'seed': expected an integer in [0, 2^64 - 1], got string");
  EXPECT_EQ(messageOf(replaced("\"handoffs\":0", "\"handoffs\":1.5")),
            "key 'handoffs': expected an integer in [0, 2147483647], got number 1.5");
  EXPECT_EQ(messageOf(replaced("\"injected\":false", "\"injected\":0")),
            "key 'releases[0].injected': expected true or false, got integer 0");
  EXPECT_EQ(messageOf(replaced("\"outcome\":\"E\"", "\"outcome\":\"Q\"")),
            "key 'outcome': unknown outcome 'Q'");
  EXPECT_EQ(messageOf(replaced("\"experiment\":\"exp\",", "")), "key 'experiment': missing");
  EXPECT_EQ(messageOf("{\"condition\": 1"), "malformed JSON at byte 16");  // past the end
}

}  // namespace
}  // namespace needlebench::runner

namespace needlebench::runner {

TEST(TrialRecordJson, ReobservationFieldsOnlyForATrialThatReobserves) {
  TrialRecord r;
  r.outcome = Outcome::kSuccess;
  const std::string off = trialRecordJson(r, "exp", "x");
  EXPECT_EQ(off.find("reobserv"), std::string::npos) << off;  // the line as before
  EXPECT_FALSE(parseTrialRecord(off).reobserving);
  r.reobserving = true;
  r.reobservations = 3;
  r.reobservation_time = 1.25;
  r.reobservations_declined = 2;
  const std::string on = trialRecordJson(r, "exp", "x");
  EXPECT_NE(on.find("\"reobservations\":3"), std::string::npos) << on;
  EXPECT_NE(on.find("\"reobservation_time\":1.25"), std::string::npos) << on;
  const TrialRecord back = parseTrialRecord(on);
  EXPECT_TRUE(back.reobserving);
  EXPECT_EQ(back.reobservations, 3);
  EXPECT_EQ(back.reobservation_time, 1.25);
  EXPECT_EQ(back.reobservations_declined, 2);
  EXPECT_EQ(trialRecordJson(back, "exp", "x"), on);  // resume and merge write it back as read
}

}  // namespace needlebench::runner

namespace needlebench::runner {

TEST(TrialRecordJson, ToolLocalizationFieldsOnlyForATrialThatLocalizesTools) {
  TrialRecord r;
  r.outcome = Outcome::kSuccess;
  const std::string off = trialRecordJson(r, "exp", "x");
  EXPECT_EQ(off.find("tool_"), std::string::npos) << off;  // the line as before
  EXPECT_FALSE(parseTrialRecord(off).tool_localizing);
  r.tool_localizing = true;
  r.tool_looks = 17;
  r.tool_tip_error = 0.00075;
  const std::string on = trialRecordJson(r, "exp", "x");
  EXPECT_NE(on.find("\"tool_looks\":17"), std::string::npos) << on;
  const TrialRecord back = parseTrialRecord(on);
  EXPECT_TRUE(back.tool_localizing);
  EXPECT_EQ(back.tool_looks, 17);
  EXPECT_EQ(back.tool_tip_error, 0.00075);
  EXPECT_EQ(trialRecordJson(back, "exp", "x"), on);
}

}  // namespace needlebench::runner
