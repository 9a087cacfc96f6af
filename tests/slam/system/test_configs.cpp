// The shipped configs (configs/*.yaml) state their family's paper values (or the fast preset)
// correctly and completely: applied on top of another family's preset they must give exactly
// the preset they name, key for key.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "core/config.h"
#include "slam/system/options.h"

namespace unislam {
namespace {

std::string config_path(const std::string& name) {
  const char* root = std::getenv("UNISLAM_SOURCE_DIR");
  return std::string(root ? root : ".") + "/configs/" + name;
}

struct Shipped {
  const char* file;
  const char* preset;
  const char* family;
  const char* other_family;  // a family whose values differ, to start from
};

class ShippedConfig : public ::testing::TestWithParam<Shipped> {};

TEST_P(ShippedConfig, GivesItsPresetWhateverFamilyItStartsFrom) {
  const Shipped s = GetParam();
  auto cfg = Config::load(config_path(s.file));
  ASSERT_TRUE(cfg.ok()) << cfg.status().message();
  EXPECT_EQ(cfg->get_string("preset", "").value(), s.preset);
  EXPECT_EQ(cfg->get_string("dataset", "").value(), s.family);

  SlamOptions got = preset_options(s.preset, s.other_family).value();
  ASSERT_TRUE(apply_config(*cfg, &got).ok());
  got.family = parse_dataset_family(s.family).value();
  const SlamOptions want = preset_options(s.preset, s.family).value();
  EXPECT_EQ(options_to_yaml(got), options_to_yaml(want));
}

INSTANTIATE_TEST_SUITE_P(Configs, ShippedConfig,
                         ::testing::Values(Shipped{"replica.yaml", "paper", "replica", "scannet"},
                                           Shipped{"scannet.yaml", "paper", "scannet", "tum"},
                                           Shipped{"tum.yaml", "paper", "tum", "scannet"},
                                           Shipped{"synthetic.yaml", "paper", "synthetic", "tum"},
                                           Shipped{"synthetic-fast.yaml", "fast", "synthetic", "scannet"}));

// configs/replica/<scene>.yaml: the Replica paper values plus the scene's boxes; the mesh box
// lies inside the field box (marching cubes outside the field would only mesh noise).
TEST(SceneConfigs, ReplicaScenesAddOnlyTheirBoxes) {
  const std::string dir = config_path("replica");
  int scenes = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() != ".yaml") continue;
    ++scenes;
    auto cfg = Config::load(e.path().string());
    ASSERT_TRUE(cfg.ok()) << cfg.status().message();
    SlamOptions got = preset_options("paper", "replica").value();
    ASSERT_TRUE(apply_config(*cfg, &got).ok()) << e.path();
    ASSERT_EQ(got.system.bounds.size(), 6u) << e.path();
    ASSERT_EQ(got.mesh.bounds.size(), 6u) << e.path();
    for (int a = 0; a < 3; ++a) {
      EXPECT_LE(got.system.bounds[2 * a], got.mesh.bounds[2 * a]) << e.path();
      EXPECT_GE(got.system.bounds[2 * a + 1], got.mesh.bounds[2 * a + 1]) << e.path();
    }
    SlamOptions want = preset_options("paper", "replica").value();
    want.system.bounds = got.system.bounds;
    want.mesh.bounds = got.mesh.bounds;
    EXPECT_EQ(options_to_yaml(got), options_to_yaml(want)) << e.path();
  }
  EXPECT_EQ(scenes, 8);  // room0-2, office0-4
}

}  // namespace
}  // namespace unislam
