// The runner takes I, M and D from its own record of the physics, not from what an executor
// returns: two executors that lie, run as real trials (the first condition of smoke.yaml). One
// claims a drop that never happened (F); one opens the holding jaws, is told the needle dropped,
// carries on regardless and reports completion (D, from the watch; the slip tolerances are set
// out of reach so that the drop, not the slide before it, is what the watch calls).
#include <gtest/gtest.h>

#include <cstdlib>

#include "description/config.hpp"
#include "execution/registry.hpp"
#include "reports/report.hpp"
#include "runner/trial.hpp"

namespace needlebench::runner {
namespace {

using execution::ExecutionContext;
using execution::ExecutionResult;
using execution::ExecutionStatus;

std::string sourceDir() {
  const char* env = std::getenv("NB_SOURCE_DIR");
  return env ? env : NB_SOURCE_DIR;
}

class ClaimsADrop : public execution::Executor {
 public:
  ExecutionResult run(const planning::HybridPath&, ExecutionContext&) override {
    ExecutionResult r;
    r.status = ExecutionStatus::kDropped;
    r.detail = "made up";
    return r;
  }
};

// What the lying executor saw, for the test to check.
struct Seen {
  ExecutionStatus first = ExecutionStatus::kCompleted, second = ExecutionStatus::kCompleted;
  double stopped_at = -1, after_second = -2;
  bool stopped = false;
};

class OpensTheJawsAndCarriesOn : public execution::Executor {
 public:
  explicit OpensTheJawsAndCarriesOn(Seen& seen) : seen_(seen) {}
  ExecutionResult run(const planning::HybridPath& plan, ExecutionContext& ctx) override {
    ExecutionResult r;
    const int arm = plan.states.front().arm;
    const int steps = 1000;  // 1 s at 1 ms: the needle falls out of the opened jaws
    seen_.first = ctx.stepJoints(arm, ctx.joints(arm), 0.6, steps, r);
    seen_.stopped_at = ctx.time();
    seen_.stopped = ctx.stopped();
    seen_.second = ctx.stepJoints(arm, ctx.joints(arm), 0.0, steps, r);  // moves nothing
    seen_.after_second = ctx.time();
    r.status = ExecutionStatus::kCompleted;
    r.detail.clear();
    return r;
  }

 private:
  Seen& seen_;
};

// Route: read the true needle pose without the condition's leave.
class PeeksAtTheTruth : public execution::Executor {
 public:
  ExecutionResult run(const planning::HybridPath&, ExecutionContext& ctx) override {
    (void)ctx.trueNeedlePose();
    return {};
  }
};

struct Harness {
  Seen seen;
  execution::ExecutorRegistry registry;
  description::ExperimentConfig config =
      description::loadExperiment(sourceDir() + "/experiments/smoke.yaml");
  Harness() {
    auto add = [&](const char* name, std::function<std::unique_ptr<execution::Executor>()> f) {
      execution::ExecutorDescription d;
      d.name = name;
      d.summary = "a test executor";
      d.parameters = execution::commonParameters();
      d.make = [f](const execution::ExecutorParameters&, const execution::ExecutorSeed&) {
        return f();
      };
      registry.add(std::move(d));
    };
    add("claims_a_drop", [] { return std::make_unique<ClaimsADrop>(); });
    add("opens_the_jaws", [this] { return std::make_unique<OpensTheJawsAndCarriesOn>(seen); });
    add("peeks", [] { return std::make_unique<PeeksAtTheTruth>(); });
  }
  TrialRecord run(const std::string& executor) {
    description::ResolvedCondition c = config.conditions.front();
    c.executor.type = executor;
    // Opened jaws let the wire slide before it leaves them: with the default tolerance that is
    // I first. Tolerances no slide reaches leave the drop for the watch to call.
    c.grasp.slip_position = 1.0;
    c.grasp.slip_rotation = 10.0;
    PhysicsTrialRunner runner(registry);
    return runner.run(c, 0, seedOf(config, 0, 0));
  }
};

TEST(PhysicsDecides, AnExecutorClaimingADropWithoutOneIsF) {
  Harness h;
  const TrialRecord r = h.run("claims_a_drop");
  EXPECT_EQ(r.outcome, Outcome::kCorrectionFailed) << r.detail;
  EXPECT_NE(r.detail.find("reported dropped without a physics event"), std::string::npos)
      << r.detail;
  EXPECT_NE(r.detail.find("made up"), std::string::npos) << r.detail;
}

TEST(PhysicsDecides, ADropTheExecutorIgnoresIsD) {
  Harness h;
  const TrialRecord r = h.run("opens_the_jaws");
  EXPECT_EQ(h.seen.first, ExecutionStatus::kDropped);
  EXPECT_TRUE(h.seen.stopped);
  // After the drop commands move nothing and say so again.
  EXPECT_EQ(h.seen.second, ExecutionStatus::kDropped);
  EXPECT_EQ(h.seen.after_second, h.seen.stopped_at);
  // The executor said completed; the runner's record says D.
  EXPECT_EQ(r.outcome, Outcome::kDropped) << r.detail;
  EXPECT_NE(r.detail.find("needle dropped"), std::string::npos) << r.detail;
}

// A privileged call without `executor: {privileged: true}` ends the trial E, and the record and
// the summary say why; with it, the same executor runs to the end.
TEST(PhysicsDecides, APrivilegedCallWithoutLeaveIsERefusedAndTheSummarySaysSo) {
  Harness h;
  const TrialRecord r = h.run("peeks");
  EXPECT_EQ(r.outcome, Outcome::kSimulationError) << r.detail;
  EXPECT_EQ(r.error_kind, "privileged access");
  EXPECT_NE(r.detail.find("trueNeedlePose"), std::string::npos) << r.detail;
  description::ExperimentConfig config = h.config;
  config.conditions.resize(1);
  config.trials = 1;
  const reports::ExperimentSummary s = reports::summarize(config, {r}, Metadata{});
  EXPECT_EQ(s.conditions[0].refused, 1);
  EXPECT_NE(reports::markdownSummary(s).find("**Refused**: 1 E of"), std::string::npos);

  h.config.conditions.front().executor.privileged = true;
  const TrialRecord allowed = h.run("peeks");
  EXPECT_NE(allowed.outcome, Outcome::kSimulationError) << allowed.detail;
}

}  // namespace
}  // namespace needlebench::runner
