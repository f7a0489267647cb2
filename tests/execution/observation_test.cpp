// Lost-track handling: re-observe after a wait, at most N times, then give up with the reason.
#include "execution/observation.hpp"

#include "referee/event_log.hpp"

#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "sim/world.hpp"
#include "vision/tracker.hpp"

namespace needlebench::execution {
namespace {

// Lost for its first `lost_for` observations, then found; counts what it was asked.
class FlakyTracker : public vision::NeedleTracker {
 public:
  explicit FlakyTracker(int lost_for) : lost_for_(lost_for) {}
  geometry::Pose observe(const vision::SensorView&) override { return geometry::Pose::Identity(); }
  vision::NeedleObservation track(const vision::SensorView&,
                                  const vision::TrackingHint& hint) override {
    ++calls;
    last_hint_arm = hint.holding_arm;
    vision::NeedleObservation o;
    o.lost = calls <= lost_for_;
    o.confidence = o.lost ? 0.1 : 0.9;
    o.why = "needle not seen in endo_left";
    return o;
  }
  int calls = 0;
  int last_hint_arm = -2;

 private:
  int lost_for_;
};

struct RetryBench {
  std::shared_ptr<const sim::SceneModel> scene =
      std::make_shared<const sim::SceneModel>(sim::SceneSpec{});
  sim::World world{scene};
  vision::SensorView view{world};
  referee::EventLog log;
  int waited_steps = 0;
  int waits = 0;
  WaitSteps wait = [this](int steps) {
    waited_steps += steps;
    ++waits;
    world.step(steps);
  };
};

TEST(ObserveWithRetries, WaitsAndLooksAgainUntilTheNeedleIsFound) {
  RetryBench b;
  FlakyTracker tracker(2);
  vision::TrackingHint hint;
  hint.holding_arm = 1;
  const RetriedObservation r =
      observeWithRetries(tracker, b.view, hint, RetryPolicy{3, 40}, b.wait, &b.log);
  EXPECT_FALSE(r.observation.lost);
  EXPECT_EQ(r.attempts, 3);
  EXPECT_EQ(tracker.calls, 3);
  EXPECT_EQ(tracker.last_hint_arm, 1);
  EXPECT_EQ(b.waits, 2);
  EXPECT_EQ(b.waited_steps, 80);
  EXPECT_EQ(b.world.stepCount(), 80);
  ASSERT_EQ(b.log.events().size(), 2u);
  EXPECT_NE(b.log.events()[1].text.find("retry 2/3"), std::string::npos) << b.log.events()[1].text;
}

TEST(ObserveWithRetries, GivesUpAfterTheRetriesWithTheTrackersReason) {
  RetryBench b;
  FlakyTracker tracker(100);
  const RetriedObservation r = observeWithRetries(tracker, b.view, vision::TrackingHint{},
                                                  RetryPolicy{3, 10}, b.wait, &b.log);
  EXPECT_TRUE(r.observation.lost);
  EXPECT_EQ(r.attempts, 4);
  EXPECT_EQ(b.waits, 3);
  EXPECT_EQ(lostTrackReason(r),
            "needle tracking lost after 4 observations: needle not seen in endo_left");
  // No retries: one look, no wait.
  FlakyTracker once(100);
  const RetriedObservation r0 =
      observeWithRetries(once, b.view, vision::TrackingHint{}, RetryPolicy{0, 10}, b.wait);
  EXPECT_EQ(r0.attempts, 1);
  EXPECT_EQ(b.waits, 3);
  EXPECT_EQ(lostTrackReason(r0),
            "needle tracking lost after 1 observation: needle not seen in endo_left");
  EXPECT_THROW(
      observeWithRetries(once, b.view, vision::TrackingHint{}, RetryPolicy{-1, 10}, b.wait),
      std::invalid_argument);
}

TEST(ObserveWithRetries, TheGaussianTrackerIsNeverLost) {
  RetryBench b;
  uncertainty::TrackingNoiseSpec noise;
  noise.sigma_depth = 0.001;
  util::Rng rng(9), same(9);
  vision::NoisyTracker tracker(noise, sim::endoscopeCameraPose(b.scene->spec(), 0), rng, b.world);
  vision::NoisyTracker twin(noise, sim::endoscopeCameraPose(b.scene->spec(), 0), same, b.world);
  const RetriedObservation r =
      observeWithRetries(tracker, b.view, vision::TrackingHint{}, RetryPolicy{}, b.wait, &b.log);
  EXPECT_FALSE(r.observation.lost);
  EXPECT_EQ(r.observation.confidence, 1.0);
  EXPECT_EQ(r.attempts, 1);
  EXPECT_EQ(b.waits, 0);
  // track() is observe() with the same draws.
  EXPECT_TRUE(r.observation.needle.isApprox(twin.observe(b.view), 0.0));
}

}  // namespace
}  // namespace needlebench::execution
