// Image files through OpenCV (PNG/JPEG) and OpenEXR (float maps), behind plain types.
// Readers return a Status naming the file on missing, unreadable or truncated images.
#pragma once

#include <cstdint>
#include <string>

#include "core/image.h"
#include "core/status.h"

namespace unislam {

// The largest image read_exr allocates, and the most pixels a PNG or JPEG header may claim
// (checked before OpenCV decodes it): sides up to 32768 and 2^26 pixels (64 Mi, 768 MiB as
// three floats), far beyond any frame or render here, so a corrupt or hostile header is an
// error rather than a multi-gigabyte allocation.
inline constexpr int64_t kMaxImageSide = 32768;
inline constexpr int64_t kMaxImagePixels = int64_t{1} << 26;
// read_exr also refuses more pixels than 1024 per byte of the file (deflate, OpenEXR's strongest
// lossless codec, needs more than that).
inline constexpr int64_t kMaxExrPixelsPerFileByte = 1024;

// 8-bit colour file (JPEG/PNG) as RGB (OpenCV's BGR order is converted). A JPEG must hold its
// end-of-image marker (a truncated one is an error); bytes after the marker are ignored.
Result<ImageU8> read_rgb8(const std::string& path);
// 16-bit single-channel PNG (raw depth units); any other type (a 16-bit colour PNG, 8-bit
// grey, grey with alpha) is an error naming what the file holds, never converted.
Result<ImageU16> read_u16(const std::string& path);
// 16-bit depth PNG divided by `depth_scale` (units per metre) into metres; 0 stays 0.
Result<DepthImage> read_depth_png(const std::string& path, double depth_scale);

// Writers; each writes to a temporary file beside `path` then renames (atomic).
Status write_rgb8(const std::string& path, const ImageU8& rgb, int jpeg_quality = 95);
Status write_u16(const std::string& path, const ImageU16& img);
// Metres to 16-bit units (rounded; non-finite, <= 0 or out-of-range depth written as 0).
ImageU16 quantize_depth(const DepthImage& depth_m, double depth_scale);
Status write_depth_png(const std::string& path, const DepthImage& depth_m, double depth_scale);
// Single- or three-channel float OpenEXR (channels Y, or R G B). read_exr refuses a data window
// beyond kMaxImageSide / kMaxImagePixels before allocating.
Status write_exr(const std::string& path, const ImageF& img);
Result<ImageF> read_exr(const std::string& path);

// A float map (uncertainty, depth) as an 8-bit RGB image with the jet colour map, scaled to
// [lo, hi]; non-finite values map to the low end.
ImageU8 colorize(const ImageF& map, float lo, float hi);

}  // namespace unislam
