#include "benchmarks/planning_bench.hpp"

#include <algorithm>
#include <map>
#include <string_view>
#include <vector>

#include "description/config.hpp"
#include "motion/scene_validity.hpp"
#include "runner/trial.hpp"
#include "util/seed.hpp"
#include "util/timing.hpp"

namespace needlebench::benchmarks {
namespace {

// The element of rank floor(q (n - 1)) of an ascending `v` (reports::quantile rounds the
// rank instead): this bench's figures have always been read so, and stay comparable.
double lowerQuantile(const std::vector<double>& sorted, double q) {
  return sorted.empty()
             ? 0.0
             : sorted[static_cast<std::size_t>(q * static_cast<double>(sorted.size() - 1))];
}

}  // namespace

void PlansDigest::hash(const void* p, std::size_t n) {
  digest_ = util::fnv1a64(std::string_view(static_cast<const char*>(p), n), digest_);
}

void PlansDigest::add(const planning::PlanResult& plan) {
  hash(&plan.iterations, sizeof(plan.iterations));
  for (const auto& s : plan.path.states) {
    hash(&s.arm, sizeof(s.arm));
    hash(&s.grasp, sizeof(s.grasp));
    hash(s.needle.matrix().data(), 16 * sizeof(double));
  }
}

std::string PlansDigest::hex() const { return util::hex64(digest_); }

BenchFigures benchPlanning(int problems, std::FILE* out) {
  const description::ResolvedCondition condition;
  const runner::ConditionScene setup(condition);
  const motion::SceneValidity& validity = *setup.validity;
  const planning::PlannerConfig& config = condition.planner;
  std::vector<double> times, cpu_times, checks;
  std::vector<long> iterations;
  std::map<int, int> handoffs, states;
  int solved = 0, within_limit = 0, generated = 0;
  PlansDigest digest;
  for (int i = 0; i < problems; ++i) {
    const std::uint64_t seed = util::trialSeed(1, 0, i);
    util::Rng problem_rng = util::makeStream(seed, "problem");
    util::Rng planner_rng = util::makeStream(seed, "planner");
    const auto problem = planning::generateProblem(validity, config, problem_rng);
    if (!problem) continue;
    ++generated;
    const long checks0 = validity.checker().checks();
    const double cpu0 = util::threadCpuSeconds();
    const auto plan =
        planning::planRegrasp(problem->start, problem->goal, validity, config, planner_rng);
    cpu_times.push_back(util::threadCpuSeconds() - cpu0);
    checks.push_back(static_cast<double>(validity.checker().checks() - checks0));
    times.push_back(plan.planning_time);
    iterations.push_back(plan.iterations);
    digest.add(plan);
    if (plan.solved) {
      ++solved;
      if (plan.planning_time <= 1.0) ++within_limit;
      handoffs[plan.path.handoffs()]++;
      states[static_cast<int>(plan.path.states.size())]++;
    }
  }
  std::sort(cpu_times.begin(), cpu_times.end());
  std::sort(checks.begin(), checks.end());
  std::sort(times.begin(), times.end());
  std::fprintf(out, "planning on the real scene: %d problems (%d generated), time limit %.1f s\n",
               problems, generated, config.time_limit);
  std::fprintf(out, "  solved %d (%.1f%%), within 1 s %d (%.1f%%)\n", solved,
               100.0 * solved / std::max(1, generated), within_limit,
               100.0 * within_limit / std::max(1, generated));
  std::fprintf(out, "  planning time: median %.1f ms, p95 %.1f ms, max %.1f ms (wall)\n",
               1e3 * lowerQuantile(times, 0.5), 1e3 * lowerQuantile(times, 0.95),
               1e3 * lowerQuantile(times, 1.0));
  std::fprintf(out, "  planning CPU: median %.1f ms, p95 %.1f ms, max %.1f ms (this thread)\n",
               1e3 * lowerQuantile(cpu_times, 0.5), 1e3 * lowerQuantile(cpu_times, 0.95),
               1e3 * lowerQuantile(cpu_times, 1.0));
  std::fprintf(out, "  collision checks per plan: median %.0f, p95 %.0f\n",
               lowerQuantile(checks, 0.5), lowerQuantile(checks, 0.95));
  std::sort(iterations.begin(), iterations.end());
  if (!iterations.empty()) {
    std::fprintf(out, "  iterations: median %ld, p95 %ld, max %ld\n",
                 iterations[iterations.size() / 2], iterations[iterations.size() * 95 / 100],
                 iterations.back());
  }
  std::fprintf(out, "  handoffs:");
  for (const auto& [h, n] : handoffs) std::fprintf(out, " %d:%d", h, n);
  std::fprintf(out, "\n  states:");
  for (const auto& [k, n] : states) std::fprintf(out, " %d:%d", k, n);
  std::fprintf(out, "\n  plans digest: %s (the same plans give the same digest)\n",
               digest.hex().c_str());
  const auto spread = [](const std::vector<double>& v, double scale) {
    return BenchFigures{{"median", scale * lowerQuantile(v, 0.5)},
                        {"p95", scale * lowerQuantile(v, 0.95)},
                        {"max", scale * lowerQuantile(v, 1.0)}};
  };
  return BenchFigures{{"bench", "planning"},
                      {"problems", problems},
                      {"generated", generated},
                      {"solved", solved},
                      {"within_1s", within_limit},
                      {"time_limit_s", config.time_limit},
                      {"wall_ms", spread(times, 1e3)},
                      {"cpu_ms", spread(cpu_times, 1e3)},
                      {"checks_per_plan", spread(checks, 1.0)},
                      {"plans_digest", digest.hex()}};
}

}  // namespace needlebench::benchmarks
