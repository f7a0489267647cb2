#include "registry.hpp"

#include <filesystem>
#include <memory>
#include <string>

#include "execution/registry.hpp"
#if NB_WITH_EXAMPLES
#include "lpc_retry.hpp"
#endif
#if NB_WITH_PYTHON
#include "python_executor.hpp"
#endif

namespace {

#if !NB_WITH_PYTHON
// `executor: {type: python}` in a binary built without Python: one line, exit 2, at load time.
void addUnavailablePython(needlebench::execution::ExecutorRegistry& registry) {
  using needlebench::execution::ParameterSpec;
  needlebench::execution::ExecutorDescription d;
  d.name = "python";
  d.summary = "unavailable: this needlebench was built without Python";
  d.parameters = {ParameterSpec::text("module", std::string(), "the .py file"),
                  ParameterSpec::text("class", std::string(), "the executor class")};
  for (auto& p : needlebench::execution::commonParameters()) d.parameters.push_back(p);
  d.validate = [](const needlebench::execution::ExecutorParameters&) {
    throw needlebench::execution::ParameterError(
        "type",
        "this needlebench was built without Python executors (pybind11 not found at configure "
        "time: apt-get install pybind11-dev python3-dev, then re-run cmake with -DNB_PYTHON=ON)");
  };
  d.make = [](const needlebench::execution::ExecutorParameters&,
              const needlebench::execution::ExecutorSeed&)
      -> std::unique_ptr<needlebench::execution::Executor> { return nullptr; };
  registry.add(std::move(d));
}
#endif

#if NB_WITH_PYTHON
// The Python package the embedded interpreter imports: the installed one beside an installed
// binary (cmake --install), else the build tree's.
std::string pythonDir() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const std::filesystem::path installed =
        (exe.parent_path() / NB_PYTHON_INSTALLED).lexically_normal();
    if (std::filesystem::exists(installed / "needlebench" / "__init__.py", ec)) {
      return installed.string();
    }
  }
  return NB_PYTHON_DIR;
}
#endif

}  // namespace

needlebench::execution::ExecutorRegistry needlebench::app::makeRegistry() {
  needlebench::execution::ExecutorRegistry registry =
      needlebench::execution::ExecutorRegistry::withBuiltins();
#if NB_WITH_EXAMPLES
  needlebench::examples::addLpcRetry(registry);
#endif
#if NB_WITH_PYTHON
  // The interpreter starts only when an experiment names a Python executor.
  needlebench::python::addPythonExecutor(registry,
                                         needlebench::python::PythonRuntime::embedded(pythonDir()));
#else
  addUnavailablePython(registry);
#endif
  return registry;
}
