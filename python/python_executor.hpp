// Executors written in Python (`executor: {type: python, module: PATH, class: NAME}`), in the
// Python module (the interpreter is the caller's) and in the needlebench CLI (the interpreter is
// embedded, started when an experiment first names a Python executor). No pybind11 here: the CLI
// includes this header without Python's.
//
// A Python executor is a class with `__init__(self, params)` (params: a dict of the section's
// values, plus "seed", the trial's executor seed) and `run(self, plan, ctx)` returning a
// needlebench.Status (or its name, e.g. "completed"): COMPLETED or CORRECTION_FAILED, or a
// command's INSECURE_GRASP / MISSED_GRASP / DROPPED passed on. As for a C++ executor the trial
// takes I, M and D from the runner's physics record alone, which `ctx` does not expose (a
// command stopped by a slip, a drop or a missed closure returns it): one returned without such
// an event is F. `ctx` is a needlebench.Context, valid during run() only; a privileged call it
// refuses (needlebench.PrivilegedAccess) ends the trial E with its message, and so does a Trial,
// run_trial or run_batch started inside run(). One instance per trial, made on the worker thread
// running it; the GIL is held while Python code runs and released while a command moves the
// physics, so trials on other workers go on meanwhile. Results depend only on the trial (not on
// --jobs) provided the class keeps no state between instances (module-level variables, the `random`
// module).
#pragma once

#include <memory>
#include <string>

#include "execution/registry.hpp"

#if defined(__GNUC__)
#define NB_PY_EXPORT __attribute__((visibility("default")))
#else
#define NB_PY_EXPORT
#endif

namespace needlebench::python {

class NB_PY_EXPORT PythonRuntime {
 public:
  // The interpreter of the process that imported the needlebench module.
  static std::shared_ptr<PythonRuntime> hosted();
  // An interpreter started on first use (without signal handlers) with `python_path` (the
  // build's python/ folder, holding the needlebench package) first on sys.path; finalized when
  // the last owner lets go, which must be on the thread that started it.
  static std::shared_ptr<PythonRuntime> embedded(std::string python_path);
  ~PythonRuntime();
  PythonRuntime(const PythonRuntime&) = delete;
  PythonRuntime& operator=(const PythonRuntime&) = delete;

  struct Impl;
  Impl& impl() { return *impl_; }

 private:
  explicit PythonRuntime(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Adds `python` (parameters: module, class and those of lpc) to the registry. validate imports
// the module and checks the class; make instantiates it.
NB_PY_EXPORT void addPythonExecutor(execution::ExecutorRegistry& registry,
                                    std::shared_ptr<PythonRuntime> runtime);

}  // namespace needlebench::python
