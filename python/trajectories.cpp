// read_trajectory / write_trajectory: trajectory files (core/trajectory.h) as (N, 4, 4) float64
// camera-to-world matrices and (N,) timestamps.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "core/status.h"
#include "core/trajectory.h"
#include "eval/traj_pipeline.h"
#include "python/bindings.h"
#include "python/convert.h"

namespace unislam::python {

void bind_trajectories(py::module_& m) {
  m.def(
      "read_trajectory",
      [](py::object path, const std::string& format) {
        const std::string p = path_string(path, "read_trajectory");
        Trajectory t;
        {
          py::gil_scoped_release nogil;
          t = value_or_throw(eval::load_trajectory(p, format));
        }
        return py::make_tuple(poses_array(t), timestamps_array(t));
      },
      py::arg("path"), py::arg("format") = "auto",
      "Reads a trajectory file: (poses (N, 4, 4) float64 camera-to-world, timestamps (N,) seconds; frame "
      "indices for formats without them). format: tum|replica|kitti|euroc|auto (as eval traj --gt-format).");
  m.def(
      "write_trajectory",
      [](py::object path, py::object poses, py::object timestamps, const std::string& format) {
        const std::string p = path_string(path, "write_trajectory");
        TrajectoryFormat f;
        if (!parse_trajectory_format(format, &f))
          throw py::value_error("write_trajectory: unknown trajectory format '" + format +
                                "' (expected tum|replica|kitti|euroc)");
        const Trajectory t = trajectory_from_arrays(poses, timestamps, "write_trajectory " + p);
        py::gil_scoped_release nogil;
        ok_or_throw(write_trajectory(p, t, f));
      },
      py::arg("path"), py::arg("poses"), py::arg("timestamps") = py::none(), py::arg("format") = "tum",
      "Writes (N, 4, 4) camera-to-world poses (and (N,) timestamps; None: frame indices) in the format "
      "tum|replica|kitti|euroc, atomically.");
}

}  // namespace unislam::python
