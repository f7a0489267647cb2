// CI regression of success rates on experiments/smoke.yaml: exact per-trial outcomes against a
// golden file, success rates inside binomial bands around the recorded ones, identical results
// for --jobs 1 and 2, and a killed-then-resumed run ending with the same results.
//
// After a deliberate change to physics or algorithms: NB_UPDATE_GOLDEN=1 ./test_regression
// rewrites tests/regression/smoke_golden.txt; the band check still guards against regressions.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "experiment/batch.hpp"
#include "experiment/config.hpp"
#include "experiment/stats.hpp"
#include "experiment/trial.hpp"

namespace needlebench::experiment {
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

ExperimentConfig smoke() { return loadExperiment(sourceDir() + "/experiments/smoke.yaml"); }

TrialRunnerFactory physics() {
  return [] { return std::make_unique<PhysicsTrialRunner>(); };
}

BatchResult runSmoke(int jobs, const fs::path& dir, bool resume = false,
                     std::atomic<bool>* stop = nullptr) {
  BatchOptions o;
  o.jobs = jobs;
  o.out_dir = dir.string();
  o.quiet = true;
  o.resume = resume;
  return runBatch(smoke(), physics(), o, stop);
}

// One line per trial: condition, trial, outcome code.
std::string outcomes(const std::vector<TrialRecord>& records) {
  std::ostringstream s;
  for (const auto& r : records) {
    s << r.condition << ' ' << r.trial << ' ' << outcomeCode(r.outcome) << '\n';
  }
  return s.str();
}

// Everything a trial produces that physics or algorithms decide (not wall time).
void expectSameRecords(const std::vector<TrialRecord>& a, const std::vector<TrialRecord>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].seed, b[i].seed);
    EXPECT_EQ(a[i].outcome, b[i].outcome) << "trial " << a[i].condition << "/" << a[i].trial;
    EXPECT_EQ(a[i].final_position_error, b[i].final_position_error);
    EXPECT_EQ(a[i].final_rotation_error, b[i].final_rotation_error);
    EXPECT_EQ(a[i].handoffs, b[i].handoffs);
    EXPECT_EQ(a[i].corrections, b[i].corrections);
    EXPECT_EQ(a[i].sim_time, b[i].sim_time);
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
      reference_ = std::make_unique<BatchResult>(runSmoke(2, freshDir("jobs2")));
      return;
    }
    reference_ = std::make_unique<BatchResult>();
    reference_->config = smoke();
    reference_->records = readTrials(fs::path(shared) / "smoke" / "trials.jsonl", smoke());
    ASSERT_EQ(reference_->records.size(),
              reference_->config.conditions.size() * static_cast<std::size_t>(smoke().trials))
        << "incomplete reference run in " << shared;
  }
  std::unique_ptr<BatchResult> reference_;
};

void checkGolden(const BatchResult* reference_) {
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

void checkBands(const BatchResult* reference_) {
  std::ifstream in(sourceDir() + "/tests/regression/smoke_golden.txt");
  ASSERT_TRUE(in);
  std::map<int, std::pair<int, int>> recorded;  // condition -> (successes, n)
  int c = 0, t = 0;
  char code = 0;
  while (in >> c >> t >> code) {
    recorded[c].second++;
    if (code == 'S') recorded[c].first++;
  }
  std::map<int, std::pair<int, int>> measured;
  for (const auto& r : reference_->records) {
    measured[r.condition].second++;
    if (r.outcome == Outcome::kSuccess) measured[r.condition].first++;
  }
  for (const auto& [condition, rec] : recorded) {
    const auto [k, n] = measured[condition];
    ASSERT_EQ(n, rec.second);
    // The recorded rate, kept off 0 and 1 so that the band has width.
    const double p = std::clamp((rec.first + 0.5) / (rec.second + 1.0), 0.02, 0.98);
    EXPECT_TRUE(withinBinomialBand(k, n, p, 2.58))
        << "condition " << condition << ": " << k << "/" << n << " vs recorded " << rec.first;
  }
}

TEST_F(Smoke, GoldenOutcomesBinomialBandsAndJobCountIndependence) {
  checkGolden(reference_.get());
  checkBands(reference_.get());
  const BatchResult one = runSmoke(1, freshDir("jobs1"));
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
  const BatchResult first = runSmoke(2, dir, false, &stop);
  stop = true;
  killer.join();
  EXPECT_TRUE(first.stopped);
  EXPECT_GT(first.pending, 0);
  // A torn last line, as a kill in the middle of a write would leave.
  {
    std::ofstream f(dir / "smoke" / "trials.jsonl", std::ios::app);
    f << "{\"experiment\":\"smoke\",\"condi";
  }
  const BatchResult resumed = runSmoke(2, dir, true);
  EXPECT_FALSE(resumed.stopped);
  EXPECT_GT(resumed.resumed, 0);
  expectSameRecords(resumed.records, reference_->records);
}

}  // namespace
}  // namespace needlebench::experiment
