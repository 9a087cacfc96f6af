// `eval render` as a library function (docs/evaluation.md, Rendering metrics): rendered images
// paired with ground-truth images by frame number, PSNR (all pixels and where the ground truth
// has depth), SSIM and MS-SSIM per frame and their means, and LPIPS when the user gives a model
// file (eval/lpips.h); with the result's JSON and text forms.
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/status.h"
#include "eval/input_file.h"

namespace unislam::eval {

struct RenderEvalInputs {
  // Images (.png, .jpg, .jpeg); the frame number is the last run of digits in the file name,
  // and names containing "depth" (any case) are depth maps (16-bit, 0 invalid).
  std::string gt_dir{}, est_dir{};
  int every = 1;  // frames whose number is a multiple of this
  // An LPIPS feature network in ONNX (eval/lpips.h); empty: LPIPS is reported as unavailable.
  std::string lpips_model{};
};

struct RenderFrameScores {
  long long frame = 0;
  double psnr_db = 0, ssim = 0;
  std::optional<double> psnr_valid_depth_db;  // when the ground truth has a depth map with valid pixels
  std::optional<double> ms_ssim;              // when both sides exceed 160 px
  std::optional<double> lpips;                // when a model was given
};

struct RenderEvalResult {
  std::string gt_dir, est_dir;
  int every = 1;
  std::vector<InputFile> inputs;  // per frame: gt, est (and gt_depth)
  std::vector<RenderFrameScores> frames;
  double psnr_db = 0, ssim = 0;   // means over frames
  std::optional<double> psnr_valid_depth_db, ms_ssim;  // means over the frames that have them
  size_t psnr_valid_depth_frames = 0, ms_ssim_frames = 0;
  std::optional<double> lpips;    // mean over frames, when a model was given
  std::string lpips_status;       // why LPIPS is not reported, or which model computed it
  std::string lpips_model, lpips_model_sha256;  // the model file, when given
  std::vector<int> lpips_channels;              // per layer of the model
};

// Error when a folder cannot be listed, two images claim one frame, a pair's sizes differ, an
// image cannot be read, no frame has a colour image on both sides, or the LPIPS model cannot be
// loaded or run (the message names the file and what was expected).
Result<RenderEvalResult> evaluate_renders(const RenderEvalInputs& in);

// The result file: result_header("render") with the options, means and per-frame scores.
nlohmann::json to_json(const RenderEvalResult& r);
// The text table `unislam eval render` prints.
std::string to_text(const RenderEvalResult& r);

}  // namespace unislam::eval
