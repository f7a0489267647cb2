// needlebench._core: the compiled part of the needlebench package (python/needlebench/).
#include "bindings.hpp"

PYBIND11_MODULE(_core, m) { needlebench::python::defineModule(m); }
