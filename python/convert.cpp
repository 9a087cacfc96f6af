// Conversions between the libraries' types and Python's (python/convert.h).
#include "python/convert.h"

#include <nlohmann/json.hpp>

namespace unislam::python {

py::object json_text_to_python(const std::string& text) {
  return py::module_::import("json").attr("loads")(py::str(text));
}

py::object to_python(const nlohmann::json& j) { return json_text_to_python(j.dump()); }

bool is_path_like(py::handle p) {
  return py::isinstance<py::str>(p) || py::hasattr(p, "__fspath__");
}

std::string path_string(py::handle p, const char* what) {
  if (!is_path_like(p))
    throw py::value_error(std::string(what) + ": expected a path (str or os.PathLike), got " +
                          py::str(py::type::of(p)).cast<std::string>());
  return py::module_::import("os").attr("fspath")(p).cast<std::string>();
}

std::string optional_path(py::handle p, const char* what) { return p.is_none() ? "" : path_string(p, what); }

py::array_t<double> poses_array(const Trajectory& t) {
  py::array_t<double> a({static_cast<py::ssize_t>(t.size()), py::ssize_t{4}, py::ssize_t{4}});
  auto v = a.mutable_unchecked<3>();
  for (size_t i = 0; i < t.size(); ++i) {
    const Mat4d m = t.world_from_cam[i].matrix();
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) v(static_cast<py::ssize_t>(i), r, c) = m(r, c);
  }
  return a;
}

py::array_t<double> timestamps_array(const Trajectory& t) {
  py::array_t<double> a(static_cast<py::ssize_t>(t.size()));
  auto v = a.mutable_unchecked<1>();
  for (size_t i = 0; i < t.size(); ++i) v(static_cast<py::ssize_t>(i)) = t.timestamps[i];
  return a;
}

Trajectory trajectory_from_arrays(py::handle poses, py::handle timestamps, const std::string& what) {
  auto p = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(poses);
  if (!p || p.ndim() != 3 || p.shape(1) != 4 || p.shape(2) != 4)
    throw py::value_error(what + ": expected poses as an (N, 4, 4) array of camera-to-world matrices");
  const size_t n = static_cast<size_t>(p.shape(0));
  Trajectory t;
  auto v = p.unchecked<3>();
  for (size_t i = 0; i < n; ++i) {
    SE3d pose;
    Mat4d m;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) m(r, c) = v(static_cast<py::ssize_t>(i), r, c);
    pose.matrix() = m;
    t.world_from_cam.push_back(pose);
  }
  if (timestamps.is_none()) {
    for (size_t i = 0; i < n; ++i) t.timestamps.push_back(static_cast<double>(i));
    return t;
  }
  auto s = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(timestamps);
  if (!s || s.ndim() != 1 || static_cast<size_t>(s.shape(0)) != n)
    throw py::value_error(what + ": expected " + std::to_string(n) + " timestamps (one per pose)");
  auto sv = s.unchecked<1>();
  for (size_t i = 0; i < n; ++i) t.timestamps.push_back(sv(static_cast<py::ssize_t>(i)));
  t.has_timestamps = true;
  return t;
}

std::string option_text(py::handle value) {
  if (py::isinstance<py::bool_>(value)) return value.cast<bool>() ? "true" : "false";
  if (py::isinstance<py::int_>(value) || py::isinstance<py::str>(value)) return py::str(value).cast<std::string>();
  if (py::isinstance<py::float_>(value)) return py::repr(value).cast<std::string>();
  throw py::value_error("option value " + py::repr(value).cast<std::string>() +
                        ": expected a bool, int, float or str");
}

std::vector<std::string> assignments(py::handle options, const char* what) {
  std::vector<std::string> out;
  if (options.is_none()) return out;
  if (py::isinstance<py::dict>(options)) {
    for (auto [k, v] : options.cast<py::dict>()) out.push_back(py::str(k).cast<std::string>() + "=" + option_text(v));
    return out;
  }
  if (py::isinstance<py::str>(options))
    throw py::value_error(std::string(what) + ": expected a dict {key: value} or a list of 'key=value' strings");
  for (auto item : options.cast<py::iterable>()) {
    if (!py::isinstance<py::str>(item))
      throw py::value_error(std::string(what) + ": expected a dict {key: value} or a list of 'key=value' strings");
    out.push_back(item.cast<std::string>());
  }
  return out;
}

}  // namespace unislam::python
