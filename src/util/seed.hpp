// Per-trial random generators. Every random draw in needlebench comes from a generator passed
// in explicitly; its seed depends only on (master seed, condition, trial index) and a stream
// name, never on thread count or the order trials run in.
#pragma once

#include <cstdint>
#include <random>
#include <string_view>

namespace needlebench::util {

using Rng = std::mt19937_64;

// SplitMix64 finaliser: a good 64-bit mixer.
std::uint64_t mix64(std::uint64_t x);

// Seed of trial `trial` of condition `condition` under `master`.
std::uint64_t trialSeed(std::uint64_t master, int condition, int trial);

// An independent stream of a trial seed, e.g. "problem", "planner", "perturbation", "tracker",
// so that changing how many draws one consumer makes does not shift the others.
Rng makeStream(std::uint64_t trial_seed, std::string_view stream);

}  // namespace needlebench::util
