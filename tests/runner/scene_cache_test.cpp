// The bound on a worker's scenes (issue 18, "Memory and durability"): PhysicsTrialRunner keeps the
// compiled scene, collision twin, world and validity of the two conditions it used most recently
// and frees the others, so a worker that sees a 30-cell grid holds 2 scenes, not 30.
#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "description/config.hpp"
#include "runner/batch.hpp"
#include "runner/trial.hpp"

namespace needlebench::runner {
namespace {

// Four conditions whose physics differ (grasp friction): four distinct scenes.
description::ExperimentConfig fourScenes() {
  return description::parseExperimentText("scene_cache.yaml",
                                          "name: scene_cache\n"
                                          "trials: 1\n"
                                          "perturbation: {enabled: false}\n"
                                          "grid:\n"
                                          "  grasp.friction: [0.3, 0.4, 0.5, 0.6]\n");
}

// Sets up trial 0 of condition k (problem, plan, start state) and ends it; returns the scene it
// ran on, observed without keeping it alive.
std::weak_ptr<const sim::SceneModel> visit(PhysicsTrialRunner& runner,
                                           const description::ExperimentConfig& e, int k) {
  const description::ResolvedCondition& c = e.conditions[static_cast<std::size_t>(k)];
  std::unique_ptr<TrialSession> session = runner.start(c, 0, seedOf(e, k, 0));
  return session->scene().scene;
}

TEST(SceneCache, AWorkerThatSeesFourConditionsKeepsTheTwoMostRecent) {
  const description::ExperimentConfig e = fourScenes();
  ASSERT_EQ(e.conditions.size(), 4u);
  PhysicsTrialRunner runner;
  EXPECT_EQ(runner.scenesHeld(), 0u);
  std::vector<std::weak_ptr<const sim::SceneModel>> scene(4);
  scene[0] = visit(runner, e, 0);
  scene[1] = visit(runner, e, 1);
  EXPECT_EQ(runner.scenesHeld(), 2u);
  EXPECT_FALSE(scene[0].expired());
  EXPECT_FALSE(scene[1].expired());

  // A hit keeps its scene (no rebuild) and makes it the most recent: 0, then 2 evicts 1.
  EXPECT_EQ(visit(runner, e, 0).lock(), scene[0].lock());
  scene[2] = visit(runner, e, 2);
  EXPECT_EQ(runner.scenesHeld(), 2u);
  EXPECT_TRUE(scene[1].expired()) << "condition 1's scene was kept beyond the bound";
  EXPECT_FALSE(scene[0].expired());
  EXPECT_FALSE(scene[2].expired());

  // 3 evicts 0 (least recent); 1 comes back rebuilt and evicts 2.
  scene[3] = visit(runner, e, 3);
  EXPECT_TRUE(scene[0].expired());
  scene[1] = visit(runner, e, 1);
  EXPECT_EQ(runner.scenesHeld(), 2u);
  EXPECT_TRUE(scene[2].expired());
  EXPECT_FALSE(scene[3].expired());
  EXPECT_FALSE(scene[1].expired());
}

TEST(SceneCache, ConditionsOfOneSceneShareIt) {
  // Labels and executors differ, physics does not: one scene for all three.
  const description::ExperimentConfig e = description::parseExperimentText(
      "one_scene.yaml",
      "name: one_scene\ntrials: 1\nperturbation: {enabled: false}\n"
      "conditions:\n  - {label: a}\n  - {label: b, executor: {type: open_loop}}\n"
      "  - {label: c, executor: {type: global_replan}}\n");
  PhysicsTrialRunner runner;
  const auto first = visit(runner, e, 0);
  EXPECT_EQ(visit(runner, e, 1).lock(), first.lock());
  EXPECT_EQ(visit(runner, e, 2).lock(), first.lock());
  EXPECT_EQ(runner.scenesHeld(), 1u);
}

}  // namespace
}  // namespace needlebench::runner
