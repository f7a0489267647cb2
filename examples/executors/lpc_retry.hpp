// An example executor written outside needlebench's sources: local path correction (the paper's
// Algorithms 1-3, through the building blocks of execution/lpc.hpp) that, when a closure misses
// the wire, observes the needle again and retries the handoff from where the receiving arm is,
// up to `retries` times. Registered as `lpc_retry`:
//
//   executor: {type: lpc_retry, retries: 2}     # plus every key lpc takes
//
// How it is put together is the pattern for any C++ executor: a class deriving from
// execution::Executor that only talks to the ExecutionContext, and a registration function that
// adds an ExecutorDescription (name, parameters, factory) to a registry the program owns.
#pragma once

#include "execution/registry.hpp"

namespace needlebench::examples {

class LpcRetryExecutor : public execution::Executor {
 public:
  explicit LpcRetryExecutor(int retries) : retries_(retries) {}
  execution::ExecutionResult run(const planning::HybridPath& plan,
                                 execution::ExecutionContext& ctx) override;

 private:
  int retries_;
};

// Adds `lpc_retry` (the lpc parameters plus `retries`, an integer in [0, 5], default 1).
void addLpcRetry(execution::ExecutorRegistry& registry);

}  // namespace needlebench::examples
