// The executor registry of the needlebench binary: the built-ins, the example executors
// (examples/executors) and Python executors when built with Python (or a stand-in that refuses
// `type: python` at load time). app/needlebench.cpp hands it to the command line; the fuzzing
// driver (tests/fuzz/cli_driver.cpp) uses the same one.
#pragma once

#include "execution/registry.hpp"

namespace needlebench::app {

execution::ExecutorRegistry makeRegistry();

}  // namespace needlebench::app
