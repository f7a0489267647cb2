#include "util/seed.hpp"

#include "util/hash.hpp"

namespace needlebench::util {

std::uint64_t mix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

std::uint64_t trialSeed(std::uint64_t master, int condition, int trial) {
  return mix64(mix64(mix64(master) ^ static_cast<std::uint64_t>(condition)) ^
               static_cast<std::uint64_t>(trial));
}

Rng makeStream(std::uint64_t trial_seed, std::string_view stream) {
  const std::uint64_t h = fnv1a64(stream);  // of the stream name
  std::seed_seq seq{static_cast<std::uint32_t>(mix64(trial_seed ^ h)),
                    static_cast<std::uint32_t>(mix64(trial_seed ^ h) >> 32),
                    static_cast<std::uint32_t>(mix64(h))};
  return Rng(seq);
}

}  // namespace needlebench::util
