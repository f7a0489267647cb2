// The module's exceptions: InputError (bad input, a ValueError), SimulationError (the trial is
// E; it keeps its fault), TrackingLost (F) and PrivilegedAccess (a call that reads the
// simulation's truth where the condition did not ask for it by name).
#include <pybind11/stl.h>

#include <exception>

#include "bind.hpp"
#include "execution/observation.hpp"
#include "sim/mujoco_messages.hpp"
#include "util/error.hpp"
#include "util/utf8.hpp"

namespace py = pybind11;

namespace needlebench::python {

void defineErrors(py::module_& m) {
  static py::exception<util::InputError>& input_error =
      py::register_exception<util::InputError>(m, "InputError", PyExc_ValueError);
  // A message may quote bad input that is not UTF-8 (a key with a stray byte): pybind11's own
  // translation would then raise InputError with an empty message. Undecodable bytes are kept as
  // \xNN instead, and the message is one line as in the CLI (util::oneLine). Tried before the
  // translator above: the last registered goes first.
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const util::InputError& e) {
      const std::string what = util::oneLine(e.what());
      PyObject* text = PyUnicode_DecodeUTF8(what.data(), static_cast<Py_ssize_t>(what.size()),
                                            "backslashreplace");
      PyErr_SetObject(input_error.ptr(), text);
      Py_XDECREF(text);
    }
  });
  static py::exception<util::SimulationError>& simulation_error =
      py::register_exception<util::SimulationError>(m, "SimulationError", PyExc_RuntimeError);
  // A simulation error keeps its fault in Python (kind, dof, joint, time, messages, and
  // mju_error for MuJoCo's error path), so that a Python executor's command that hits one ends
  // the trial E with the same record as a C++ executor's (python_executor.cpp reads them back).
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const util::SimulationError& e) {
      const util::SimulationFault& f = e.fault();
      py::object error =
          py::reinterpret_borrow<py::object>(simulation_error)(py::str(util::oneLine(e.what())));
      error.attr("kind") = f.kind;
      error.attr("dof") = f.dof;
      error.attr("joint") = f.joint;
      error.attr("time") = f.time;
      error.attr("messages") = f.messages;
      error.attr("mju_error") = dynamic_cast<const sim::MujocoError*>(&e) != nullptr;
      PyErr_SetObject(simulation_error.ptr(), error.ptr());
    }
  });
  // Every look of the tracker lost the needle: uncaught in a Python executor, the trial ends F.
  py::register_exception<execution::TrackingLost>(m, "TrackingLost", PyExc_RuntimeError);
  // Uncaught in a Python executor, the trial ends E with its message (python_executor.cpp).
  py::register_exception<execution::PrivilegedAccess>(m, "PrivilegedAccess", PyExc_RuntimeError);
}

}  // namespace needlebench::python
