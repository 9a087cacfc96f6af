// PSNR, SSIM and MS-SSIM: separable valid Gaussian filtering in row blocks (parallel), double
// precision like skimage (float64) for agreement to ~1e-12 in SSIM.
#include "eval/image_metrics.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/parallel.h"

namespace unislam::eval {

namespace {
Status same_shape(const ImageF& a, const ImageF& b) {
  if (a.empty() || b.empty()) return Status::Error("image is empty");
  if (a.width != b.width || a.height != b.height || a.channels != b.channels)
    return Status::Error("images differ in size: " + std::to_string(a.width) + "x" + std::to_string(a.height) + "x" +
                         std::to_string(a.channels) + " vs " + std::to_string(b.width) + "x" +
                         std::to_string(b.height) + "x" + std::to_string(b.channels));
  return Status::Ok();
}
}  // namespace

Result<double> mean_squared_error(const ImageF& a, const ImageF& b, const std::vector<uint8_t>* mask) {
  const Status st = same_shape(a, b);
  if (!st.ok()) return st;
  if (mask && mask->size() != a.pixel_count())
    return Status::Error("depth mask has " + std::to_string(mask->size()) + " pixels, the image " +
                         std::to_string(a.pixel_count()));
  double sum = 0;
  size_t n = 0;
  const int c = a.channels;
  for (size_t p = 0; p < a.pixel_count(); ++p) {
    if (mask && !(*mask)[p]) continue;
    for (int k = 0; k < c; ++k) {
      const double d = static_cast<double>(a.data[p * c + k]) - b.data[p * c + k];
      sum += d * d;
    }
    n += c;
  }
  if (n == 0) return Status::Error("no pixels to compare (empty depth mask)");
  return sum / static_cast<double>(n);
}

double psnr_from_mse(double mse) { return 10.0 * std::log10(1.0 / std::max(mse, kPsnrMseFloor)); }

Result<double> psnr(const ImageF& a, const ImageF& b, const std::vector<uint8_t>* mask) {
  auto m = mean_squared_error(a, b, mask);
  if (!m.ok()) return m.status();
  return psnr_from_mse(*m);
}

std::vector<double> gaussian_taps(int window, double sigma) {
  std::vector<double> g(window);
  double sum = 0;
  for (int i = 0; i < window; ++i) {
    const double x = i - window / 2;
    g[i] = std::exp(-(x * x) / (2 * sigma * sigma));
    sum += g[i];
  }
  for (double& v : g) v /= sum;
  return g;
}

Result<SsimChannels> ssim_channels(const ImageF& a, const ImageF& b, const SsimParams& p) {
  const Status st = same_shape(a, b);
  if (!st.ok()) return st;
  const int win = p.window, w = a.width, h = a.height, nc = a.channels;
  if (win < 1 || win % 2 == 0) return Status::Error("SSIM window must be odd and positive");
  if (w < win || h < win)
    return Status::Error("image " + std::to_string(w) + "x" + std::to_string(h) + " is smaller than the SSIM window " +
                         std::to_string(win));
  const std::vector<double> g = gaussian_taps(win, p.sigma);
  const double c1 = (p.k1 * p.data_range) * (p.k1 * p.data_range);
  const double c2 = (p.k2 * p.data_range) * (p.k2 * p.data_range);
  const int wv = w - win + 1, hv = h - win + 1;
  constexpr int kRows = 64;
  const int64_t chunks = parallel_chunk_count(0, hv, kRows);
  SsimChannels out;
  for (int ch = 0; ch < nc; ++ch) {
    std::vector<double> sum_s(chunks, 0.0), sum_cs(chunks, 0.0);
    parallel_for(0, hv, kRows, [&](int64_t r0, int64_t r1, int64_t chunk) {
      const int rows_in = static_cast<int>(r1 - r0) + win - 1;
      // Horizontal pass of x, y, xx, yy, xy for the input rows this block needs.
      std::vector<double> hb(static_cast<size_t>(5) * rows_in * wv);
      std::vector<double> xr(w), yr(w);
      for (int r = 0; r < rows_in; ++r) {
        const float* ra = a.row(static_cast<int>(r0) + r);
        const float* rb = b.row(static_cast<int>(r0) + r);
        for (int x = 0; x < w; ++x) {
          xr[x] = ra[x * nc + ch];
          yr[x] = rb[x * nc + ch];
        }
        double* hx = &hb[(0 * static_cast<size_t>(rows_in) + r) * wv];
        double* hy = &hb[(1 * static_cast<size_t>(rows_in) + r) * wv];
        double* hxx = &hb[(2 * static_cast<size_t>(rows_in) + r) * wv];
        double* hyy = &hb[(3 * static_cast<size_t>(rows_in) + r) * wv];
        double* hxy = &hb[(4 * static_cast<size_t>(rows_in) + r) * wv];
        for (int j = 0; j < wv; ++j) {
          double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
          for (int k = 0; k < win; ++k) {
            const double xv = xr[j + k], yv = yr[j + k], gk = g[k];
            sx += gk * xv;
            sy += gk * yv;
            sxx += gk * xv * xv;
            syy += gk * yv * yv;
            sxy += gk * xv * yv;
          }
          hx[j] = sx;
          hy[j] = sy;
          hxx[j] = sxx;
          hyy[j] = syy;
          hxy[j] = sxy;
        }
      }
      std::vector<double> m[5];
      for (auto& v : m) v.assign(wv, 0.0);
      double acc_s = 0, acc_cs = 0;
      for (int64_t i = r0; i < r1; ++i) {
        for (auto& v : m) std::fill(v.begin(), v.end(), 0.0);
        const int local = static_cast<int>(i - r0);
        for (int k = 0; k < win; ++k) {
          const double gk = g[k];
          for (int q = 0; q < 5; ++q) {
            const double* src = &hb[(q * static_cast<size_t>(rows_in) + local + k) * wv];
            double* dst = m[q].data();
            for (int j = 0; j < wv; ++j) dst[j] += gk * src[j];
          }
        }
        for (int j = 0; j < wv; ++j) {
          const double ux = m[0][j], uy = m[1][j];
          const double vx = m[2][j] - ux * ux, vy = m[3][j] - uy * uy, vxy = m[4][j] - ux * uy;
          const double cs = (2 * vxy + c2) / (vx + vy + c2);
          acc_cs += cs;
          acc_s += (2 * ux * uy + c1) / (ux * ux + uy * uy + c1) * cs;
        }
      }
      sum_s[chunk] = acc_s;
      sum_cs[chunk] = acc_cs;
    });
    double s = 0, cs = 0;
    for (int64_t c = 0; c < chunks; ++c) {
      s += sum_s[c];
      cs += sum_cs[c];
    }
    const double n = static_cast<double>(wv) * hv;
    out.ssim.push_back(s / n);
    out.cs.push_back(cs / n);
  }
  return out;
}

Result<double> ssim(const ImageF& a, const ImageF& b, const SsimParams& p) {
  auto ch = ssim_channels(a, b, p);
  if (!ch.ok()) return ch.status();
  double s = 0;
  for (double v : ch->ssim) s += v;
  return s / ch->ssim.size();
}

ImageF average_pool_2x2(const ImageF& img) {
  const int pw = img.width % 2, ph = img.height % 2;
  const int ow = (img.width + 2 * pw - 2) / 2 + 1, oh = (img.height + 2 * ph - 2) / 2 + 1;
  ImageF out(ow, oh, img.channels, 0.0f);
  for (int y = 0; y < oh; ++y)
    for (int x = 0; x < ow; ++x)
      for (int c = 0; c < img.channels; ++c) {
        double s = 0;
        for (int dy = 0; dy < 2; ++dy)
          for (int dx = 0; dx < 2; ++dx) {
            const int sx = 2 * x + dx - pw, sy = 2 * y + dy - ph;
            if (sx >= 0 && sy >= 0 && sx < img.width && sy < img.height) s += img.at(sx, sy, c);
          }
        out.at(x, y, c) = static_cast<float>(s / 4.0);
      }
  return out;
}

Result<double> ms_ssim(const ImageF& a, const ImageF& b, const SsimParams& p) {
  const Status st = same_shape(a, b);
  if (!st.ok()) return st;
  static constexpr double kWeights[5] = {0.0448, 0.2856, 0.3001, 0.2363, 0.1333};
  const int min_side = (p.window - 1) * 16;
  if (std::min(a.width, a.height) <= min_side)
    return Status::Error("MS-SSIM needs both image sides > " + std::to_string(min_side) + " (4 downsamplings), got " +
                         std::to_string(a.width) + "x" + std::to_string(a.height));
  ImageF x = a, y = b;
  std::vector<double> value(a.channels, 1.0);
  for (int level = 0; level < 5; ++level) {
    auto ch = ssim_channels(x, y, p);
    if (!ch.ok()) return ch.status();
    for (int c = 0; c < a.channels; ++c) {
      const double term = level < 4 ? ch->cs[c] : ch->ssim[c];
      value[c] *= std::pow(std::max(term, 0.0), kWeights[level]);
    }
    if (level < 4) {
      x = average_pool_2x2(x);
      y = average_pool_2x2(y);
    }
  }
  double s = 0;
  for (double v : value) s += v;
  return s / value.size();
}

}  // namespace unislam::eval
