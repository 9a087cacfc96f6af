// The moving-object mask (slam/mapping/moving_mask.h) on the analytic room: a field fitted to
// three views at their true poses; a frame of the first view whose depth inside a square is set
// nearer than the wall (an object in space the map holds as empty) has exactly that square (and
// its one-block border) left out, the same frame with the square set beyond the wall and the
// unchanged frame have almost nothing left out; keyframes never store an excluded pixel.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "core/rng.h"
#include "slam/mapping/keyframe_database.h"
#include "slam/mapping/moving_mask.h"
#include "tests/support/analytic_room.h"

namespace unislam {
namespace {

using field::SceneField;

constexpr int kX0 = 24, kX1 = 40, kY0 = 16, kY1 = 28;  // the square [kX0, kX1) x [kY0, kY1)
constexpr double kMarginM = 0.2, kEmptySdfM = 0.03;

bool in_square(int x, int y, int border) {
  return x >= kX0 - border && x < kX1 + border && y >= kY0 - border && y < kY1 + border;
}

// The first view with the square's depth scaled by `factor` (its colour unchanged).
RgbdFrame with_square(const RgbdFrame& frame, double factor) {
  RgbdFrame f = frame;
  for (int y = kY0; y < kY1; ++y)
    for (int x = kX0; x < kX1; ++x) f.depth_m.at(x, y) = static_cast<float>(factor * f.depth_m.at(x, y));
  return f;
}

// The share of pixels outside the square grown by `border` that the mask leaves out.
double excluded_outside(const MovingMask& m, int width, int height, int border) {
  int64_t outside = 0, excluded = 0;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      if (in_square(x, y, border)) continue;
      ++outside;
      excluded += m.excluded[static_cast<size_t>(y) * width + x];
    }
  return static_cast<double>(excluded) / static_cast<double>(outside);
}

class MovingMaskOnRoom : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    test::fit_room_views(cam_, &frames_, &field_);
  }
  static void TearDownTestSuite() {
    field_.reset();
    frames_.clear();
  }
  static MovingMask mask_of(const RgbdFrame& f) {
    render::Renderer<float> renderer;
    return moving_object_mask(*field_, renderer, cam_, f, test::room_view(0), kMarginM, kEmptySdfM);
  }
  static inline const PinholeCamera cam_ = test::room_camera();
  static inline std::vector<RgbdFrame> frames_;
  static inline std::unique_ptr<SceneField<float>> field_;
};

TEST_F(MovingMaskOnRoom, ASquareNearerThanTheWallIsLeftOut) {
  ASSERT_EQ(moving_mask_block_px(cam_.width), 1);  // 64 px wide: one ray per pixel
  const RgbdFrame f = with_square(frames_[0], 0.4);
  const MovingMask m = mask_of(f);
  const int W = cam_.width, H = cam_.height;
  ASSERT_EQ(m.excluded.size(), static_cast<size_t>(W * H));
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      if (in_square(x, y, 0)) {
        EXPECT_EQ(m.excluded[static_cast<size_t>(y) * W + x], 1) << x << "," << y;
      }
  EXPECT_LT(excluded_outside(m, W, H, 1), 0.005);
  // kept is the complement, ascending.
  size_t n_excluded = 0;
  for (uint8_t e : m.excluded) n_excluded += e;
  ASSERT_EQ(m.kept.size() + n_excluded, m.excluded.size());
  for (size_t k = 0; k < m.kept.size(); ++k) {
    EXPECT_EQ(m.excluded[m.kept[k]], 0);
    if (k > 0) {
      EXPECT_LT(m.kept[k - 1], m.kept[k]);
    }
  }
  // Every pixel has valid depth here: the share is the excluded pixels over all of them.
  EXPECT_DOUBLE_EQ(m.valid_fraction, static_cast<double>(n_excluded) / static_cast<double>(W * H));
  // The square grown by its one-block border, give or take 15 pixels elsewhere.
  const double grown = static_cast<double>((kX1 - kX0 + 2) * (kY1 - kY0 + 2)) / (W * H);
  EXPECT_NEAR(m.valid_fraction, grown, 15.0 / (W * H));
}

TEST_F(MovingMaskOnRoom, DepthBeyondTheWallOrAsTracedIsKept) {
  const int W = cam_.width;
  EXPECT_LT(mask_of(frames_[0]).valid_fraction, 0.005);
  const MovingMask beyond = mask_of(with_square(frames_[0], 1.3));
  EXPECT_LT(beyond.valid_fraction, 0.005);
  int square_excluded = 0;
  for (int y = kY0; y < kY1; ++y)
    for (int x = kX0; x < kX1; ++x) square_excluded += beyond.excluded[static_cast<size_t>(y) * W + x];
  EXPECT_EQ(square_excluded, 0);
}

TEST_F(MovingMaskOnRoom, AMarginLargerThanTheObjectsDistanceLeavesItIn) {
  // The square is 0.6 x its wall depth nearer (0.4 x ~1 m): a 2 m margin does not reach it.
  render::Renderer<float> renderer;
  const MovingMask m =
      moving_object_mask(*field_, renderer, cam_, with_square(frames_[0], 0.4), test::room_view(0), 2.0, kEmptySdfM);
  EXPECT_EQ(m.valid_fraction, 0.0);
}

TEST_F(MovingMaskOnRoom, APointTheMapDoesNotHoldAsEmptyIsLeftIn) {
  // Free space carries an SDF of at most the truncation (6 cm): asking for 1 m of clearance at the
  // measured point leaves the square in, though a surface is rendered behind it.
  render::Renderer<float> renderer;
  const MovingMask m =
      moving_object_mask(*field_, renderer, cam_, with_square(frames_[0], 0.4), test::room_view(0), kMarginM, 1.0);
  EXPECT_EQ(m.valid_fraction, 0.0);
}

TEST(KeyframeDatabase, ExcludedPixelsAreNeverStored) {
  const PinholeCamera cam = test::room_camera();
  const RgbdFrame f = test::trace_room_frame(cam, test::room_view(0), 0);
  std::vector<uint8_t> excluded(f.depth_m.pixel_count(), 0);
  size_t n_excluded = 0;
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width / 2; ++x, ++n_excluded) excluded[static_cast<size_t>(y) * cam.width + x] = 1;
  KeyframeDatabase db(0.5);
  Rng rng(3);
  db.add(f, SE3d::Identity(), rng, &excluded);
  const size_t candidates = f.valid_depth_count() - n_excluded;
  EXPECT_EQ(db[0].pixels.size(), static_cast<size_t>(std::llround(0.5 * candidates)));
  for (const auto& p : db[0].pixels) EXPECT_GE(p.x, cam.width / 2);
}

}  // namespace
}  // namespace unislam
