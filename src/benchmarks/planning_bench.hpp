// `needlebench bench --planning N`: planning alone on the real scene, N random problems as in
// the paper's Section VI, with the default condition's planner settings.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

#include "benchmarks/figures.hpp"
#include "planning/planner.hpp"
#include "util/hash.hpp"

namespace needlebench::benchmarks {

// Every plan's iteration count and states, bit for bit (FNV-1a): a lever that should not
// change the plans keeps the digest of the same problems.
class PlansDigest {
 public:
  void add(const planning::PlanResult& plan);
  std::string hex() const;  // 16 hex digits

 private:
  std::uint64_t digest_ = util::kFnvOffset;
  void hash(const void* p, std::size_t n);
};

// Problem i is drawn and planned with the streams of trial i of seed 1 (util::trialSeed), so
// that the same N give the same plans on any machine; the table goes to `out`.
BenchFigures benchPlanning(int problems, std::FILE* out);

}  // namespace needlebench::benchmarks
