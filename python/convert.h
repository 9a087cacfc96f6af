// Conversions between the libraries' types and Python's (docs/python.md, "Types"): result JSON
// to dicts, trajectories to (N, 4, 4) float64 arrays, path-like arguments and option values.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "core/trajectory.h"

namespace unislam::python {

namespace py = pybind11;

// The dict (list, number, ...) of `j`, through Python's json.loads of its text: a double comes
// back as the same double the tool's --json prints (both are shortest round-trip forms).
py::object to_python(const nlohmann::json& j);
py::object json_text_to_python(const std::string& text);

// str or os.PathLike as a file name; ValueError naming `what` otherwise.
std::string path_string(py::handle p, const char* what);
bool is_path_like(py::handle p);
// None or a path-like: "" for None.
std::string optional_path(py::handle p, const char* what);

// (N, 4, 4) float64 world_from_cam matrices and (N,) timestamps in seconds.
py::array_t<double> poses_array(const Trajectory& t);
py::array_t<double> timestamps_array(const Trajectory& t);
// From a (N, 4, 4) array and optional (N,) timestamps (None: frame indices, has_timestamps
// false). ValueError naming `what` on a wrong shape or length.
Trajectory trajectory_from_arrays(py::handle poses, py::handle timestamps, const std::string& what);

// A value of an options dict as the text of a key=value assignment: bool as true|false, int as
// its digits, float as Python's repr (the shortest text that reads back as the same double),
// str as is.
std::string option_text(py::handle value);
// A dict {key: value} or a list of "key=value" strings as key=value assignments, in order.
std::vector<std::string> assignments(py::handle options, const char* what);

}  // namespace unislam::python
