// Experiments and their runs: the executor registry (the module's own: the built-ins and
// `python`), Experiment (a loaded file, its conditions and seeds), load_experiment, run_batch
// (as `needlebench run` does) and run_trial. Neither run may start inside a Python executor's
// run() (refuseInsideExecutor).
#include <pybind11/stl.h>

#include <atomic>
#include <chrono>
#include <exception>
#include <optional>
#include <thread>

#include "bind.hpp"
#include "python_executor.hpp"
#include "reports/summary_writer.hpp"
#include "runner/batch.hpp"
#include "runner/trial.hpp"
#include "util/error.hpp"

namespace py = pybind11;

namespace needlebench::python {

void defineExperiments(py::module_& m) {
  py::class_<execution::ExecutorRegistry>(m, "ExecutorRegistry")
      .def("names", &execution::ExecutorRegistry::names);
  {
    execution::ExecutorRegistry registry = execution::ExecutorRegistry::withBuiltins();
    addPythonExecutor(registry, PythonRuntime::hosted());
    m.attr("registry") = py::cast(std::move(registry));
  }

  py::class_<description::ExperimentConfig>(m, "Experiment")
      .def_readonly("name", &description::ExperimentConfig::name)
      .def_readonly("title", &description::ExperimentConfig::title)
      .def_readonly("source", &description::ExperimentConfig::source)
      .def_readonly("trials", &description::ExperimentConfig::trials)
      .def_readonly("master_seed", &description::ExperimentConfig::master_seed)
      .def_property_readonly("conditions",
                             [](const description::ExperimentConfig& c) {
                               std::vector<std::string> labels;
                               for (const auto& k : c.conditions) labels.push_back(k.label);
                               return labels;
                             })
      .def("executor",
           [](const description::ExperimentConfig& c, int k) {
             const auto& e = c.conditions.at(static_cast<std::size_t>(k)).executor;
             py::dict d;
             d["type"] = e.type;
             for (const auto& [key, value] : e.parameters.values()) {
               std::visit([&d, &key = key](const auto& v) { d[key.c_str()] = v; }, value);
             }
             return d;
           })
      .def("seed_of", &runner::seedOf, py::arg("condition"), py::arg("trial"))
      .def(
          "set",
          [](description::ExperimentConfig& c, const std::string& assignment,
             const py::object& registry) {
            description::applySetting(c, assignment, registryOr(registry));
          },
          py::arg("assignment"), py::arg("registry") = py::none(),
          "--set SECTION.KEY=VALUE on every condition");

  m.def(
      "load_experiment",
      [](const std::string& path, const py::object& registry) {
        return description::loadExperiment(path, registryOr(registry));
      },
      py::arg("path"), py::arg("registry") = py::none(),
      "Loads an experiment file strictly (InputError 'FILE:LINE:COL: key ...' on bad input)");

  m.def(
      "run_batch",
      [](const py::object& e, const std::string& out, int jobs, std::optional<int> trials,
         std::optional<std::uint64_t> seed, std::vector<int> conditions, bool resume,
         const py::object& registry_arg) {
        refuseInsideExecutor("run_batch()");
        const description::ExperimentConfig config = experimentOf(e, registry_arg);
        const execution::ExecutorRegistry& registry = registryOr(registry_arg);
        runner::BatchOptions o;
        o.jobs = jobs;
        o.out_dir = out;
        o.quiet = true;
        o.resume = resume;
        o.trials_override = trials;
        o.seed_override = seed;
        o.only_conditions = std::move(conditions);
        o.registry = &registry;
        // Workers take the GIL only while a Python executor decides. The run directory gets
        // what `needlebench run` writes: trials.jsonl, the summaries and README.md. The run goes
        // on a thread of its own while this one looks for Ctrl-C (Python's signal handler runs
        // only on the main thread, with the GIL): then, as the CLI does, the workers finish
        // their trials, the summaries are written (incomplete) and KeyboardInterrupt is raised.
        std::atomic<bool> stop{false};
        std::atomic<bool> done{false};
        reports::RunResult run;
        std::exception_ptr failure;
        const runner::Metadata metadata = runner::collectMetadata();
        std::thread runner([&] {
          try {
            run = reports::runExperiments(
                {config},
                [&registry] { return std::make_unique<runner::PhysicsTrialRunner>(registry); }, o,
                metadata, &stop);
          } catch (...) {
            failure = std::current_exception();
          }
          done = true;
        });
        std::optional<py::error_already_set> interrupted;
        while (!done) {
          {
            py::gil_scoped_release release;
            for (int i = 0; i < 10 && !done; ++i) {
              std::this_thread::sleep_for(std::chrono::milliseconds(10));
            }
          }
          if (!interrupted && PyErr_CheckSignals() != 0) {
            interrupted.emplace();  // takes the KeyboardInterrupt, raised after the join
            stop = true;
          }
        }
        {
          py::gil_scoped_release release;
          runner.join();
        }
        if (failure) std::rethrow_exception(failure);
        if (interrupted) throw *interrupted;
        runner::BatchResult result = std::move(run.batches.front());
        py::list records;
        for (const auto& r : result.records) {
          records.append(
              recordDict(r, result.config.name,
                         result.config.conditions[static_cast<std::size_t>(r.condition)].label));
        }
        return records;
      },
      py::arg("experiment"), py::arg("out"), py::arg("jobs") = 1, py::arg("trials") = py::none(),
      py::arg("seed") = py::none(), py::arg("conditions") = std::vector<int>{},
      py::arg("resume") = false, py::arg("registry") = py::none(),
      "Runs (or resumes) a batch as `needlebench run` does (OUT/<name>/trials.jsonl and "
      "summary.{md,csv,json}, OUT/README.md); returns the records as dicts");

  m.def(
      "run_trial",
      [](const py::object& e, int condition, int trial, const py::object& registry_arg) {
        refuseInsideExecutor("run_trial()");
        const description::ExperimentConfig config = experimentOf(e, registry_arg);
        if (condition < 0 || condition >= static_cast<int>(config.conditions.size())) {
          throw util::InputError("no condition " + std::to_string(condition));
        }
        const auto& c = config.conditions[static_cast<std::size_t>(condition)];
        const execution::ExecutorRegistry& registry = registryOr(registry_arg);
        runner::TrialRecord r;
        {
          py::gil_scoped_release release;
          runner::PhysicsTrialRunner runner(registry);
          r = runner::runOneTrial(runner, c, trial, runner::seedOf(config, condition, trial));
        }
        return recordDict(r, config.name, c.label);
      },
      py::arg("experiment"), py::arg("condition"), py::arg("trial"),
      py::arg("registry") = py::none(), "One trial of a batch (same seed); its record as a dict");
}

}  // namespace needlebench::python
