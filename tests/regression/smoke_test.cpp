// CI regression on experiments/smoke.yaml: exact per-trial outcomes against a golden file,
// identical results for --jobs 1 and 2, a killed-then-resumed run ending with the same results,
// and each row's success rate against a committed reference of 100 trials a row
// (tests/regression/smoke_reference.json) by Fisher's exact test of the two samples.
//
// After a deliberate change to physics or algorithms: NB_UPDATE_GOLDEN=1 ./test_regression
// rewrites tests/regression/smoke_golden.txt, and scripts/smoke_reference (NB_UPDATE_REFERENCE=1
// ./test_regression --gtest_filter='SmokeRates.*') re-records the reference. The rate check never
// reads the file a run writes: its reference is an independent sample (its own master seed).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "description/config.hpp"
#include "reports/stats.hpp"
#include "runner/batch.hpp"
#include "runner/trial.hpp"

namespace needlebench::regression {
namespace {

namespace fs = std::filesystem;

std::string sourceDir() {
  const char* env = std::getenv("NB_SOURCE_DIR");
  return env ? env : NB_SOURCE_DIR;
}

fs::path freshDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("needlebench_regression_" + name);
  fs::remove_all(dir);
  return dir;
}

description::ExperimentConfig smoke() {
  return description::loadExperiment(sourceDir() + "/experiments/smoke.yaml");
}

runner::TrialRunnerFactory physics() {
  return [] { return std::make_unique<runner::PhysicsTrialRunner>(); };
}

runner::BatchResult runSmoke(int jobs, const fs::path& dir, bool resume = false,
                             std::atomic<bool>* stop = nullptr) {
  runner::BatchOptions o;
  o.jobs = jobs;
  o.out_dir = dir.string();
  o.quiet = true;
  o.resume = resume;
  return runner::runBatch(smoke(), physics(), o, stop);
}

// One line per trial: condition, trial, outcome code.
std::string outcomes(const std::vector<runner::TrialRecord>& records) {
  std::ostringstream s;
  for (const auto& r : records) {
    s << r.condition << ' ' << r.trial << ' ' << runner::outcomeCode(r.outcome) << '\n';
  }
  return s.str();
}

// Everything a trial produces that physics or algorithms decide (not wall time).
void expectSameRecords(const std::vector<runner::TrialRecord>& a,
                       const std::vector<runner::TrialRecord>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    const std::string which = "trial " + std::to_string(a[i].condition) + "/" +
                              std::to_string(a[i].trial) + ": " + a[i].detail + " | " + b[i].detail;
    EXPECT_EQ(a[i].seed, b[i].seed) << which;
    EXPECT_EQ(a[i].outcome, b[i].outcome) << which;
    EXPECT_EQ(a[i].final_position_error, b[i].final_position_error) << which;
    EXPECT_EQ(a[i].final_rotation_error, b[i].final_rotation_error) << which;
    EXPECT_EQ(a[i].handoffs, b[i].handoffs) << which;
    EXPECT_EQ(a[i].corrections, b[i].corrections) << which;
    EXPECT_EQ(a[i].sim_time, b[i].sim_time) << which;
  }
}

// The reference run (jobs 2). ctest runs each test in its own process; rather than have each
// compute it, they read the unsharded CLI run of the fixture it_smoke_reference, which the
// sharding tests compare against too (NB_SMOKE_REFERENCE names its directory). Run alone, a
// test computes it. The checks that share one are grouped in one test.
class Smoke : public ::testing::Test {
 protected:
  void SetUp() override {
    const char* shared = std::getenv("NB_SMOKE_REFERENCE");
    if (shared == nullptr) {
      reference_ = std::make_unique<runner::BatchResult>(runSmoke(2, freshDir("jobs2")));
      return;
    }
    reference_ = std::make_unique<runner::BatchResult>();
    reference_->config = smoke();
    reference_->records = runner::readTrials(fs::path(shared) / "smoke" / "trials.jsonl", smoke());
    ASSERT_EQ(reference_->records.size(),
              reference_->config.conditions.size() * static_cast<std::size_t>(smoke().trials))
        << "incomplete reference run in " << shared;
  }
  std::unique_ptr<runner::BatchResult> reference_;
};

void checkGolden(const runner::BatchResult* reference_) {
  const std::string golden_path = sourceDir() + "/tests/regression/smoke_golden.txt";
  const std::string actual = outcomes(reference_->records);
  if (std::getenv("NB_UPDATE_GOLDEN")) {
    std::ofstream(golden_path) << actual;
    std::printf("golden file rewritten: %s\n", golden_path.c_str());
    return;
  }
  std::ifstream in(golden_path);
  ASSERT_TRUE(in) << "missing " << golden_path << " (run with NB_UPDATE_GOLDEN=1 to record)";
  std::stringstream golden;
  golden << in.rdbuf();
  EXPECT_EQ(actual, golden.str());
}

TEST_F(Smoke, GoldenOutcomesAndJobCountIndependence) {
  checkGolden(reference_.get());
  const runner::BatchResult one = runSmoke(1, freshDir("jobs1"));
  expectSameRecords(one.records, reference_->records);
}

TEST_F(Smoke, KilledAndResumedRunEndsWithTheSameResults) {
  const fs::path dir = freshDir("resume");
  std::atomic<bool> stop{false};
  // Stop once three trials are on disk (the workers finish their current trial).
  std::thread killer([&] {
    const fs::path log = dir / "smoke" / "trials.jsonl";
    for (int i = 0; i < 6000 && !stop; ++i) {
      std::ifstream f(log);
      int lines = 0;
      for (std::string line; std::getline(f, line);) ++lines;
      if (lines >= 3) stop = true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });
  const runner::BatchResult first = runSmoke(2, dir, false, &stop);
  stop = true;
  killer.join();
  EXPECT_TRUE(first.stopped);
  EXPECT_GT(first.pending, 0);
  // A torn last line, as a kill in the middle of a write would leave.
  {
    std::ofstream f(dir / "smoke" / "trials.jsonl", std::ios::app);
    f << "{\"experiment\":\"smoke\",\"condi";
  }
  const runner::BatchResult resumed = runSmoke(2, dir, true);
  EXPECT_FALSE(resumed.stopped);
  EXPECT_GT(resumed.resumed, 0);
  expectSameRecords(resumed.records, reference_->records);
}

// ---- Success rates against the committed reference ------------------------------------------
// The reference: smoke.yaml at kReferenceTrials a row with its own master seed, so that it is a
// sample independent of the checked one. The check: smoke.yaml at kCheckedTrials a row (its own
// seed), each row's successes inside the band of Fisher's exact test at level kAlpha against the
// reference row (reports/stats.hpp, twoSampleBand): with 100 and 20 trials a row, a row at
// 85 % must not fall below 12 of 20, one at 20 % not rise above 9.
constexpr int kReferenceTrials = 100;
constexpr std::uint64_t kReferenceSeed = 2021;
constexpr int kCheckedTrials = 20;
constexpr double kAlpha = 0.01;  // per row: with three rows a false alarm under 3 %

std::string referencePath() { return sourceDir() + "/tests/regression/smoke_reference.json"; }

struct RowCount {
  std::string label;
  int successes = 0;
  int n = 0;
  std::map<char, int> outcomes;
};

std::vector<RowCount> countRows(const runner::BatchResult& run) {
  std::vector<RowCount> rows(run.config.conditions.size());
  for (std::size_t k = 0; k < rows.size(); ++k) rows[k].label = run.config.conditions[k].label;
  for (const runner::TrialRecord& r : run.records) {
    RowCount& row = rows.at(static_cast<std::size_t>(r.condition));
    ++row.n;
    if (r.outcome == runner::Outcome::kSuccess) ++row.successes;
    ++row.outcomes[runner::outcomeCode(r.outcome)];
  }
  return rows;
}

runner::BatchResult runRates(int trials, std::optional<std::uint64_t> seed,
                             const std::string& name) {
  runner::BatchOptions o;
  o.jobs = 2;
  o.out_dir = freshDir(name).string();
  o.quiet = true;
  o.trials_override = trials;
  o.seed_override = seed;
  return runner::runBatch(smoke(), physics(), o);
}

void writeReference(const runner::BatchResult& run) {
  nlohmann::ordered_json j;
  j["experiment"] = "experiments/smoke.yaml";
  j["master_seed"] = kReferenceSeed;
  j["trials"] = kReferenceTrials;
  j["recorded_by"] = "scripts/smoke_reference (NB_UPDATE_REFERENCE=1 test_regression)";
  j["rows"] = nlohmann::ordered_json::array();
  for (const RowCount& row : countRows(run)) {
    nlohmann::ordered_json outcomes;
    for (const auto& [code, count] : row.outcomes) outcomes[std::string(1, code)] = count;
    j["rows"].push_back(
        {{"label", row.label}, {"successes", row.successes}, {"n", row.n}, {"outcomes", outcomes}});
  }
  std::ofstream(referencePath()) << j.dump(2) << '\n';
}

TEST(SmokeRates, EveryRowInsideTheTwoSampleBandOfTheCommittedReference) {
  if (std::getenv("NB_UPDATE_REFERENCE")) {
    writeReference(runRates(kReferenceTrials, kReferenceSeed, "reference"));
    std::printf("reference rewritten: %s\n", referencePath().c_str());
    return;
  }
  std::ifstream in(referencePath());
  ASSERT_TRUE(in) << "missing " << referencePath() << " (scripts/smoke_reference records it)";
  const nlohmann::json reference = nlohmann::json::parse(in);
  const description::ExperimentConfig config = smoke();
  ASSERT_NE(reference.at("master_seed").get<std::uint64_t>(), config.master_seed)
      << "the reference must be a sample independent of the checked one";
  const auto& rows = reference.at("rows");
  ASSERT_EQ(rows.size(), config.conditions.size());
  const std::vector<RowCount> checked = countRows(runRates(kCheckedTrials, std::nullopt, "rates"));
  for (std::size_t k = 0; k < checked.size(); ++k) {
    const int k_ref = rows[k].at("successes").get<int>();
    const int n_ref = rows[k].at("n").get<int>();
    ASSERT_EQ(rows[k].at("label").get<std::string>(), checked[k].label);
    ASSERT_GE(n_ref, kReferenceTrials) << checked[k].label;
    ASSERT_EQ(checked[k].n, kCheckedTrials) << checked[k].label;
    const reports::CountBand band = reports::twoSampleBand(k_ref, n_ref, checked[k].n, kAlpha);
    std::printf("%-20s %2d/%d  reference %3d/%d  band [%d, %d]  p = %.3g\n",
                checked[k].label.c_str(), checked[k].successes, checked[k].n, k_ref, n_ref,
                band.low, band.high,
                reports::fisherExactP(checked[k].successes, checked[k].n, k_ref, n_ref));
    EXPECT_TRUE(
        reports::consistentWithReference(checked[k].successes, checked[k].n, k_ref, n_ref, kAlpha))
        << checked[k].label << ": " << checked[k].successes << "/" << checked[k].n
        << " successes, outside [" << band.low << ", " << band.high << "] against the reference's "
        << k_ref << "/" << n_ref;
  }
}

}  // namespace
}  // namespace needlebench::regression
