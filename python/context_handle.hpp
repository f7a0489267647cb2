// What the Python side holds of an executor's context: the context while it is valid, and the
// result its commands add to. Shared by the executor glue and the bindings.
#pragma once

#include <memory>
#include <stdexcept>

#include "execution/executor.hpp"

namespace needlebench::python {

struct ContextHandle {
  explicit ContextHandle(execution::ExecutionContext* c) : ctx(c) {}
  execution::ExecutionContext* ctx = nullptr;
  execution::ExecutionResult result;
  execution::ExecutionContext& get() {
    if (!ctx) throw std::runtime_error("this Context is no longer valid (its run or trial ended)");
    return *ctx;
  }
};

// How many Python executors are inside run() now, on any thread (python_executor.cpp); the
// bindings refuse to start a trial meanwhile (bind.hpp, refuseInsideExecutor).
int pythonExecutorsRunning();

}  // namespace needlebench::python
