// Timing of the PSM kinematics: FK and IK run per planner sample, so they must stay cheap.
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "robot/psm_kinematics.hpp"

namespace {

using needlebench::geometry::Pose;
using needlebench::robot::JointVector;
using needlebench::robot::kArmJoints;
using needlebench::robot::largeNeedleDriver;
using needlebench::robot::PsmKinematics;

constexpr size_t kSamples = 1024;

// Varied in-limit configurations so neither branch prediction nor constant folding flatters us.
std::vector<JointVector> sampleConfigs() {
  std::mt19937_64 rng(7);
  std::vector<JointVector> configs(kSamples);
  for (JointVector& q : configs) {
    for (int i = 0; i < kArmJoints; ++i) {
      const auto& limit = largeNeedleDriver().limits[static_cast<size_t>(i)];
      q(i) = std::uniform_real_distribution<double>(limit.lower, limit.upper)(rng);
    }
    q(2) = std::uniform_real_distribution<double>(0.02, 0.24)(rng);
  }
  return configs;
}

void BM_PsmForward(benchmark::State& state) {
  const PsmKinematics kin;
  const std::vector<JointVector> configs = sampleConfigs();
  size_t i = 0;
  for (auto _ : state) {
    Pose tip = kin.forward(configs[i]);
    benchmark::DoNotOptimize(tip);
    i = (i + 1) % kSamples;
  }
}
BENCHMARK(BM_PsmForward);

void BM_PsmForwardAll(benchmark::State& state) {
  const PsmKinematics kin;
  const std::vector<JointVector> configs = sampleConfigs();
  size_t i = 0;
  for (auto _ : state) {
    auto frames = kin.forwardAll(configs[i]);
    benchmark::DoNotOptimize(frames);
    i = (i + 1) % kSamples;
  }
}
BENCHMARK(BM_PsmForwardAll);

void BM_PsmInverse(benchmark::State& state) {
  const PsmKinematics kin;
  const std::vector<JointVector> configs = sampleConfigs();
  std::vector<Pose> targets;
  targets.reserve(kSamples);
  for (const JointVector& q : configs) targets.push_back(kin.forward(q));
  size_t i = 0;
  for (auto _ : state) {
    auto result = kin.inverse(targets[i], configs[i]);
    benchmark::DoNotOptimize(result);
    i = (i + 1) % kSamples;
  }
}
BENCHMARK(BM_PsmInverse);

}  // namespace
