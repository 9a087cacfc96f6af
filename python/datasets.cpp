// open_dataset: a dataset folder through the loaders of datasets/ (datasets/dataset.h) as a
// sequence of frames: rgb (H, W, 3) uint8, depth (H, W) float32 metres (0 = invalid), the
// ground-truth pose (4, 4) float64 camera-to-world (None where the dataset has none), the
// timestamp and the camera. Frames are read on access, with the GIL released.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <algorithm>
#include <memory>

#include "core/config.h"
#include "core/frame.h"
#include "core/status.h"
#include "datasets/dataset.h"
#include "datasets/dataset_config.h"
#include "python/bindings.h"
#include "python/convert.h"

namespace unislam::python {
namespace {

// The keys of `dataset info --json`'s "intrinsics".
py::dict camera_dict(const PinholeCamera& c) {
  py::dict d;
  d["width"] = c.width;
  d["height"] = c.height;
  d["fx"] = c.fx;
  d["fy"] = c.fy;
  d["cx"] = c.cx;
  d["cy"] = c.cy;
  d["k1"] = c.distortion.k1;
  d["k2"] = c.distortion.k2;
  d["p1"] = c.distortion.p1;
  d["p2"] = c.distortion.p2;
  d["k3"] = c.distortion.k3;
  return d;
}

py::object pose_matrix(const SE3d& p) {
  py::array_t<double> a({4, 4});
  auto v = a.mutable_unchecked<2>();
  const Mat4d m = p.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) v(r, c) = m(r, c);
  return a;
}

struct PyFrame {
  int index = 0;
  double timestamp = 0;
  py::object rgb, depth, pose, camera;
  std::string color_path, depth_path;
};

class Dataset {
 public:
  explicit Dataset(std::unique_ptr<FrameSource> src) : src_(std::move(src)) {}
  size_t size() const { return src_->size(); }
  PyFrame frame(long long i) const {
    const long long n = static_cast<long long>(src_->size());
    if (i < 0) i += n;
    if (i < 0 || i >= n) throw py::index_error("frame " + std::to_string(i) + " of " + std::to_string(n));
    RgbdFrame f;
    {
      py::gil_scoped_release nogil;
      f = value_or_throw(src_->frame(static_cast<size_t>(i)));
    }
    PyFrame out;
    out.index = f.index;
    out.timestamp = f.timestamp;
    const ImageU8 rgb8 = to_u8_rgb(f.color);
    py::array_t<uint8_t> rgb({rgb8.height, rgb8.width, rgb8.channels});
    std::copy(rgb8.data.begin(), rgb8.data.end(), rgb.mutable_data());
    out.rgb = rgb;
    py::array_t<float> depth({f.depth_m.height, f.depth_m.width});
    std::copy(f.depth_m.data.begin(), f.depth_m.data.end(), depth.mutable_data());
    out.depth = depth;
    out.pose = f.has_gt_pose ? pose_matrix(f.world_from_cam_gt) : py::none();
    out.camera = camera_dict(src_->camera());
    out.color_path = f.color_path;
    out.depth_path = f.depth_path;
    return out;
  }
  const FrameSource& source() const { return *src_; }

 private:
  std::unique_ptr<FrameSource> src_;
};

}  // namespace

void bind_datasets(py::module_& m) {
  py::class_<PyFrame>(m, "Frame", "one RGB-D frame of a dataset")
      .def_readonly("index", &PyFrame::index)
      .def_readonly("timestamp", &PyFrame::timestamp, "seconds (the frame index / 30 where the dataset has none)")
      .def_readonly("rgb", &PyFrame::rgb, "(H, W, 3) uint8")
      .def_readonly("depth", &PyFrame::depth, "(H, W) float32 metres, 0 = invalid")
      .def_readonly("pose", &PyFrame::pose, "(4, 4) float64 camera-to-world ground truth, or None")
      .def_readonly("camera", &PyFrame::camera, "intrinsics and distortion, as dataset info --json")
      .def_readonly("color_path", &PyFrame::color_path)
      .def_readonly("depth_path", &PyFrame::depth_path)
      .def("__repr__", [](const PyFrame& f) {
        return "<unislam.Frame " + std::to_string(f.index) + " t=" + std::to_string(f.timestamp) + ">";
      });
  py::class_<Dataset>(m, "Dataset", "a dataset folder's frames, read on access")
      .def("__len__", &Dataset::size)
      .def("__getitem__", &Dataset::frame, py::arg("i"))
      .def("__iter__",
           [](py::object self) {
             // A generator over the frames: each read when the loop reaches it.
             py::object get = self.attr("__getitem__");
             return py::module_::import("builtins").attr("map")(get, py::module_::import("builtins").attr("range")(
                                                                        self.attr("__len__")()));
           })
      .def_property_readonly("type", [](const Dataset& d) { return d.source().type_name(); })
      .def_property_readonly("root", [](const Dataset& d) { return d.source().summary().root; })
      .def_property_readonly("camera", [](const Dataset& d) { return camera_dict(d.source().camera()); })
      .def_property_readonly("depth_scale", [](const Dataset& d) { return d.source().depth_scale(); })
      .def_property_readonly("has_ground_truth", [](const Dataset& d) { return d.source().has_ground_truth(); })
      .def(
          "ground_truth",
          [](const Dataset& d) {
            const Trajectory t = ground_truth_trajectory(d.source());
            return py::make_tuple(poses_array(t), timestamps_array(t));
          },
          "the ground-truth poses present, (N, 4, 4), and their frames' timestamps")
      .def("__repr__", [](const Dataset& d) {
        return "<unislam.Dataset " + d.source().type_name() + " " + d.source().summary().root + ", " +
               std::to_string(d.size()) + " frames>";
      });
  m.def(
      "open_dataset",
      [](py::object path, const std::string& type, py::object options) {
        const std::string root = path_string(path, "open_dataset");
        Config cfg;
        for (const auto& s : assignments(options, "options")) {
          if (s.rfind("dataset.", 0) != 0)
            throw py::value_error("options: " + s + ": open_dataset takes dataset.* keys only (e.g. dataset.stride)");
          ok_or_throw(cfg.set_from_string(s, "options"));
        }
        DatasetOptions dopt;
        dopt.prefetch_frames = 0;
        ok_or_throw(apply_dataset_config(cfg, &dopt));
        std::unique_ptr<FrameSource> src;
        {
          py::gil_scoped_release nogil;
          src = value_or_throw(open_dataset(root, type, dopt));
        }
        return Dataset(std::move(src));
      },
      py::arg("path"), py::arg("type") = "auto", py::arg("options") = py::none(),
      "Opens a dataset folder: type replica|tum|scannet|synthetic|auto; options: dataset.* keys "
      "({'dataset.stride': 2}, as run --set).");
}

}  // namespace unislam::python
