// Keyframe database: stored fraction, distinct valid pixels, exact depth and colour.
#include <gtest/gtest.h>

#include <set>

#include "slam/mapping/keyframe_database.h"

namespace unislam {
namespace {

RgbdFrame make_frame(int w, int h, int index) {
  RgbdFrame f;
  f.index = index;
  f.color = ImageF(w, h, 3);
  f.depth_m = DepthImage(w, h, 1, 0.0f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      // A third of the pixels invalid.
      if ((x + y) % 3 != 0) f.depth_m.at(x, y) = 1.0f + 0.001f * x + 0.01f * y;
      for (int c = 0; c < 3; ++c) f.color.at(x, y, c) = static_cast<float>((x * 7 + y * 3 + c * 50) % 256) / 255.0f;
    }
  return f;
}

TEST(KeyframeDatabase, StoresTheFractionOfValidPixelsExactly) {
  const RgbdFrame f = make_frame(40, 30, 12);
  size_t valid = f.valid_depth_count();
  KeyframeDatabase db(0.1);
  Rng rng(5);
  const int k = db.add(f, SE3d::Identity(), rng);
  ASSERT_EQ(k, 0);
  const Keyframe& kf = db[0];
  EXPECT_EQ(kf.frame_index, 12);
  EXPECT_EQ(kf.pixels.size(), static_cast<size_t>(std::llround(0.1 * valid)));
  std::set<std::pair<int, int>> seen;
  for (const auto& p : kf.pixels) {
    EXPECT_TRUE(seen.insert({p.x, p.y}).second) << "duplicate pixel";
    EXPECT_FLOAT_EQ(p.depth_m, f.depth_m.at(p.x, p.y));
    EXPECT_GT(p.depth_m, 0.0f);
    for (int c = 0; c < 3; ++c) EXPECT_EQ(p.rgb[c], static_cast<int>((p.x * 7 + p.y * 3 + c * 50) % 256));
  }
  EXPECT_EQ(db.find_frame(12), 0);
  EXPECT_EQ(db.find_frame(13), -1);
  EXPECT_GE(db.memory_bytes(), kf.pixels.size() * 12);
}

TEST(KeyframeDatabase, SamplingIsSeededAndCoversTheImage) {
  const RgbdFrame f = make_frame(64, 48, 0);
  KeyframeDatabase a(0.5), b(0.5);
  Rng r1(9), r2(9);
  a.add(f, SE3d::Identity(), r1);
  b.add(f, SE3d::Identity(), r2);
  ASSERT_EQ(a[0].pixels.size(), b[0].pixels.size());
  for (size_t i = 0; i < a[0].pixels.size(); ++i) EXPECT_EQ(a[0].pixels[i].x, b[0].pixels[i].x);
  // Uniform without replacement: each image quadrant holds about a quarter of the samples.
  int q[4] = {0, 0, 0, 0};
  for (const auto& p : a[0].pixels) q[(p.x >= 32) + 2 * (p.y >= 24)]++;
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(q[k], a[0].pixels.size() / 4.0, a[0].pixels.size() * 0.06);
}

TEST(KeyframeDatabase, FrameWithoutDepthStillBecomesAKeyframe) {
  RgbdFrame f = make_frame(8, 8, 3);
  std::fill(f.depth_m.data.begin(), f.depth_m.data.end(), 0.0f);
  KeyframeDatabase db;
  Rng rng(1);
  db.add(f, SE3d::Identity(), rng);
  EXPECT_EQ(db.size(), 1u);
  EXPECT_TRUE(db[0].pixels.empty());
  // Such a keyframe crosses a checkpoint too. Found by fuzz_checkpoint: reading its empty pixel
  // list passed a null pointer to memcpy (undefined behaviour, reported under ci/sanitize.sh).
  db.add(make_frame(8, 8, 4), SE3d::Identity(), rng);
  const std::string bytes = db.serialize();
  KeyframeDatabase back;
  ASSERT_TRUE(back.deserialize(bytes, "keyframes.bin").ok());
  ASSERT_EQ(back.size(), 2u);
  EXPECT_TRUE(back[0].pixels.empty());
  EXPECT_EQ(back[0].frame_index, 3);
  EXPECT_EQ(back[1].pixels.size(), db[1].pixels.size());
  EXPECT_EQ(back.serialize(), bytes);
}

}  // namespace
}  // namespace unislam
