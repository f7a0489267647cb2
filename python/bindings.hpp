// The needlebench Python module's content (module needlebench._core, python/module.cpp), in the
// shared library that the module and the embedding CLI both link.
#pragma once

#include <pybind11/pybind11.h>

#include "python_executor.hpp"

namespace needlebench::python {

NB_PY_EXPORT void defineModule(pybind11::module_& m);

}  // namespace needlebench::python
