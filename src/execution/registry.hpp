// Executors by name: what `executor: {type: NAME, ...}` in an experiment file chooses, with the
// parameters each one takes, checked as strictly as every other key (description/config.hpp).
//
// A registry is an object: the trial runner and the loader are given the one to use. The
// built-in executors (open_loop, lpc, global_replan) sit in an immutable registry shared by
// the process (ExecutorRegistry::builtins()); a program that adds its own executors copies it
// (withBuiltins()) and adds to the copy. Adding is not thread-safe; a registry in use by a
// run is only read.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "execution/executor.hpp"
#include "execution/parameters.hpp"

namespace needlebench::execution {

// What a trial gives a factory besides the parameters.
struct ExecutorSeed {
  std::uint64_t seed = 0;  // of the trial's "executor" stream: the only randomness allowed
};

// One executor type. Contract of the functions:
// - validate (optional) runs when an experiment is loaded, on the thread loading it, after the
//   values passed the specs' checks; it throws ParameterError for a value it cannot use
//   (e.g. a module that does not import). It must not depend on the trial.
// - make builds one executor for one trial, on the worker thread that runs the trial; it is
//   called concurrently from several workers and must not share mutable state between the
//   executors it makes.
struct ExecutorDescription {
  std::string name;
  std::string summary;
  std::vector<ParameterSpec> parameters;
  std::function<void(const ExecutorParameters&)> validate;
  std::function<std::unique_ptr<Executor>(const ExecutorParameters&, const ExecutorSeed&)> make;

  const ParameterSpec* parameter(const std::string& key) const;
  // The parameters with their defaults (required ones absent).
  ExecutorParameters defaults() const;
};

class ExecutorRegistry {
 public:
  // An empty registry.
  ExecutorRegistry() = default;
  // A new registry holding the built-in executors, to add to.
  static ExecutorRegistry withBuiltins();
  // The built-in executors, immutable: open_loop, lpc, global_replan.
  static const ExecutorRegistry& builtins();

  // Throws std::invalid_argument on an empty or duplicate name or a missing factory.
  void add(ExecutorDescription description);
  const ExecutorDescription* find(const std::string& name) const;
  std::vector<std::string> names() const;  // in the order added
  // A new executor of type `name`; std::invalid_argument for an unknown name.
  std::unique_ptr<Executor> make(const std::string& name, const ExecutorParameters& parameters,
                                 const ExecutorSeed& seed) const;

 private:
  std::vector<ExecutorDescription> entries_;
};

// The tolerances and step sizes of the built-in executors (ExecutorParams), as parameter specs:
// epsilon_position, epsilon_rotation, same_rs_rotation, same_rs_insertion, step_length,
// step_rotation, max_iterations. Other executors may declare them too.
std::vector<ParameterSpec> commonParameters();
// ExecutorParams from those of `parameters` that are present (defaults for the rest).
ExecutorParams commonParametersFrom(const ExecutorParameters& parameters);

// The built-in executors' factories (defined with the executors, executor.cpp).
std::unique_ptr<Executor> makeOpenLoopExecutor();
std::unique_ptr<Executor> makeLpcExecutor(const ReobservePolicy& reobserve = {});

// The LPC executor's re-observation keys (execution/reobserve.hpp): reobserve (on/off),
// reobserve_below, reobserve_max, reobserve_angle, reobserve_shift, reobserve_min_gain,
// reobserve_back.
std::vector<ParameterSpec> reobserveParameters();
// The policy from those of `parameters` that are present (defaults for the rest).
ReobservePolicy reobservePolicyFrom(const ExecutorParameters& parameters);
std::unique_ptr<Executor> makeGlobalReplanExecutor();

}  // namespace needlebench::execution
