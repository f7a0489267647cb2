// The planning bench's own logic: the plans digest (what tells whether a lever changed the
// plans) and a tiny run on the real scene, twice.
#include "benchmarks/planning_bench.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <memory>
#include <string>

#include "util/hash.hpp"

namespace needlebench::benchmarks {
namespace {

planning::PlanResult planOf(int states, double x) {
  planning::PlanResult plan;
  plan.solved = true;
  plan.iterations = 17;
  for (int i = 0; i < states; ++i) {
    planning::HybridState s;
    s.needle.translation() = geometry::Vec3(x + i, 0.0, 0.0);
    s.arm = i % 2;
    s.grasp = i;
    plan.path.states.push_back(s);
  }
  return plan;
}

std::string digestOf(const std::vector<planning::PlanResult>& plans) {
  PlansDigest d;
  for (const auto& p : plans) d.add(p);
  return d.hex();
}

TEST(PlansDigest, SamePlansSameDigestAnyChangeAnother) {
  EXPECT_EQ(PlansDigest().hex(), util::hex64(util::kFnvOffset));
  const auto a = planOf(3, 0.01), b = planOf(2, 0.02);
  const std::string ab = digestOf({a, b});
  EXPECT_EQ(ab, digestOf({a, b}));
  EXPECT_NE(ab, digestOf({b, a}));  // the order of the problems counts
  EXPECT_NE(ab, digestOf({a}));
  auto moved = a;  // one bit of one coordinate
  moved.path.states[1].needle.translation().y() = 1e-300;
  EXPECT_NE(ab, digestOf({moved, b}));
  auto other_grasp = a;
  other_grasp.path.states[2].grasp = 5;
  EXPECT_NE(ab, digestOf({other_grasp, b}));
  auto other_arm = a;
  other_arm.path.states[0].arm = 1;
  EXPECT_NE(ab, digestOf({other_arm, b}));
  auto longer_search = a;
  longer_search.iterations = 18;
  EXPECT_NE(ab, digestOf({longer_search, b}));
}

std::string readAll(std::FILE* f) {
  std::rewind(f);
  std::string text;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof(buf), f)) > 0;) text.append(buf, n);
  return text;
}

// Two problems, as bench --planning 2 plans them: the same plans (digest) each run, the digest
// printed as in the figures, and counts that add up.
TEST(PlanningBench, TwoProblemsTwiceGiveTheSamePlans) {
  std::string digests[2];
  for (std::string& digest : digests) {
    const std::unique_ptr<std::FILE, int (*)(std::FILE*)> out(std::tmpfile(), &std::fclose);
    ASSERT_NE(out, nullptr);
    const BenchFigures f = benchPlanning(2, out.get());
    EXPECT_EQ(f["bench"], "planning");
    EXPECT_EQ(f["problems"], 2);
    EXPECT_LE(f["generated"].get<int>(), 2);
    EXPECT_LE(f["solved"].get<int>(), f["generated"].get<int>());
    EXPECT_EQ(f["time_limit_s"], 10.0);  // the default condition's planner, not the planner's 1 s
    EXPECT_GT(f["checks_per_plan"]["median"].get<double>(), 0.0);
    EXPECT_LE(f["wall_ms"]["median"].get<double>(), f["wall_ms"]["max"].get<double>());
    digest = f["plans_digest"].get<std::string>();
    EXPECT_NE(digest, PlansDigest().hex());  // plans were hashed
    const std::string text = readAll(out.get());
    EXPECT_NE(text.find("plans digest: " + digest), std::string::npos) << text;
    EXPECT_NE(text.find("planning on the real scene: 2 problems"), std::string::npos) << text;
  }
  EXPECT_EQ(digests[0], digests[1]);
}

}  // namespace
}  // namespace needlebench::benchmarks
