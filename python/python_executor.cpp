#include "python_executor.hpp"

#include <pybind11/embed.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <cctype>
#include <filesystem>
#include <functional>
#include <mutex>
#include <variant>

#include "context_handle.hpp"
#include "execution/observation.hpp"
#include "sim/mujoco_messages.hpp"
#include "util/error.hpp"

namespace py = pybind11;

namespace needlebench::python {

struct PythonRuntime::Impl {
  bool embedded = false;
  std::string python_path;
  std::mutex mutex;  // guards the start
  bool started = false;
  std::unique_ptr<py::gil_scoped_release> released;  // embedded: the starting thread's GIL

  // Starts the embedded interpreter (once); a no-op for the hosted one.
  void ensureStarted() {
    if (!embedded) return;
    std::lock_guard<std::mutex> lock(mutex);
    if (started) return;
    py::initialize_interpreter(false);
    {
      py::module_ sys = py::module_::import("sys");
      sys.attr("path").attr("insert")(0, python_path);
      // The bindings (needlebench._core) register the types a Context and a plan are.
      py::module_::import("needlebench");
    }
    started = true;
    released = std::make_unique<py::gil_scoped_release>();
  }

  // The module of file `path`, imported once per process under a name derived from the path.
  // Call with the GIL held.
  static py::object moduleOf(const std::string& path) {
    py::dict modules = py::module_::import("sys").attr("modules");
    const std::string name =
        "needlebench_executor_" + std::to_string(std::hash<std::string>{}(path));
    if (modules.contains(name)) return modules[name.c_str()];
    py::module_ util = py::module_::import("importlib.util");
    py::object spec = util.attr("spec_from_file_location")(name, path);
    if (spec.is_none()) throw std::runtime_error("not a Python module: " + path);
    py::object module = util.attr("module_from_spec")(spec);
    // Siblings of the file import as its neighbours do.
    py::list sys_path = py::module_::import("sys").attr("path");
    const std::string dir = std::filesystem::path(path).parent_path().string();
    if (!sys_path.contains(dir)) sys_path.append(dir);
    modules[name.c_str()] = module;
    try {
      spec.attr("loader").attr("exec_module")(module);
    } catch (...) {
      modules.attr("pop")(name);
      throw;
    }
    return module;
  }
};

PythonRuntime::PythonRuntime(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

PythonRuntime::~PythonRuntime() {
  if (impl_->embedded && impl_->started) {
    impl_->released.reset();  // the GIL back on this thread
    py::finalize_interpreter();
  }
}

std::shared_ptr<PythonRuntime> PythonRuntime::hosted() {
  return std::shared_ptr<PythonRuntime>(new PythonRuntime(std::make_unique<Impl>()));
}

std::shared_ptr<PythonRuntime> PythonRuntime::embedded(std::string python_path) {
  auto impl = std::make_unique<Impl>();
  impl->embedded = true;
  impl->python_path = std::move(python_path);
  return std::shared_ptr<PythonRuntime>(new PythonRuntime(std::move(impl)));
}

namespace {

std::atomic<int> executors_running{0};

execution::ExecutionStatus statusOf(const py::handle& value) {
  const std::string name = py::isinstance<py::str>(value)
                               ? value.cast<std::string>()
                               : py::str(value.attr("name")).cast<std::string>();
  for (const auto s :
       {execution::ExecutionStatus::kCompleted, execution::ExecutionStatus::kCorrectionFailed,
        execution::ExecutionStatus::kInsecureGrasp, execution::ExecutionStatus::kMissedGrasp,
        execution::ExecutionStatus::kDropped}) {
    std::string upper = execution::toString(s);
    for (char& ch : upper) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
    if (name == execution::toString(s) || name == upper) return s;
  }
  throw std::runtime_error("python executor: run() returned '" + name +
                           "', not a needlebench.Status");
}

// The exception's own line, without the traceback pybind11 appends.
std::string firstLine(const py::error_already_set& e) {
  const std::string what = e.what();
  return what.substr(0, what.find('\n'));
}

py::dict parameterDict(const execution::ExecutorParameters& p) {
  py::dict d;
  for (const auto& [key, value] : p.values()) {
    std::visit([&d, &key = key](const auto& v) { d[key.c_str()] = v; }, value);
  }
  return d;
}

// Rethrows a Python error from an executor: needlebench.SimulationError as the C++ one (the
// trial records E with its text and, raised by a command, its kind, DOF and joint),
// needlebench.TrackingLost as the C++ one (F, its reason), needlebench.PrivilegedAccess as the
// C++ one (E, naming the executor and the call refused), anything else as std::runtime_error (E,
// "exception: ...").
[[noreturn]] void rethrow(py::error_already_set& e, const std::string& where) {
  const py::module_ nb = py::module_::import("needlebench");
  // needlebench's own errors carry the C++ text: their message alone, without the type's name.
  const std::string message = py::str(e.value());
  if (e.matches(nb.attr("SimulationError"))) {
    // Raised by a command (bindings.cpp keeps the fault on it): the same E record as in C++.
    const py::object error = e.value();
    util::SimulationFault fault;
    if (py::hasattr(error, "kind")) {
      fault.kind = error.attr("kind").cast<std::string>();
      fault.dof = error.attr("dof").cast<int>();
      fault.joint = error.attr("joint").cast<std::string>();
      fault.time = error.attr("time").cast<double>();
      fault.messages = error.attr("messages").cast<std::vector<std::string>>();
      if (error.attr("mju_error").cast<bool>()) throw sim::MujocoError(message, std::move(fault));
    }
    throw util::SimulationError(message, std::move(fault));
  }
  if (e.matches(nb.attr("TrackingLost"))) throw execution::TrackingLost(message);
  if (e.matches(nb.attr("PrivilegedAccess"))) {
    throw execution::PrivilegedAccess("python executor " + where + ": " + message);
  }
  throw std::runtime_error("python executor " + where + ": " + firstLine(e));
}

class PythonExecutor : public execution::Executor {
 public:
  PythonExecutor(std::shared_ptr<PythonRuntime> runtime, py::object instance, std::string where)
      : runtime_(std::move(runtime)), instance_(std::move(instance)), where_(std::move(where)) {}
  ~PythonExecutor() override {
    py::gil_scoped_acquire gil;
    instance_ = py::object();
  }

  execution::ExecutionResult run(const planning::HybridPath& plan,
                                 execution::ExecutionContext& ctx) override {
    py::gil_scoped_acquire gil;
    auto handle = std::make_shared<ContextHandle>(&ctx);
    // The handle dies with the run; while it runs, the bindings start no trial
    // (refuseInsideExecutor).
    ++executors_running;
    struct Invalidate {
      ContextHandle& h;
      ~Invalidate() {
        h.ctx = nullptr;
        --executors_running;
      }
    } invalidate{*handle};
    execution::ExecutionStatus status;
    try {
      const py::object returned = instance_.attr("run")(plan, handle);
      status = statusOf(returned);
    } catch (py::error_already_set& e) {
      rethrow(e, where_);
    }
    execution::ExecutionResult result = handle->result;
    result.status = status;
    if (status == execution::ExecutionStatus::kCompleted) result.detail.clear();
    return result;
  }

 private:
  std::shared_ptr<PythonRuntime> runtime_;
  py::object instance_;
  std::string where_;
};

}  // namespace

int pythonExecutorsRunning() { return executors_running.load(); }

void addPythonExecutor(execution::ExecutorRegistry& registry,
                       std::shared_ptr<PythonRuntime> runtime) {
  execution::ExecutorDescription d;
  d.name = "python";
  d.summary = "a Python class: run(plan, ctx) through needlebench.Context";
  d.parameters = {execution::ParameterSpec::path("module", "the .py file defining the class"),
                  execution::ParameterSpec::text("class", std::nullopt, "the executor class")};
  for (auto& p : execution::commonParameters()) d.parameters.push_back(p);
  d.validate = [runtime](const execution::ExecutorParameters& p) {
    runtime->impl().ensureStarted();
    py::gil_scoped_acquire gil;
    py::object cls;
    try {
      cls = PythonRuntime::Impl::moduleOf(p.text("module"));
    } catch (py::error_already_set& e) {
      throw execution::ParameterError("module",
                                      "cannot import " + p.text("module") + ": " + firstLine(e));
    }
    if (!py::hasattr(cls, p.text("class").c_str())) {
      throw execution::ParameterError("class",
                                      "no class '" + p.text("class") + "' in " + p.text("module"));
    }
    const py::object c = cls.attr(p.text("class").c_str());
    if (!py::hasattr(c, "run") || !PyCallable_Check(c.attr("run").ptr())) {
      throw execution::ParameterError(
          "class", "'" + p.text("class") + "' has no run(self, plan, ctx) method");
    }
  };
  d.make = [runtime](const execution::ExecutorParameters& p,
                     const execution::ExecutorSeed& seed) -> std::unique_ptr<execution::Executor> {
    runtime->impl().ensureStarted();
    py::gil_scoped_acquire gil;
    const std::string where = p.text("module") + ":" + p.text("class");
    try {
      py::object cls =
          PythonRuntime::Impl::moduleOf(p.text("module")).attr(p.text("class").c_str());
      py::dict params = parameterDict(p);
      params["seed"] = seed.seed;
      py::object instance = cls(params);
      return std::make_unique<PythonExecutor>(runtime, std::move(instance), where);
    } catch (py::error_already_set& e) {
      rethrow(e, where);
    }
  };
  registry.add(std::move(d));
}

}  // namespace needlebench::python
