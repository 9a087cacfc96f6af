// LPIPS distance from a user-supplied ONNX feature network, run with OpenCV's DNN module.
// OpenCV 4.6 imports a plain feature network (conv, relu, pooling, per-channel constants of
// shape 3x1x1) reliably but not the reductions and broadcast divisions of LPIPS's own head, so
// the network stops at the feature maps and this file does the normalisation, the weighted
// squared difference and the averages.
#include "eval/lpips.h"

#include <cmath>
#include <filesystem>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/dnn.hpp>
#include <regex>

namespace unislam::eval {

namespace {

std::string feat_name(size_t l) { return "feat" + std::to_string(l); }
std::string head_name(size_t l) { return "lpips_head" + std::to_string(l); }

// OpenCV's descriptions span lines quoted with '>'; one line, without the quoting, at most 300
// characters.
std::string short_message(const cv::Exception& e) {
  const std::string& in = e.err.empty() ? std::string(e.what()) : e.err;
  std::string s;
  bool line_start = true;
  for (char c : in) {
    const bool quote = line_start && c == '>';
    line_start = c == '\n' || (line_start && (c == ' ' || quote));
    if (c == '\n' || quote) c = ' ';
    if (c == ' ' && (s.empty() || s.back() == ' ')) continue;
    s += c;
  }
  while (!s.empty() && s.back() == ' ') s.pop_back();
  if (s.size() > 300) s = s.substr(0, 297) + "...";
  return s;
}

std::string shape_text(const cv::Mat& m) {
  std::string s;
  for (int i = 0; i < m.dims; ++i) s += (i ? "x" : "") + std::to_string(m.size[i]);
  return s.empty() ? "empty" : s;
}

// Silences OpenCV's own error log while it imports a file whose errors we report ourselves.
class QuietOpenCvLog {
 public:
  QuietOpenCvLog() : previous_(cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT)) {}
  ~QuietOpenCvLog() { cv::utils::logging::setLogLevel(previous_); }

 private:
  cv::utils::logging::LogLevel previous_;
};

}  // namespace

struct LpipsModel::Impl {
  std::string path;
  cv::dnn::Net net;
  std::vector<std::vector<float>> weights;  // per layer, w_l (one per channel)
  std::vector<std::string> out_names;       // feat0.., then lpips_head0..
};

LpipsModel::LpipsModel(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
LpipsModel::LpipsModel(LpipsModel&&) noexcept = default;
LpipsModel& LpipsModel::operator=(LpipsModel&&) noexcept = default;
LpipsModel::~LpipsModel() = default;

const std::string& LpipsModel::path() const { return impl_->path; }
size_t LpipsModel::layers() const { return impl_->weights.size(); }
std::vector<int> LpipsModel::channels() const {
  std::vector<int> c;
  for (const auto& w : impl_->weights) c.push_back(static_cast<int>(w.size()));
  return c;
}

Result<LpipsModel> LpipsModel::load(const std::string& path) {
  const std::string expected =
      " (expected an ONNX feature network with outputs feat0.. and lpips_head0.., see docs/evaluation.md)";
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return Status::Error(path + ": no such file" + expected);
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  try {
    QuietOpenCvLog quiet;
    impl->net = cv::dnn::readNetFromONNX(path);
  } catch (const cv::Exception& e) {
    return Status::Error(path + ": OpenCV cannot import it as an ONNX model: " + short_message(e) + expected);
  }
  cv::dnn::Net& net = impl->net;
  if (net.empty()) return Status::Error(path + ": the ONNX model has no layers" + expected);

  // Every output must be feat<l> or lpips_head<l>, both for l = 0..L-1.
  std::vector<std::string> outputs = net.getUnconnectedOutLayersNames();
  std::string listed;
  for (const auto& o : outputs) listed += (listed.empty() ? "" : ", ") + o;
  const std::string has = "; the model's outputs are: " + listed;
  size_t layers = 0;
  while (net.getLayerId(feat_name(layers)) >= 0) ++layers;
  if (layers == 0) return Status::Error(path + ": no output named feat0" + expected + has);
  static const std::regex ours("(feat|lpips_head)([0-9]+)");
  for (const auto& o : outputs) {
    std::smatch m;
    if (!std::regex_match(o, m, ours))
      return Status::Error(path + ": unexpected output '" + o + "'" + expected + has);
    if (std::stoull(m[2].str()) >= layers)
      return Status::Error(path + ": output '" + o + "' but no output " + feat_name(layers) +
                           " (the feature outputs must be numbered from 0 without gaps)" + has);
  }
  for (size_t l = 0; l < layers; ++l) {
    const std::string head = head_name(l);
    int id = net.getLayerId(head);
    if (id < 0) return Status::Error(path + ": " + feat_name(l) + " has no head: no output named " + head + expected + has);
    // The output is an Identity layer on top of the convolution that computes it.
    cv::Ptr<cv::dnn::Layer> layer = net.getLayer(id);
    for (int hop = 0; hop < 4 && layer->type != "Convolution"; ++hop) {
      const auto inputs = net.getLayerInputs(net.getLayerId(layer->name));
      if (inputs.size() != 1) break;
      layer = inputs[0];
    }
    if (layer->type != "Convolution" || layer->blobs.empty())
      return Status::Error(path + ": " + head + " is not computed by a convolution (it is " + layer->type +
                           "); expected a 1x1 convolution without bias from " + feat_name(l) + " to one channel");
    const cv::Mat& w = layer->blobs[0];
    if (w.dims != 4 || w.size[0] != 1 || w.size[2] != 1 || w.size[3] != 1 || w.type() != CV_32F)
      return Status::Error(path + ": " + head + " has weights of shape " + shape_text(w) +
                           "; expected 1xCx1x1 floats (a 1x1 convolution to one channel)");
    for (size_t b = 1; b < layer->blobs.size(); ++b) {
      const cv::Mat& bias = layer->blobs[b];
      if (bias.type() == CV_32F && cv::countNonZero(bias.reshape(1, 1)) != 0)
        return Status::Error(path + ": " + head + " has a non-zero bias; LPIPS's heads have none");
    }
    const float* p = w.ptr<float>();
    impl->weights.emplace_back(p, p + w.size[1]);
  }
  for (size_t l = 0; l < layers; ++l) impl->out_names.push_back(feat_name(l));
  for (size_t l = 0; l < layers; ++l) impl->out_names.push_back(head_name(l));
  return LpipsModel(std::move(impl));
}

Result<double> LpipsModel::distance(const ImageF& a, const ImageF& b) {
  const std::string& path = impl_->path;
  if (a.channels != 3 || b.channels != 3) return Status::Error("LPIPS needs RGB images (3 channels)");
  if (a.width != b.width || a.height != b.height)
    return Status::Error("LPIPS needs images of one size, got " + std::to_string(a.width) + "x" +
                         std::to_string(a.height) + " and " + std::to_string(b.width) + "x" + std::to_string(b.height));
  const size_t layers = impl_->weights.size();
  std::vector<std::vector<cv::Mat>> feats(2);
  const ImageF* images[2] = {&a, &b};
  for (int side = 0; side < 2; ++side) {
    const ImageF& img = *images[side];
    const int shape[4] = {1, 3, img.height, img.width};
    cv::Mat blob(4, shape, CV_32F);
    float* dst = blob.ptr<float>();
    const size_t plane = img.pixel_count();
    for (size_t i = 0; i < plane; ++i)
      for (int c = 0; c < 3; ++c) dst[c * plane + i] = img.data[i * 3 + c] * 2.0f - 1.0f;  // [0,1] -> [-1,1]
    try {
      QuietOpenCvLog quiet;
      impl_->net.setInput(blob);
      impl_->net.forward(feats[side], impl_->out_names);
    } catch (const cv::Exception& e) {
      return Status::Error(path + ": the network cannot run on a " + std::to_string(img.width) + "x" +
                           std::to_string(img.height) + " image (too small for its strides and pooling?): " +
                           short_message(e));
    }
  }
  double total = 0;
  for (size_t l = 0; l < layers; ++l) {
    const std::vector<float>& w = impl_->weights[l];
    const int channels = static_cast<int>(w.size());
    const cv::Mat* f[2] = {&feats[0][l], &feats[1][l]};
    const cv::Mat* h[2] = {&feats[0][layers + l], &feats[1][layers + l]};
    const cv::Mat& f0 = *f[0];
    if (f0.dims != 4 || f0.size[0] != 1 || f0.size[1] != channels || !f0.isContinuous() || f0.type() != CV_32F)
      return Status::Error(path + ": " + feat_name(l) + " is " + shape_text(f0) + "; expected 1x" +
                           std::to_string(channels) + "xHxW floats (the channels of " + head_name(l) + ")");
    const size_t plane = static_cast<size_t>(f0.size[2]) * f0.size[3];
    if (plane == 0) return Status::Error(path + ": " + feat_name(l) + " is empty for this image size");
    for (int side = 0; side < 2; ++side) {
      const cv::Mat& hm = *h[side];
      if (hm.dims != 4 || hm.size[0] != 1 || hm.size[1] != 1 || hm.size[2] != f0.size[2] || hm.size[3] != f0.size[3] ||
          hm.type() != CV_32F)
        return Status::Error(path + ": " + head_name(l) + " is " + shape_text(hm) + "; expected 1x1x" +
                             std::to_string(f0.size[2]) + "x" + std::to_string(f0.size[3]));
      // The head's output must be sum_c w_c feat_c: otherwise the weights read from the file are
      // not the ones it applies to feat<l> (a head on another tensor, or weights OpenCV changed).
      const float* fp = f[side]->ptr<float>();
      const float* hp = hm.ptr<float>();
      for (size_t i = 0; i < plane; ++i) {
        double s = 0, mag = 0;
        for (int c = 0; c < channels; ++c) {
          const double t = static_cast<double>(w[c]) * fp[c * plane + i];
          s += t;
          mag += std::abs(t);
        }
        if (std::abs(s - hp[i]) > 1e-4 * mag + 1e-6)
          return Status::Error(path + ": " + head_name(l) + " is not the 1x1 convolution of " + feat_name(l) +
                               " with its weights (at pixel " + std::to_string(i) + ": " + std::to_string(hp[i]) +
                               " vs " + std::to_string(s) + ")");
      }
    }
    const float* p0 = f[0]->ptr<float>();
    const float* p1 = f[1]->ptr<float>();
    double layer_sum = 0;
    for (size_t i = 0; i < plane; ++i) {
      double n0 = 0, n1 = 0;
      for (int c = 0; c < channels; ++c) {
        n0 += static_cast<double>(p0[c * plane + i]) * p0[c * plane + i];
        n1 += static_cast<double>(p1[c * plane + i]) * p1[c * plane + i];
      }
      const double s0 = 1.0 / (std::sqrt(n0) + kLpipsNormEps), s1 = 1.0 / (std::sqrt(n1) + kLpipsNormEps);
      double d = 0;
      for (int c = 0; c < channels; ++c) {
        const double diff = p0[c * plane + i] * s0 - p1[c * plane + i] * s1;
        d += w[c] * diff * diff;
      }
      layer_sum += d;
    }
    total += layer_sum / static_cast<double>(plane);
  }
  return total;
}

}  // namespace unislam::eval
