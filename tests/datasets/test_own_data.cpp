// A user's own RGB-D folder (docs/own-data.md): the dataset.* config keys against the options
// they set, frame stride, resize checked by back-projection against the surface the depth was
// made from, EXR depth, and dataset init (cam.json, generated lists, refusals).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/config.h"
#include "datasets/dataset.h"
#include "datasets/dataset_config.h"
#include "datasets/dataset_init.h"
#include "datasets/replica.h"
#include "tests/datasets/fixtures.h"

namespace unislam {
namespace {
using test::Contains;
using test::TempDir;

constexpr int kW = 64, kH = 48;
constexpr double kFx = 50, kFy = 52, kCx = 31.5, kCy = 23.5, kScale = 5000;

PinholeCamera own_camera() {
  PinholeCamera c;
  c.width = kW;
  c.height = kH;
  c.fx = kFx;
  c.fy = kFy;
  c.cx = kCx;
  c.cy = kCy;
  return c;
}

// The plane n . p = 1 in the camera frame (a tilted wall about 1.25 m away), and its depth along
// the ray of pixel (u, v) of `cam`.
const Vec3d kPlaneNormal(0.15, -0.1, 0.8);
double plane_depth(const PinholeCamera& cam, double u, double v) {
  return 1.0 / kPlaneNormal.dot(cam.ray_direction(u, v));
}

// n frames of a TUM-style folder named without "freiburg": rgb/ and depth/ (the plane, or
// depth coded by pixel and frame), rgb.txt / depth.txt at 30 Hz, no cam.json.
void write_own(const std::string& root, int n, bool plane) {
  std::filesystem::create_directories(root + "/rgb");
  std::filesystem::create_directories(root + "/depth");
  std::string rgb = "# colour\n", depth = "# depth\n";
  for (int i = 0; i < n; ++i) {
    char name[64], line[128];
    std::snprintf(name, sizeof(name), "%04d.png", i);
    std::snprintf(line, sizeof(line), "%.6f rgb/%s\n", i / 30.0, name);
    rgb += line;
    std::snprintf(line, sizeof(line), "%.6f depth/%s\n", i / 30.0, name);
    depth += line;
    ASSERT_TRUE(write_rgb8(root + "/rgb/" + name, test::uniform_rgb(kW, kH, i)).ok());
    ImageU16 d = test::coded_depth(kW, kH, i);
    if (plane)
      for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x)
          d.at(x, y) = static_cast<uint16_t>(std::lround(plane_depth(own_camera(), x, y) * kScale));
    ASSERT_TRUE(write_u16(root + "/depth/" + name, d).ok());
  }
  test::write_text(root + "/rgb.txt", rgb);
  test::write_text(root + "/depth.txt", depth);
}

void write_own_cam(const std::string& root) {
  test::write_text(root + "/cam.json", test::cam_json(kW, kH, kFx, kFy, kCx, kCy, kScale));
}

Config parse(const std::string& yaml) {
  auto cfg = Config::parse(yaml, "own.yaml");
  EXPECT_TRUE(cfg.ok()) << cfg.status().message();
  return cfg.ok() ? *cfg : Config{};
}

TEST(DatasetsOwnData, ConfigKeysSetEveryOption) {
  const Config cfg = parse(
      "dataset:\n  width: 640\n  height: 480\n  fx: 600.5\n  fy: 601\n  cx: 319.5\n  cy: 239.5\n  k1: 0.1\n"
      "  k2: -0.2\n  p1: 0.001\n  p2: -0.002\n  k3: 0.05\n  depth_scale: 1000\n  undistort: true\n"
      "  resize_width: 320\n  resize_height: 240\n  crop_edge: 8\n  stride: 3\n  tum_max_time_diff_s: 0.02\n"
      "  tum_first_pose_identity: false\n");
  DatasetOptions opt;
  ASSERT_TRUE(apply_dataset_config(cfg, &opt).ok());
  ASSERT_TRUE(opt.intrinsics.has_value());
  EXPECT_EQ(opt.intrinsics->width, 640);
  EXPECT_EQ(opt.intrinsics->height, 480);
  EXPECT_EQ(opt.intrinsics->fx, 600.5);
  EXPECT_EQ(opt.intrinsics->fy, 601.0);
  EXPECT_EQ(opt.intrinsics->cx, 319.5);
  EXPECT_EQ(opt.intrinsics->cy, 239.5);
  EXPECT_EQ(opt.intrinsics->distortion.k1, 0.1);
  EXPECT_EQ(opt.intrinsics->distortion.k2, -0.2);
  EXPECT_EQ(opt.intrinsics->distortion.p1, 0.001);
  EXPECT_EQ(opt.intrinsics->distortion.p2, -0.002);
  EXPECT_EQ(opt.intrinsics->distortion.k3, 0.05);
  EXPECT_EQ(opt.depth_scale, 1000.0);
  EXPECT_TRUE(opt.undistort);
  EXPECT_EQ(opt.resize_width, 320);
  EXPECT_EQ(opt.resize_height, 240);
  EXPECT_EQ(opt.crop_edge, 8);
  EXPECT_EQ(opt.stride, 3);
  EXPECT_EQ(opt.tum_max_time_diff_s, 0.02);
  EXPECT_FALSE(opt.tum_first_pose_identity);
  // Every key read is known: nothing left for the unknown-key check.
  EXPECT_TRUE(cfg.check_no_unknown_keys().ok()) << cfg.check_no_unknown_keys().message();
  // Every documented key was exercised above.
  EXPECT_EQ(cfg.keys_with_prefix("dataset.").size(), dataset_option_keys().size());
}

TEST(DatasetsOwnData, AbsentKeysKeepTheCallersValues) {
  DatasetOptions opt;
  opt.tum_max_time_diff_s = 0.05;
  ASSERT_TRUE(apply_dataset_config(parse("tracking:\n  iterations: 3\n"), &opt).ok());
  EXPECT_FALSE(opt.intrinsics.has_value());
  EXPECT_FALSE(opt.depth_scale.has_value());
  EXPECT_EQ(opt.tum_max_time_diff_s, 0.05);
  EXPECT_EQ(opt.stride, 1);
}

TEST(DatasetsOwnData, ConfigErrorsNameKeyFileAndExpectation) {
  auto error = [](const std::string& yaml) {
    DatasetOptions opt;
    auto cfg = Config::parse(yaml, "own.yaml");
    EXPECT_TRUE(cfg.ok());
    return apply_dataset_config(*cfg, &opt).message();
  };
  EXPECT_EQ(error("dataset:\n  strid: 2\n"),
            "own.yaml:2: unknown key 'dataset.strid' (expected one of dataset.width, dataset.height, dataset.fx, "
            "dataset.fy, dataset.cx, dataset.cy, dataset.k1, dataset.k2, dataset.p1, dataset.p2, dataset.k3, "
            "dataset.depth_scale, dataset.undistort, dataset.resize_width, dataset.resize_height, dataset.crop_edge, "
            "dataset.stride, dataset.tum_max_time_diff_s, dataset.tum_first_pose_identity)");
  EXPECT_EQ(error("dataset:\n  stride: 0\n"), "own.yaml:2: key 'dataset.stride' expected an integer >= 1 (1 = every frame), got '0'");
  EXPECT_EQ(error("dataset:\n  depth_scale: -5\n"),
            "own.yaml:2: key 'dataset.depth_scale' expected a positive number of raw units per metre, got '-5'");
  EXPECT_TRUE(Contains(error("dataset:\n  depth_scale: .inf\n"), "own.yaml:2"));
  EXPECT_TRUE(Contains(error("dataset:\n  depth_scale: .inf\n"), "dataset.depth_scale"));
  EXPECT_EQ(error("dataset:\n  fx: 500\n  fy: 500\n"),
            "own.yaml:2: key 'dataset.fx' needs 'dataset.width' as well (dataset.width, height, fx, fy, cx and cy go "
            "together)");
  EXPECT_EQ(error("dataset:\n  k1: 0.1\n"),
            "own.yaml:2: key 'dataset.k1' needs the intrinsics keys dataset.width, height, fx, fy, cx and cy");
  EXPECT_EQ(error("dataset:\n  width: 64\n  height: 48\n  fx: 0\n  fy: 5\n  cx: 1\n  cy: 1\n"),
            "own.yaml:4: key 'dataset.fx' expected a positive focal length in pixels, got '0'");
  EXPECT_EQ(error("dataset:\n  resize_width: 32\n"),
            "own.yaml:2: dataset.resize_width and dataset.resize_height go together (both > 0, or both 0 for the "
            "native size)");
}

TEST(DatasetsOwnData, FolderWithoutFreiburgOpensWithCamJson) {
  TempDir dir("my_recording");
  write_own(dir.path(), 3, false);
  auto none = open_dataset(dir.path(), "auto");
  ASSERT_FALSE(none.ok());
  EXPECT_TRUE(Contains(none.status().message(), "expected a cam.json beside rgb.txt"));
  write_own_cam(dir.path());
  auto src = open_dataset(dir.path(), "auto");
  ASSERT_TRUE(src.ok()) << src.status().message();
  EXPECT_EQ((*src)->type_name(), "tum");
  EXPECT_EQ((*src)->camera().fx, kFx);
  EXPECT_EQ((*src)->camera().cy, kCy);
  EXPECT_EQ((*src)->summary().intrinsics_source, dir.file("cam.json"));
  EXPECT_EQ((*src)->depth_scale(), kScale);
}

TEST(DatasetsOwnData, StrideKeepsEveryNthFrameWithItsTimestampAndPixels) {
  TempDir dir("my_recording");
  write_own(dir.path(), 7, false);
  write_own_cam(dir.path());
  DatasetOptions opt;
  opt.stride = 3;
  auto src = open_dataset(dir.path(), "tum", opt);
  ASSERT_TRUE(src.ok()) << src.status().message();
  ASSERT_EQ((*src)->size(), 3u);  // frames 0, 3, 6
  EXPECT_EQ((*src)->summary().strided_frames, 4u);
  for (size_t i = 0; i < 3; ++i) {
    const int original = static_cast<int>(3 * i);
    EXPECT_NEAR((*src)->timestamp(i), original / 30.0, 1e-6);
    auto f = (*src)->frame(i);
    ASSERT_TRUE(f.ok()) << f.status().message();
    EXPECT_EQ(f->index, static_cast<int>(i));
    EXPECT_FLOAT_EQ(f->depth_m.at(5, 4), test::raw_depth_value(5, 4, original) / kScale);
  }
  // With max_frames, the stride applies first.
  opt.max_frames = 2;
  auto two = open_dataset(dir.path(), "tum", opt);
  ASSERT_TRUE(two.ok());
  ASSERT_EQ((*two)->size(), 2u);
  EXPECT_NEAR((*two)->timestamp(1), 3 / 30.0, 1e-6);
}

// Resize to half and crop: every pixel back-projected with the returned intrinsics lands on the
// plane the original depth was made from, within the depth change of one original pixel (depth
// is resampled nearest, so the ray and its depth may come from neighbouring pixels).
TEST(DatasetsOwnData, ResizedAndCroppedPointsLieOnTheOriginalSurface) {
  TempDir dir("my_recording");
  write_own(dir.path(), 1, true);
  write_own_cam(dir.path());
  DatasetOptions opt;
  opt.resize_width = kW / 2;
  opt.resize_height = kH / 2;
  opt.crop_edge = 2;
  auto src = open_dataset(dir.path(), "tum", opt);
  ASSERT_TRUE(src.ok()) << src.status().message();
  const PinholeCamera& cam = (*src)->camera();
  EXPECT_EQ(cam.width, kW / 2 - 4);
  EXPECT_EQ(cam.height, kH / 2 - 4);
  auto f = (*src)->frame(0);
  ASSERT_TRUE(f.ok()) << f.status().message();
  const PinholeCamera native = own_camera();
  // The largest depth change between neighbouring original pixels (plus the 16-bit rounding).
  double step = 0;
  for (int y = 0; y + 1 < kH; ++y)
    for (int x = 0; x + 1 < kW; ++x)
      step = std::max({step, std::abs(plane_depth(native, x + 1, y) - plane_depth(native, x, y)),
                       std::abs(plane_depth(native, x, y + 1) - plane_depth(native, x, y))});
  const double tol = 1.5 * step + 1.0 / kScale;
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      const double d = f->depth_m.at(u, v);
      ASSERT_GT(d, 0);
      const Vec3d p = cam.unproject(u, v, d);
      // Where that point is in the original image, and the plane's depth there.
      const auto uv = native.project(p);
      ASSERT_TRUE(uv.has_value());
      EXPECT_NEAR(uv->x(), 2 * (u + 2) + 0.5, 1e-9);  // the ray itself: scale 2, crop 2, centres
      EXPECT_NEAR(uv->y(), 2 * (v + 2) + 0.5, 1e-9);
      EXPECT_NEAR(p.z(), plane_depth(native, uv->x(), uv->y()), tol) << u << "," << v;
    }
}

TEST(DatasetsOwnData, ExrDepthInRawUnitsWithInvalidValuesAsZero) {
  TempDir dir("my_recording");
  write_own(dir.path(), 2, false);
  ImageF depth(kW, kH, 1);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) depth.at(x, y) = 0.5f + 0.01f * x + 0.02f * y;
  depth.at(3, 2) = std::nanf("");
  depth.at(4, 2) = -1.0f;
  depth.at(5, 2) = std::numeric_limits<float>::infinity();
  ASSERT_TRUE(write_exr(dir.file("depth/0000.exr"), depth).ok());
  ASSERT_TRUE(write_exr(dir.file("depth/0001.exr"), depth).ok());
  test::write_text(dir.file("depth.txt"), "0.000000 depth/0000.exr\n0.033333 depth/0001.exr\n");
  test::write_text(dir.file("cam.json"), test::cam_json(kW, kH, kFx, kFy, kCx, kCy, 1.0));  // metres
  auto src = open_dataset(dir.path(), "tum");
  ASSERT_TRUE(src.ok()) << src.status().message();
  auto f = (*src)->frame(1);
  ASSERT_TRUE(f.ok()) << f.status().message();
  EXPECT_FLOAT_EQ(f->depth_m.at(10, 7), 0.5f + 0.01f * 10 + 0.02f * 7);
  EXPECT_EQ(f->depth_m.at(3, 2), 0.0f);
  EXPECT_EQ(f->depth_m.at(4, 2), 0.0f);
  EXPECT_EQ(f->depth_m.at(5, 2), 0.0f);
  // A three-channel EXR is not a depth map.
  ImageF rgb(kW, kH, 3, 1.0f);
  ASSERT_TRUE(write_exr(dir.file("depth/0001.exr"), rgb).ok());
  auto bad = (*src)->frame(1);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().message(),
            dir.file("depth/0001.exr") + ": depth EXR has 3 channels, expected 1 (channel Y, depth in raw units)");
}

TEST(DatasetsOwnData, DepthSizeDifferentFromCamJsonNamesBothFiles) {
  TempDir dir("my_recording");
  write_own(dir.path(), 1, false);
  test::write_text(dir.file("cam.json"), test::cam_json(kW + 2, kH, kFx, kFy, kCx, kCy, kScale));
  auto src = open_dataset(dir.path(), "tum");
  ASSERT_TRUE(src.ok()) << src.status().message();
  auto f = (*src)->frame(0);
  ASSERT_FALSE(f.ok());
  EXPECT_EQ(f.status().message(), dir.file("depth/0000.png") + ": depth image is 64x48, expected 66x48 (width and "
                                                               "height of " + dir.file("cam.json") + ")");
}

DatasetInitOptions init_options(const std::string& root) {
  DatasetInitOptions o;
  o.root = root;
  o.camera.fx = kFx;
  o.camera.fy = kFy;
  o.camera.cx = kCx;
  o.camera.cy = kCy;
  o.camera.distortion = {0.1, -0.05, 0.001, 0.002, 0.01};
  o.depth_scale = 1000;
  return o;
}

TEST(DatasetsOwnData, InitWritesCamJsonTheLoaderReadsBack) {
  TempDir dir("my_recording");
  write_own(dir.path(), 2, false);
  auto r = init_dataset(init_options(dir.path()));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_FALSE(r->wrote_lists);  // rgb.txt and depth.txt were there
  EXPECT_EQ(r->frames, 2u);
  EXPECT_EQ(r->first_depth, dir.file("depth/0000.png"));
  auto cam = read_cam_json(dir.file("cam.json"));
  ASSERT_TRUE(cam.ok()) << cam.status().message();
  EXPECT_EQ(cam->camera.width, kW);  // from the first depth image
  EXPECT_EQ(cam->camera.height, kH);
  EXPECT_EQ(cam->camera.fx, kFx);
  EXPECT_EQ(cam->camera.cy, kCy);
  EXPECT_EQ(cam->camera.distortion.k1, 0.1);
  EXPECT_EQ(cam->camera.distortion.p2, 0.002);
  EXPECT_EQ(cam->camera.distortion.k3, 0.01);
  EXPECT_EQ(cam->depth_scale, 1000.0);
  EXPECT_TRUE(cam->unknown_keys.empty());
  // Refused without force (the file unchanged), replaced with it.
  const std::string before = read_file(dir.file("cam.json")).value();
  DatasetInitOptions again = init_options(dir.path());
  again.depth_scale = 5000;
  auto refused = init_dataset(again);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().message(), dir.file("cam.json") + ": already exists (pass --force to overwrite it)");
  EXPECT_EQ(read_file(dir.file("cam.json")).value(), before);
  again.force = true;
  ASSERT_TRUE(init_dataset(again).ok());
  EXPECT_EQ(read_cam_json(dir.file("cam.json"))->depth_scale, 5000.0);
}

TEST(DatasetsOwnData, InitListsImagesInNameOrderWhenTheListsAreMissing) {
  TempDir dir("my_recording");
  write_own(dir.path(), 3, false);
  std::filesystem::remove(dir.file("rgb.txt"));
  std::filesystem::remove(dir.file("depth.txt"));
  DatasetInitOptions o = init_options(dir.path());
  o.fps = 10;
  auto r = init_dataset(o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(r->wrote_lists);
  auto src = open_dataset(dir.path(), "auto");
  ASSERT_TRUE(src.ok()) << src.status().message();
  ASSERT_EQ((*src)->size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR((*src)->timestamp(i), i / 10.0, 1e-9);
    auto f = (*src)->frame(i);
    ASSERT_TRUE(f.ok()) << f.status().message();
    char name[32];
    std::snprintf(name, sizeof(name), "%04zu.png", i);
    EXPECT_EQ(f->color_path, dir.file("rgb/" + std::string(name)));
    EXPECT_EQ(f->depth_path, dir.file("depth/" + std::string(name)));
  }
}

TEST(DatasetsOwnData, InitRefusesBadInputAndWritesNothing) {
  TempDir dir("my_recording");
  write_own(dir.path(), 2, false);
  auto error = [&](DatasetInitOptions o) {
    auto r = init_dataset(o);
    EXPECT_FALSE(std::filesystem::exists(dir.file("cam.json")));
    return r.ok() ? std::string("ok") : r.status().message();
  };
  DatasetInitOptions o = init_options(dir.path());
  o.camera.fx = std::numeric_limits<double>::infinity();
  EXPECT_EQ(error(o), "option --fx: expected a positive finite number, got inf");
  o = init_options(dir.path());
  o.depth_scale = 0;
  EXPECT_EQ(error(o), "option --depth-scale: expected a positive finite number, got 0");
  o = init_options(dir.path());
  o.camera.distortion.k2 = std::nan("");
  EXPECT_EQ(error(o), "option --k2: expected a finite number, got nan");
  o = init_options(dir.path());
  o.camera.width = kW;
  o.camera.height = kH + 1;
  EXPECT_EQ(error(o), dir.file("depth/0000.png") + ": depth image is 64x48, expected 64x49 (--width and --height)");
  o.camera.height = 0;
  EXPECT_TRUE(Contains(error(o), "options --width and --height: expected both in [1, 100000] pixels"));
  std::filesystem::remove(dir.file("depth.txt"));
  EXPECT_EQ(error(init_options(dir.path())),
            dir.file("depth.txt") + ": file not found (rgb.txt exists; expected both lists, or neither and the "
                                    "folders rgb/ and depth/)");
  std::filesystem::remove(dir.file("rgb.txt"));
  std::filesystem::remove(dir.file("depth/0001.png"));
  EXPECT_EQ(error(init_options(dir.path())),
            dir.path() + ": rgb/ holds 2 images but depth/ holds 1 (expected one depth image per colour image, "
                         "paired in name order; with other timestamps write rgb.txt and depth.txt, "
                         "docs/own-data.md)");
  std::filesystem::remove_all(dir.file("depth"));
  EXPECT_TRUE(Contains(error(init_options(dir.path())), dir.file("depth") + ": folder not found"));
  EXPECT_FALSE(std::filesystem::exists(dir.file("rgb.txt")));
}

}  // namespace
}  // namespace unislam
