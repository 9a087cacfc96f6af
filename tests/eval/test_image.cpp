// Image metrics against straightforward reference implementations written here: skimage's SSIM
// as it is written (full-size 2-D Gaussian filtering with scipy's 'reflect' borders, then the
// crop of (win - 1) / 2 pixels), pytorch_msssim's MS-SSIM (direct 2-D valid filtering, padded
// average pooling), and PSNR on hand-computable cases.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/rng.h"
#include "eval/image_metrics.h"

namespace unislam::eval {
namespace {

ImageF random_image(int w, int h, int c, uint64_t seed) {
  Rng rng(seed);
  ImageF img(w, h, c);
  // Smooth structure plus noise, so that SSIM is neither ~0 nor ~1.
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int k = 0; k < c; ++k)
        img.at(x, y, k) = static_cast<float>(0.5 + 0.3 * std::sin(0.2 * x + k) * std::cos(0.15 * y) + 0.1 * rng.uniform());
  return img;
}

ImageF perturbed(const ImageF& a, double noise, uint64_t seed) {
  Rng rng(seed);
  ImageF b = a;
  for (float& v : b.data) v = static_cast<float>(std::clamp(v + noise * rng.normal(), 0.0, 1.0));
  return b;
}

// scipy.ndimage 'reflect': (d c b a | a b c d | d c b a).
int reflect(int i, int n) {
  while (i < 0 || i >= n) i = i < 0 ? -i - 1 : 2 * n - i - 1;
  return i;
}

std::vector<double> gauss(int win, double sigma) {
  std::vector<double> g(win);
  double s = 0;
  for (int i = 0; i < win; ++i) s += g[i] = std::exp(-0.5 * (i - win / 2) * (i - win / 2) / (sigma * sigma));
  for (double& v : g) v /= s;
  return g;
}

using Plane = std::vector<std::vector<double>>;  // [y][x]

Plane channel(const ImageF& img, int c) {
  Plane p(img.height, std::vector<double>(img.width));
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) p[y][x] = img.at(x, y, c);
  return p;
}

// Full-size filtering with reflect borders (skimage) or valid filtering (pytorch), in 2-D.
Plane filter2d(const Plane& p, const std::vector<double>& g, bool valid) {
  const int h = p.size(), w = p[0].size(), r = g.size() / 2;
  const int oh = valid ? h - 2 * r : h, ow = valid ? w - 2 * r : w;
  Plane out(oh, std::vector<double>(ow, 0.0));
  for (int y = 0; y < oh; ++y)
    for (int x = 0; x < ow; ++x) {
      double s = 0;
      for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx) {
          const int sy = valid ? y + r + dy : reflect(y + dy, h), sx = valid ? x + r + dx : reflect(x + dx, w);
          s += g[dy + r] * g[dx + r] * p[sy][sx];
        }
      out[y][x] = s;
    }
  return out;
}

Plane mul(const Plane& a, const Plane& b) {
  Plane o = a;
  for (size_t y = 0; y < a.size(); ++y)
    for (size_t x = 0; x < a[0].size(); ++x) o[y][x] = a[y][x] * b[y][x];
  return o;
}

// (ssim mean, cs mean) of one channel; `crop` pixels dropped from each side of the maps.
std::pair<double, double> ssim_ref(const Plane& x, const Plane& y, bool valid, int crop) {
  const auto g = gauss(11, 1.5);
  const Plane ux = filter2d(x, g, valid), uy = filter2d(y, g, valid);
  const Plane uxx = filter2d(mul(x, x), g, valid), uyy = filter2d(mul(y, y), g, valid), uxy = filter2d(mul(x, y), g, valid);
  const double c1 = 0.01 * 0.01, c2 = 0.03 * 0.03;
  double s = 0, cs = 0;
  size_t n = 0;
  for (size_t i = crop; i + crop < ux.size(); ++i)
    for (size_t j = crop; j + crop < ux[0].size(); ++j) {
      const double vx = uxx[i][j] - ux[i][j] * ux[i][j], vy = uyy[i][j] - uy[i][j] * uy[i][j];
      const double vxy = uxy[i][j] - ux[i][j] * uy[i][j];
      const double c = (2 * vxy + c2) / (vx + vy + c2);
      s += (2 * ux[i][j] * uy[i][j] + c1) / (ux[i][j] * ux[i][j] + uy[i][j] * uy[i][j] + c1) * c;
      cs += c;
      ++n;
    }
  return {s / n, cs / n};
}

// torch avg_pool2d(kernel 2, stride 2, padding = size % 2, count_include_pad = True).
Plane pool_ref(const Plane& p) {
  const int h = p.size(), w = p[0].size(), ph = h % 2, pw = w % 2;
  Plane padded(h + 2 * ph, std::vector<double>(w + 2 * pw, 0.0));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) padded[y + ph][x + pw] = p[y][x];
  const int oh = (h + 2 * ph - 2) / 2 + 1, ow = (w + 2 * pw - 2) / 2 + 1;
  Plane out(oh, std::vector<double>(ow));
  for (int y = 0; y < oh; ++y)
    for (int x = 0; x < ow; ++x)
      out[y][x] = 0.25 * (padded[2 * y][2 * x] + padded[2 * y][2 * x + 1] + padded[2 * y + 1][2 * x] + padded[2 * y + 1][2 * x + 1]);
  return out;
}

double ms_ssim_ref(const ImageF& a, const ImageF& b) {
  const double w[5] = {0.0448, 0.2856, 0.3001, 0.2363, 0.1333};
  double total = 0;
  for (int c = 0; c < a.channels; ++c) {
    Plane x = channel(a, c), y = channel(b, c);
    double v = 1;
    for (int l = 0; l < 5; ++l) {
      const auto [s, cs] = ssim_ref(x, y, true, 0);
      v *= std::pow(std::max(l < 4 ? cs : s, 0.0), w[l]);
      x = pool_ref(x);
      y = pool_ref(y);
    }
    total += v;
  }
  return total / a.channels;
}

TEST(EvalImage, PsnrIsExact) {
  ImageF a(8, 6, 3, 0.5f), b(8, 6, 3, 0.6f);
  auto p = psnr(a, b);
  ASSERT_TRUE(p.ok());
  EXPECT_NEAR(*p, 20.0, 1e-5);  // MSE 0.01 (float 0.1 steps)
  // Masked: the differing pixels are outside the mask -> MSE 0 -> capped at 100 dB.
  ImageF c = a;
  std::vector<uint8_t> mask(a.pixel_count(), 1);
  for (int x = 0; x < 8; ++x) {
    c.at(x, 0, 1) = 1.0f;
    mask[x] = 0;
  }
  EXPECT_EQ(*psnr(a, c, &mask), 100.0);
  auto all = mean_squared_error(a, c);
  EXPECT_NEAR(*all, 8 * 0.25 / (48.0 * 3), 1e-9);
  EXPECT_FALSE(psnr(a, ImageF(8, 5, 3)).ok());  // size mismatch
  std::vector<uint8_t> none(a.pixel_count(), 0);
  EXPECT_FALSE(psnr(a, c, &none).ok());
}

TEST(EvalImage, SsimMatchesSkimageStyleReference) {
  const ImageF a = random_image(37, 29, 3, 1), b = perturbed(a, 0.08, 2);
  auto s = ssim(a, b);
  ASSERT_TRUE(s.ok());
  double ref = 0;
  for (int c = 0; c < 3; ++c) ref += ssim_ref(channel(a, c), channel(b, c), false, 5).first / 3;
  EXPECT_NEAR(*s, ref, 1e-10);
  EXPECT_GT(*s, 0.2);
  EXPECT_LT(*s, 0.95);
  EXPECT_NEAR(*ssim(a, a), 1.0, 1e-12);
  EXPECT_FALSE(ssim(ImageF(10, 30, 1), ImageF(10, 30, 1)).ok());  // smaller than the window
}

TEST(EvalImage, AveragePoolMatchesTorchPadding) {
  const ImageF a = random_image(7, 5, 1, 3);
  const ImageF p = average_pool_2x2(a);
  const Plane ref = pool_ref(channel(a, 0));
  ASSERT_EQ(p.height, static_cast<int>(ref.size()));
  ASSERT_EQ(p.width, static_cast<int>(ref[0].size()));
  for (int y = 0; y < p.height; ++y)
    for (int x = 0; x < p.width; ++x) EXPECT_NEAR(p.at(x, y), ref[y][x], 1e-6);
}

TEST(EvalImage, MsSsimMatchesPytorchStyleReference) {
  const ImageF a = random_image(171, 165, 2, 4), b = perturbed(a, 0.05, 5);
  auto m = ms_ssim(a, b);
  ASSERT_TRUE(m.ok()) << m.status().message();
  // Pooling stores float (as torch on float32 images): agreement to ~1e-6.
  EXPECT_NEAR(*m, ms_ssim_ref(a, b), 2e-6);
  EXPECT_NEAR(*ms_ssim(a, a), 1.0, 1e-9);
  EXPECT_FALSE(ms_ssim(random_image(160, 200, 1, 6), random_image(160, 200, 1, 7)).ok());
}

}  // namespace
}  // namespace unislam::eval
