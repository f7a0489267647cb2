// Faults inside a batch (issue 18): a trial that hits MuJoCo's error path (mju_error), a NaN in
// the state, an out-of-memory or any other exception ends as E with its reason, the batch goes on
// and every other trial is identical to an unfaulted run. The faults come from the runner's
// test-only hook (PhysicsTrialRunner::setFaultHook), never from the experiment file.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <new>
#include <stdexcept>
#include <string>

#include <mujoco/mujoco.h>

#include "description/config.hpp"
#include "run_fixture.hpp"
#include "runner/batch.hpp"
#include "runner/trial.hpp"
#include "sim/world.hpp"

namespace needlebench::runner {
namespace {

// The smoke experiment's LPC condition, 6 trials, on 2 workers.
class BatchFaults : public RunDirTest {
 protected:
  BatchOptions faultOptions(const std::string& sub) const {
    BatchOptions o = options(sub, 2);
    o.trials_override = 6;
    o.only_conditions = {1};
    return o;
  }
};

constexpr double kFaultTime = 0.3;  // s of simulated time into the trial

// Trial 0: mju_error inside mj_step (its stack exhausted); 1: NaN in the needle's velocity;
// 2: std::bad_alloc; 3: another exception. Trials 4 and 5 run unfaulted, after the faults.
void injectFault(int /*condition*/, int trial, sim::World& world) {
  if (std::abs(world.time() - kFaultTime) > 0.5 * world.timestep()) return;
  mjData* d = world.data();
  switch (trial) {
    case 0:
      d->pstack = d->nstack;  // the next step's first stack allocation overflows
      break;
    case 1:
      d->qvel[world.index().needle_dof + 1] = std::numeric_limits<double>::quiet_NaN();
      break;
    case 2:
      throw std::bad_alloc();
    case 3:
      throw std::runtime_error("injected fault");
    default:
      break;
  }
}

TEST_F(BatchFaults, FaultedTrialsAreEAndTheOthersAreUnchanged) {
  const char* env = std::getenv("NB_SOURCE_DIR");
  const description::ExperimentConfig config = description::loadExperiment(
      std::string(env ? env : NB_SOURCE_DIR) + "/experiments/smoke.yaml");
  const BatchResult clean = runBatch(
      config, [] { return std::make_unique<PhysicsTrialRunner>(); }, faultOptions("clean"));
  testing::internal::CaptureStderr();
  const BatchResult faulted = runBatch(
      config,
      [] {
        auto runner = std::make_unique<PhysicsTrialRunner>();
        runner->setFaultHook(injectFault);
        return runner;
      },
      faultOptions("faulted"));
  const std::string terminal = testing::internal::GetCapturedStderr();
  EXPECT_EQ(terminal.find("WARNING"), std::string::npos) << terminal;
  EXPECT_EQ(terminal.find("ERROR"), std::string::npos) << terminal;

  ASSERT_EQ(clean.records.size(), 6u);
  ASSERT_EQ(faulted.records.size(), 6u);
  std::map<int, std::string> kind = {
      {0, "mju_error"}, {1, "bad qvel"}, {2, "out of memory"}, {3, "exception"}};
  for (int t = 0; t < 6; ++t) {
    TrialRecord a = clean.records[static_cast<std::size_t>(t)];
    TrialRecord b = faulted.records[static_cast<std::size_t>(t)];
    ASSERT_EQ(b.trial, t);
    if (kind.count(t)) {
      SCOPED_TRACE("trial " + std::to_string(t) + ": " + b.detail);
      EXPECT_EQ(b.outcome, Outcome::kSimulationError);
      EXPECT_EQ(b.error_kind, kind[t]);
      // The time before the fault, and the trial's events up to it (plan first, error last).
      EXPECT_NEAR(b.sim_time, kFaultTime, 1e-9);
      ASSERT_GE(b.events.size(), 2u);
      EXPECT_EQ(b.events.front().text.rfind("plan:", 0), 0u) << b.events.front().text;
      EXPECT_NE(b.events.back().text.find("simulation error"), std::string::npos);
      if (t == 0) {
        EXPECT_NE(b.detail.find("Stack overflow"), std::string::npos);
      }
      if (t == 1) {
        // MuJoCo's own message is in the event log, with the DOF and its joint in the record.
        EXPECT_EQ(b.error_joint, "needle_free");
        EXPECT_EQ(b.error_dof, 17);
        bool message = false;
        for (const TrialEvent& e : b.events) {
          message = message || e.text.find("MuJoCo: Nan, Inf or huge value in QVEL") == 0;
        }
        EXPECT_TRUE(message);
      }
      // The record survives the trip through trials.jsonl.
      const TrialRecord back = parseTrialRecord(trialRecordJson(b, config.name, "LPC"));
      EXPECT_EQ(back.error_kind, b.error_kind);
      EXPECT_EQ(back.events.size(), b.events.size());
    } else {
      a.wall_time = b.wall_time = 0;
      a.planning_time = b.planning_time = 0;
      a.replanning_time = b.replanning_time = 0;
      EXPECT_EQ(trialRecordJson(a, config.name, "LPC"), trialRecordJson(b, config.name, "LPC"))
          << "trial " << t;
      EXPECT_TRUE(b.error_kind.empty());
    }
  }
}

}  // namespace
}  // namespace needlebench::runner
