// Pose arithmetic as the executors measure it: pose_error and interpolate on 4x4 arrays.
#include "bind.hpp"

namespace py = pybind11;

namespace needlebench::python {

void defineGeometry(py::module_& m) {
  m.def(
      "pose_error",
      [](const Matrix4& a, const Matrix4& b) {
        const auto e = geometry::poseError(toPose(a), toPose(b));
        return py::make_tuple(e.position, e.rotation);
      },
      "(position m, rotation rad) between two 4x4 poses, as the executors measure it");
  m.def(
      "interpolate",
      [](const Matrix4& a, const Matrix4& b, double s) {
        return toMatrix(geometry::interpolate(toPose(a), toPose(b), s));
      },
      "Position lerp and orientation slerp from a (s=0) to b (s=1)");
}

}  // namespace needlebench::python
