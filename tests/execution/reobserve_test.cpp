// Re-observation (execution/reobserve.hpp): the candidate motions on constructed situations (a
// needle the jaws partly hide), and the context's looks that re-observe, in the physics.
#include <gtest/gtest.h>

#include <optional>

#include "execution/observation.hpp"
#include "execution/reobserve.hpp"
#include "planning/planner.hpp"
#include "scene_bench.hpp"
#include "vision/visibility.hpp"

namespace needlebench::execution {
namespace {

using geometry::Pose;

// A held state from the problem generator whose needle the instruments partly hide (predicted
// share below 0.85) and that a candidate motion shows more of: the arms' readings there (the
// other arm parked, jaws closed on the needle).
struct HiddenNeedle {
  planning::HybridState state;
  vision::ArmReadings readings;
  ReobserveChoice choice;
};

std::optional<HiddenNeedle> findHiddenNeedle(SceneBench& b, vision::VisibilityPredictor& predictor,
                                             const ReobservePolicy& policy) {
  util::Rng r(20);
  for (int attempt = 0; attempt < 300; ++attempt) {
    const auto p = planning::generateProblem(b.validity, planning::PlannerConfig{}, r);
    if (!p) continue;
    const planning::HybridState& s = p->start;
    const auto a = static_cast<std::size_t>(s.arm);
    const Pose tip = s.needle * b.validity.graspTransform(s.grasp);
    const robot::IkResult ik = motion::solveTip(b.setup, s.arm, tip, b.setup.park[a]);
    if (!ik.ok()) continue;
    HiddenNeedle h;
    h.state = s;
    h.readings.q = b.setup.park;
    h.readings.q[a] = ik.q;
    h.choice = rankReobserveMotions(b.setup, s.arm, h.readings, s.needle, policy, predictor);
    if (h.choice.current_share < 0.85 && !h.choice.candidates.empty() &&
        h.choice.candidates.front().share > h.choice.current_share + policy.min_gain) {
      return h;
    }
  }
  return std::nullopt;
}

TEST(Visibility, TheHoldingJawHidesWhatItCovers) {
  SceneBench b;
  vision::VisibilityPredictor predictor(*b.scene);
  // The needle far out of the endoscopes' view: nothing of it is predicted in view.
  vision::ArmReadings readings;
  readings.q = b.setup.park;
  Pose away = Pose::Identity();
  away.translation() = geometry::Vec3(0.0, 0.0, -1.0);
  EXPECT_EQ(predictor.predict(away, readings).share, 0.0);
  // A held needle: the share with the instruments is at most the one without them.
  const ReobservePolicy policy;
  const auto h = findHiddenNeedle(b, predictor, policy);
  ASSERT_TRUE(h.has_value());
  const double with_jaws = predictor.predict(h->state.needle, h->readings).share;
  EXPECT_EQ(with_jaws, h->choice.current_share);
  EXPECT_GT(with_jaws, 0.0);
  EXPECT_LT(with_jaws, 0.85);
}

TEST(Reobserve, TheChosenMotionRaisesThePredictedShareAndKeepsTheGrasp) {
  SceneBench b;
  vision::VisibilityPredictor predictor(*b.scene);
  const ReobservePolicy policy;
  const auto h = findHiddenNeedle(b, predictor, policy);
  ASSERT_TRUE(h.has_value()) << "no partly hidden needle among the generated problems";
  const ReobserveChoice& choice = h->choice;
  // Best first, every one re-scored where its IK puts the arm and the needle.
  for (std::size_t k = 1; k < choice.candidates.size(); ++k) {
    EXPECT_GE(choice.candidates[k - 1].share, choice.candidates[k].share);
  }
  const ReobserveCandidate& best = choice.candidates.front();
  EXPECT_GT(best.share, choice.current_share + policy.min_gain) << best.motion;
  vision::ArmReadings moved = h->readings;
  moved.q[static_cast<std::size_t>(h->state.arm)] = best.q;
  EXPECT_EQ(predictor.predict(best.needle, moved).share, best.share);
  // The needle stays where the jaws hold it: same grasp, through the nominal kinematics.
  const auto a = static_cast<std::size_t>(h->state.arm);
  const Pose tip_before = b.setup.base[a] * b.setup.kinematics.forward(h->readings.q[a]);
  const Pose tip_after = b.setup.base[a] * b.setup.kinematics.forward(best.q);
  const auto grasp_change = geometry::poseError(tip_before.inverse() * h->state.needle,
                                                tip_after.inverse() * best.needle);
  EXPECT_LT(grasp_change.position, 1e-9);
  EXPECT_LT(grasp_change.rotation, 1e-9);
  // A small motion: within the candidate set's angle and shift.
  const auto motion = geometry::poseError(tip_before, tip_after);
  EXPECT_LE(motion.rotation, policy.angle + 1e-9);
  EXPECT_LE(motion.position, policy.shift + 1e-9);
}

TEST(Reobserve, PolicyValidates) {
  ReobservePolicy p;
  EXPECT_NO_THROW(p.validate());
  p.below = 1.5;
  EXPECT_THROW(p.validate(), std::invalid_argument);
  p = ReobservePolicy{};
  p.max = -1;
  EXPECT_THROW(p.validate(), std::invalid_argument);
}

// The truth, with low confidence on its first `poor` looks (a partly hidden needle).
class PoorThenGoodTracker : public TruthTracker {
 public:
  PoorThenGoodTracker(const sim::World& world, int poor_looks)
      : TruthTracker(world), poor_(poor_looks) {}
  vision::NeedleObservation track(const vision::SensorView& view,
                                  const vision::TrackingHint&) override {
    vision::NeedleObservation o;
    o.needle = observe(view);
    o.confidence = calls++ < poor_ ? 0.2 : 0.95;
    return o;
  }
  int calls = 0;

 private:
  int poor_;
};

struct ReobserveBench : SceneBench {
  PoorThenGoodTracker tracker{world, 1};
  std::unique_ptr<Judge> judge;
  std::unique_ptr<ExecutionContext> context;
  ExecutionContext& ctx() { return *context; }

  // The needle held at s, and the referee and the context from there on.
  void place(const planning::HybridState& s) {
    SceneBench::place(s);
    context.reset();
    judge = std::make_unique<Judge>(*this, s.arm);
    context = std::make_unique<ExecutionContext>(judge->wiring(tracker), ExecutorParams{});
  }
};

TEST(Reobserve, ALowConfidenceLookTurnsTheNeedleIntoViewLooksAndComesBack) {
  ReobserveBench b;
  vision::VisibilityPredictor predictor(*b.scene);
  ReobservePolicy policy;
  const auto h = findHiddenNeedle(b, predictor, policy);
  ASSERT_TRUE(h.has_value());
  b.place(h->state);
  const int arm = h->state.arm;
  b.ctx().holdWith(arm);
  const robot::JointVector q0 = b.ctx().joints(arm);
  const double t0 = b.ctx().time();
  // Off (the default): one look, nothing moves.
  const Observation plain = b.ctx().observe(arm, h->state.grasp);
  EXPECT_EQ(b.tracker.calls, 1);
  EXPECT_EQ(b.ctx().time(), t0);
  EXPECT_EQ(b.ctx().reobservations().count, 0);
  EXPECT_EQ(plain.confidence, 0.2);

  // On: the poor look re-observes once, the next look is good, the arm comes back.
  b.tracker.calls = 0;
  policy.enabled = true;
  b.ctx().setReobservation(policy);
  const Observation o = b.ctx().observe(arm, h->state.grasp);
  EXPECT_EQ(b.tracker.calls, 2);
  EXPECT_EQ(o.attempts, 2);
  EXPECT_EQ(o.confidence, 0.95);
  EXPECT_EQ(b.ctx().reobservations().count, 1);
  EXPECT_EQ(b.ctx().reobservations().declined, 0);
  EXPECT_GT(b.ctx().reobservations().time, 0.0);
  EXPECT_NEAR(b.ctx().reobservations().time, b.ctx().time() - t0, 1e-9);
  EXPECT_FALSE(b.ctx().stopped());  // held throughout
  // Back where it was (the servo's settling aside) and the estimate carried back with it.
  EXPECT_LT((b.ctx().joints(arm) - q0).cwiseAbs().maxCoeff(), 0.01);
  const auto e = geometry::poseError(o.needle, b.world.needlePose());
  EXPECT_LT(e.position, 0.001);
  EXPECT_LT(e.rotation, 0.02);
  bool logged = false;
  for (const referee::Event& ev : b.judge->log.events()) {
    logged = logged || ev.text.find("re-observe: ") == 0;
  }
  EXPECT_TRUE(logged);
}

}  // namespace
}  // namespace needlebench::execution
