// LPIPS with a feature network the user supplies as an ONNX file (docs/evaluation.md, LPIPS),
// run by OpenCV's DNN module; OpenCV stays inside lpips.cpp.
#pragma once

#include <stddef.h>  // core/image.h uses size_t without including it

#include <memory>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/status.h"

namespace unislam::eval {

// LPIPS's normalisation: x / (sqrt(sum_c x^2) + eps), as the reference implementation.
constexpr double kLpipsNormEps = 1e-10;

// The model file's contract: one input, 1 x 3 x H x W, RGB scaled to [-1, 1]; for L >= 1 layers,
// outputs named feat0..feat{L-1} (the feature maps the distance compares, any order in the file)
// and lpips_head0..lpips_head{L-1}, each a 1x1 convolution without bias (or a zero bias) from
// feat{l} to one channel. The heads' weights are the linear weights w_l; the head outputs are
// only used to check that those weights are the ones the file applies.
class LpipsModel {
 public:
  // Error, naming the file and what was expected, when it cannot be read, is not an ONNX model
  // OpenCV can import, or does not have the outputs and heads above.
  static Result<LpipsModel> load(const std::string& path);

  LpipsModel(LpipsModel&&) noexcept;
  LpipsModel& operator=(LpipsModel&&) noexcept;
  ~LpipsModel();

  // sum_l mean_{h,w} sum_c w_lc (n_l(a) - n_l(b))^2, n_l the channel-normalised feature map
  // of layer l. Images are RGB in [0, 1] (ImageF), scaled to [-1, 1] here. Error on a size or
  // channel mismatch, or when the network cannot run on the size (too small for its strides).
  Result<double> distance(const ImageF& a, const ImageF& b);

  const std::string& path() const;
  size_t layers() const;
  std::vector<int> channels() const;  // per layer, the head's input channels

 private:
  struct Impl;
  explicit LpipsModel(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace unislam::eval
