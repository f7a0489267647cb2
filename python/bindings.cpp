// needlebench._core's content, part by part (bind.hpp lists the files); the order is the one in
// which the types are registered, so that each signature names the types it takes.
#include "bindings.hpp"

#include <pybind11/numpy.h>

#include "bind.hpp"
#include "python_executor.hpp"

namespace py = pybind11;

namespace needlebench::python {

void defineModule(py::module_& m) {
  m.doc() =
      "needlebench: the dual-arm needle handoff testbench (MuJoCo, two dVRK PSMs). See "
      "python/README.md and the needlebench package.";

  // pybind11 looks numpy's C API up once, in a function-local static whose initializer imports
  // numpy, and an import lets go of the GIL: a first array made on two worker threads at once
  // deadlocks (one in the static's guard holding the GIL, the other in the import waiting for
  // it). Make the first arrays here, while the module is imported on one thread.
  py::array_t<double>(0);
  py::array_t<float>(0);
  py::array_t<std::uint8_t>(0);

  defineErrors(m);
  defineGeometry(m);
  definePlans(m);
  defineContext(m);
  defineExperiments(m);
  defineTrial(m);
}

}  // namespace needlebench::python
