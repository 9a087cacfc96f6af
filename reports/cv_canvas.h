// OpenCV canvas <-> ImageU8 for the report figures (internal to unislam_reports; the public
// report headers stay free of OpenCV).
#pragma once

#include <opencv2/core.hpp>

#include "core/image.h"

namespace unislam::detail {

// A BGR canvas as an RGB image.
ImageU8 image_from_bgr(const cv::Mat& bgr);
// An RGB image as a BGR canvas (a copy).
cv::Mat bgr_from_image(const ImageU8& img);

}  // namespace unislam::detail
