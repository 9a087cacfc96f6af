// psnr, ssim and ms_ssim on numpy images (eval/image_metrics.h), the per-frame scores of
// `eval render`. uint8 images are scaled by 1/255 as `eval render` reads its files; float images
// are taken as values in [0, 1]. (H, W, C) or (H, W).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <algorithm>

#include "core/frame.h"
#include "core/image.h"
#include "core/status.h"
#include "eval/image_metrics.h"
#include "python/bindings.h"
#include "python/convert.h"

namespace unislam::python {
namespace {

ImageF image_argument(py::handle x, const char* what) {
  py::array a = py::array::ensure(x);
  if (!a || (a.ndim() != 2 && a.ndim() != 3))
    throw py::value_error(std::string(what) + ": expected an (H, W, C) or (H, W) array");
  const int h = static_cast<int>(a.shape(0)), w = static_cast<int>(a.shape(1));
  const int c = a.ndim() == 3 ? static_cast<int>(a.shape(2)) : 1;
  if (a.dtype().kind() == 'u' && a.dtype().itemsize() == 1) {
    auto u = py::array_t<uint8_t, py::array::c_style | py::array::forcecast>::ensure(a);
    ImageU8 img(w, h, c);
    std::copy(u.data(), u.data() + u.size(), img.data.begin());
    return to_float_rgb(img);
  }
  if (a.dtype().kind() != 'f') throw py::value_error(std::string(what) + ": expected a uint8 or float array");
  auto f = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(a);
  ImageF img(w, h, c);
  std::copy(f.data(), f.data() + f.size(), img.data.begin());
  return img;
}

template <class Fn>
double score(py::handle a, py::handle b, Fn fn) {
  const ImageF x = image_argument(a, "a"), y = image_argument(b, "b");
  py::gil_scoped_release nogil;
  return value_or_throw(fn(x, y));
}

}  // namespace

void bind_images(py::module_& m) {
  using py::arg;
  m.def(
      "psnr",
      [](py::object a, py::object b, py::object mask) {
        if (mask.is_none()) return score(a, b, [](const ImageF& x, const ImageF& y) { return eval::psnr(x, y); });
        auto k = py::array_t<uint8_t, py::array::c_style | py::array::forcecast>::ensure(
            py::array::ensure(mask).attr("__ne__")(0).attr("astype")("uint8"));
        if (!k || k.ndim() != 2) throw py::value_error("mask: expected an (H, W) array");
        std::vector<uint8_t> bytes(k.data(), k.data() + k.size());
        return score(a, b, [&bytes](const ImageF& x, const ImageF& y) { return eval::psnr(x, y, &bytes); });
      },
      arg("a"), arg("b"), arg("mask") = py::none(),
      "PSNR in dB (peak 1, capped at 100), over the pixels where mask is true when given");
  m.def(
      "ssim",
      [](py::object a, py::object b) {
        return score(a, b, [](const ImageF& x, const ImageF& y) { return eval::ssim(x, y); });
      },
      arg("a"), arg("b"), "SSIM (11-tap Gaussian, sigma 1.5), the mean over channels");
  m.def(
      "ms_ssim",
      [](py::object a, py::object b) {
        return score(a, b, [](const ImageF& x, const ImageF& y) { return eval::ms_ssim(x, y); });
      },
      arg("a"), arg("b"), "5-scale MS-SSIM; both sides must exceed 160 px");
}

}  // namespace unislam::python
