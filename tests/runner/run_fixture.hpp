// What the batch, shard and merge tests share: a stand-in for the physics trial (fast, with
// outcomes and numbers that depend only on the seed, as the real trial's must), a small
// configuration, record comparison and a scratch directory per test.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "runner/batch.hpp"
#include "util/error.hpp"
#include "util/seed.hpp"

namespace needlebench::runner {

// It sleeps a seed-dependent moment so that, with several jobs, trials finish out of order. Its
// wall time, too, comes from the seed, so that two runs write byte-identical files.
class FakeRunner : public TrialRunner {
 public:
  explicit FakeRunner(int throw_on_trial = -1, std::atomic<bool>* stop = nullptr,
                      std::atomic<int>* counter = nullptr, int stop_after = 0)
      : throw_on_trial_(throw_on_trial), stop_(stop), counter_(counter), stop_after_(stop_after) {}

  TrialRecord run(const description::ResolvedCondition& condition, int trial_index,
                  std::uint64_t seed) override {
    if (counter_ != nullptr && stop_ != nullptr && ++*counter_ >= stop_after_) *stop_ = true;
    if (trial_index == throw_on_trial_) throw util::SimulationError("mjWARN_BADQACC at t=0.25");
    util::Rng rng(seed);
    std::this_thread::sleep_for(std::chrono::microseconds(rng() % 500));
    TrialRecord r;
    // Success probability depends on the condition: 0.9, 0.6, ...
    const double p = 0.9 - 0.3 * condition.index;
    std::uniform_real_distribution<double> u(0.0, 1.0);
    if (u(rng) < p) {
      r.outcome = Outcome::kSuccess;
    } else {
      const Outcome failures[] = {Outcome::kCorrectionFailed, Outcome::kInsecureGrasp,
                                  Outcome::kMissedGrasp, Outcome::kDropped};
      r.outcome = failures[rng() % 4];
      r.detail = "failed at handoff " + std::to_string(rng() % 3);
    }
    r.final_position_error = u(rng) * 1e-3;
    r.final_rotation_error = u(rng) * 0.1;
    r.handoffs = static_cast<int>(rng() % 4);
    r.perturbations = r.handoffs > 0 ? r.handoffs - 1 : 0;
    r.corrections = r.perturbations;
    r.sim_time = 10 * u(rng);
    r.planning_time = u(rng);
    r.wall_time = r.planning_time + 0.5;
    return r;
  }

 private:
  int throw_on_trial_;
  std::atomic<bool>* stop_;
  std::atomic<int>* counter_;
  int stop_after_;
};

inline TrialRunnerFactory fakeFactory(int throw_on_trial = -1) {
  return [throw_on_trial] { return std::make_unique<FakeRunner>(throw_on_trial); };
}

inline description::ExperimentConfig testConfig(int trials = 9) {
  description::ExperimentConfig c;
  c.name = "fake_exp";
  c.title = "Fake";
  c.source = "memory";
  c.master_seed = 42;
  c.trials = trials;
  c.report.column = "Level";
  c.report.control = description::ControlConfig{"Paper control", 2, 10, std::nullopt, 0};
  for (int k = 0; k < 3; ++k) {
    description::ResolvedCondition rc;
    rc.index = k;
    rc.label = "level " + std::to_string(k);
    c.conditions.push_back(rc);
  }
  return c;
}

// Everything but the wall time.
inline void expectSameRecords(const std::vector<TrialRecord>& a,
                              const std::vector<TrialRecord>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].condition, b[i].condition) << i;
    EXPECT_EQ(a[i].trial, b[i].trial) << i;
    EXPECT_EQ(a[i].seed, b[i].seed) << i;
    EXPECT_EQ(a[i].outcome, b[i].outcome) << i;
    EXPECT_EQ(a[i].detail, b[i].detail) << i;
    EXPECT_EQ(a[i].final_position_error, b[i].final_position_error) << i;
    EXPECT_EQ(a[i].final_rotation_error, b[i].final_rotation_error) << i;
    EXPECT_EQ(a[i].handoffs, b[i].handoffs) << i;
    EXPECT_EQ(a[i].sim_time, b[i].sim_time) << i;
  }
}

inline std::vector<std::string> linesOf(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

inline std::string textOf(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The message of the util::InputError that `f` throws.
inline std::string inputErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const util::InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no util::InputError";
  return "";
}

// A fresh directory per test (removed afterwards) and batch options that write below it.
class RunDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const ::testing::TestInfo* test = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           ("nb_" + std::string(test->test_suite_name()) + "_" + std::to_string(::getpid()) + "_" +
            test->name());
    std::filesystem::remove_all(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  BatchOptions options(const std::string& sub, int jobs = 1) const {
    BatchOptions o;
    o.jobs = jobs;
    o.out_dir = (dir_ / sub).string();
    o.quiet = true;
    return o;
  }

  std::filesystem::path dir_;
};

}  // namespace needlebench::runner
