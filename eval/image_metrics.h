// Rendering metrics (docs/evaluation.md): PSNR (peak 1; all pixels, or pixels with valid depth),
// SSIM (skimage structural_similarity with gaussian_weights=True, sigma 1.5, 11 taps,
// use_sample_covariance=False, data_range 1: per-channel mean after cropping 5 px from each
// side) and MS-SSIM (pytorch_msssim: 5 scales, valid 11-tap Gaussian, 2x2 average pooling with
// zero padding of odd sizes, relu on cs of the first 4 scales and on the last scale's SSIM).
// LPIPS needs pretrained weights that are not shipped: eval/lpips.h runs a network the user
// converted (`eval render --lpips-model`), otherwise it is reported as unavailable.
#pragma once

#include <stddef.h>  // core/image.h uses size_t without including it

#include <cstdint>
#include <vector>

#include "core/image.h"
#include "core/status.h"

namespace unislam::eval {

// PSNR is capped at 100 dB (MSE floored at 1e-10) so that identical images give a finite value.
constexpr double kPsnrMseFloor = 1e-10;

// Mean squared error over all channel values, or over pixels with mask != 0 when a mask (one
// byte per pixel) is given. Error on size or channel mismatch, or an empty mask.
Result<double> mean_squared_error(const ImageF& a, const ImageF& b, const std::vector<uint8_t>* mask = nullptr);
double psnr_from_mse(double mse);
Result<double> psnr(const ImageF& a, const ImageF& b, const std::vector<uint8_t>* mask = nullptr);

struct SsimParams {
  int window = 11;
  double sigma = 1.5;
  double k1 = 0.01, k2 = 0.03;
  double data_range = 1.0;
};

// Per-channel (SSIM mean, contrast-structure mean) over the valid region (the map of the 11x11
// window positions fully inside the image, which is exactly skimage's cropped region).
struct SsimChannels {
  std::vector<double> ssim, cs;
};
Result<SsimChannels> ssim_channels(const ImageF& a, const ImageF& b, const SsimParams& p = {});
// Mean over channels. Needs both sides >= window.
Result<double> ssim(const ImageF& a, const ImageF& b, const SsimParams& p = {});
// 5-scale MS-SSIM; needs the smaller side > (window - 1) * 16 = 160 (pytorch_msssim's assert).
Result<double> ms_ssim(const ImageF& a, const ImageF& b, const SsimParams& p = {});
// 2x2 average pooling, stride 2, zero padding of one pixel on both sides of an odd dimension,
// padding counted in the average (torch avg_pool2d(count_include_pad=True)).
ImageF average_pool_2x2(const ImageF& img);
// The normalised 1-D Gaussian taps.
std::vector<double> gaussian_taps(int window, double sigma);

}  // namespace unislam::eval
