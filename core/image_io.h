// Image files through OpenCV (PNG/JPEG) and OpenEXR (float maps), behind plain types.
// Readers return a Status naming the file on missing, unreadable or truncated images.
#pragma once

#include <cstdint>
#include <string>

#include "core/image.h"
#include "core/status.h"

namespace unislam {

// The most pixels a PNG or JPEG may have (8192 x 8192); larger sizes in a file's header are an
// error before anything is allocated.
inline constexpr uint64_t kMaxImagePixels = uint64_t{1} << 26;

// 8-bit colour file (JPEG/PNG) as RGB (OpenCV's BGR order is converted).
Result<ImageU8> read_rgb8(const std::string& path);
// 16-bit single-channel PNG (raw depth units).
Result<ImageU16> read_u16(const std::string& path);
// 16-bit depth PNG divided by `depth_scale` (units per metre) into metres; 0 stays 0.
Result<DepthImage> read_depth_png(const std::string& path, double depth_scale);

// Writers; each writes to a temporary file beside `path` then renames (atomic).
Status write_rgb8(const std::string& path, const ImageU8& rgb, int jpeg_quality = 95);
Status write_u16(const std::string& path, const ImageU16& img);
// Metres to 16-bit units (rounded; non-finite, <= 0 or out-of-range depth written as 0).
ImageU16 quantize_depth(const DepthImage& depth_m, double depth_scale);
Status write_depth_png(const std::string& path, const DepthImage& depth_m, double depth_scale);
// Single- or three-channel float OpenEXR (channels Y, or R G B).
Status write_exr(const std::string& path, const ImageF& img);
Result<ImageF> read_exr(const std::string& path);

// A float map (uncertainty, depth) as an 8-bit RGB image with the jet colour map, scaled to
// [lo, hi]; non-finite values map to the low end.
ImageU8 colorize(const ImageF& map, float lo, float hi);

}  // namespace unislam
