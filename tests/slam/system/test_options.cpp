// SLAM options: presets carry the paper's values, configs override them, bad keys and values
// fail with messages naming key and file, and the resolved YAML reads back to the same options.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "slam/system/options.h"

namespace unislam {
namespace {

TEST(SlamOptions, PaperPresetsFollowTheMethodPage) {
  auto replica = preset_options("paper", "replica");
  ASSERT_TRUE(replica.ok());
  EXPECT_EQ(replica->field.log2_table_appearance, 19);
  EXPECT_EQ(replica->tracking.iterations, 8);
  EXPECT_EQ(replica->mapping.every, 4);
  EXPECT_DOUBLE_EQ(replica->tracking.weights.center, 200);
  EXPECT_DOUBLE_EQ(replica->mapping.weights.depth, 0.1);
  EXPECT_FALSE(replica->mapping.reweight.rgb);
  auto scannet = preset_options("paper", "scannet");
  EXPECT_DOUBLE_EQ(scannet->field.voxel_m, 0.02);
  EXPECT_EQ(scannet->tracking.edge_margin_px, 75);
  EXPECT_EQ(scannet->mapping.every, 5);
  auto tum = preset_options("paper", "tum");
  EXPECT_EQ(tum->tracking.rays, 4000);
  EXPECT_FALSE(tum->render.learn_beta);
  EXPECT_DOUBLE_EQ(tum->mapping.uncertainty_threshold, 2e-3);
  for (const auto& f : dataset_families()) {
    auto o = preset_options("fast", f);
    ASSERT_TRUE(o.ok());
    EXPECT_TRUE(o->Check().ok()) << o->Check().message();
  }
  EXPECT_FALSE(preset_options("slow", "replica").ok());
  EXPECT_FALSE(preset_options("paper", "kitti").ok());
}

// Every value of the family columns of docs/method.md's tables that differs between families or
// that the paper states per family (supp. A.1), for each family, and what `fast` changes in each.
TEST(SlamOptions, EveryFamilyHasTheMethodPageValues) {
  struct Family {
    const char* name;
    double voxel_m;
    int log2_table_appearance, n_stratified;
    bool learn_beta;
    int tracking_iterations, tracking_rays, edge_margin_px;
    double lr_translation, lr_rotation;
    int mapping_every, mapping_rays, mapping_iterations;
    double lr_grid, uncertainty_threshold, lr_pose;
  };
  for (const Family& f : {Family{"replica", 0.01, 19, 32, true, 8, 2000, 0, 2e-3, 1e-3, 4, 4000, 13, 5e-2, 1e-3, 1e-3},
                          Family{"synthetic", 0.01, 19, 32, true, 8, 2000, 0, 2e-3, 1e-3, 4, 4000, 13, 5e-2, 1e-3, 5e-4},
                          Family{"scannet", 0.02, 16, 48, true, 20, 2000, 75, 5e-4, 3e-3, 5, 4000, 20, 5e-2, 1e-3, 1e-3},
                          Family{"tum", 0.01, 16, 48, false, 20, 4000, 20, 1e-2, 5e-3, 4, 4000, 20, 2e-2, 2e-3, 1e-3}}) {
    SCOPED_TRACE(f.name);
    const SlamOptions o = preset_options("paper", f.name).value();
    EXPECT_TRUE(o.Check().ok()) << o.Check().message();
    EXPECT_DOUBLE_EQ(o.field.voxel_m, f.voxel_m);
    EXPECT_EQ(o.field.levels, 16);
    EXPECT_EQ(o.field.features_per_level, 2);
    EXPECT_EQ(o.field.base_resolution, 16);
    EXPECT_EQ(o.field.log2_table_geometry, 16);
    EXPECT_EQ(o.field.log2_table_appearance, f.log2_table_appearance);
    EXPECT_EQ(o.field.hidden_width, 32);
    EXPECT_EQ(o.field.hidden_layers, 2);
    EXPECT_EQ(o.render.n_stratified, f.n_stratified);
    EXPECT_EQ(o.render.n_surface, 10);
    EXPECT_DOUBLE_EQ(o.render.truncation_m, 0.06);
    EXPECT_EQ(o.render.learn_beta, f.learn_beta);
    EXPECT_DOUBLE_EQ(o.render.pixel_uncertainty_threshold, 1e-2);
    EXPECT_DOUBLE_EQ(o.render.weight_threshold, 1e-3);
    EXPECT_EQ(o.tracking.iterations, f.tracking_iterations);
    EXPECT_EQ(o.tracking.rays, f.tracking_rays);
    EXPECT_EQ(o.tracking.edge_margin_px, f.edge_margin_px);
    EXPECT_DOUBLE_EQ(o.tracking.lr_translation, f.lr_translation);
    EXPECT_DOUBLE_EQ(o.tracking.lr_rotation, f.lr_rotation);
    EXPECT_DOUBLE_EQ(o.tracking.adam_beta1, 0.5);
    EXPECT_DOUBLE_EQ(o.tracking.adam_beta2, 0.999);
    EXPECT_EQ(o.tracking.uncertain_iteration_factor, 1);
    EXPECT_EQ(o.mapping.every, f.mapping_every);
    EXPECT_EQ(o.mapping.rays, f.mapping_rays);
    EXPECT_EQ(o.mapping.iterations, f.mapping_iterations);
    EXPECT_EQ(o.mapping.first_frame_iterations, 200);
    EXPECT_DOUBLE_EQ(o.mapping.lr_grid, f.lr_grid);
    EXPECT_DOUBLE_EQ(o.mapping.lr_decoder, 5e-3);
    EXPECT_DOUBLE_EQ(o.mapping.lr_pose, f.lr_pose);
    EXPECT_DOUBLE_EQ(o.mapping.uncertainty_threshold, f.uncertainty_threshold);
    EXPECT_EQ(o.mapping.local_window, 20);
    EXPECT_DOUBLE_EQ(o.mapping.loop_threshold, 0.95);
    EXPECT_EQ(o.mapping.loop_min_gap_frames, 100);
    EXPECT_EQ(o.mapping.local_ba_cooldown_frames, 0);
    // fast: the same changes in every family, the rest as the family's paper values.
    const SlamOptions fast = preset_options("fast", f.name).value();
    EXPECT_EQ(fast.render.n_stratified, 16);
    EXPECT_EQ(fast.render.n_surface, 4);
    EXPECT_EQ(fast.tracking.rays, 512);
    EXPECT_EQ(fast.tracking.iterations, 6);
    EXPECT_EQ(fast.mapping.rays, 1024);
    EXPECT_EQ(fast.mapping.iterations, 10);
    EXPECT_EQ(fast.mapping.every, 5);
    EXPECT_EQ(fast.mapping.first_frame_iterations, 100);
    EXPECT_EQ(fast.mapping.local_ba_cooldown_frames, 1);
    EXPECT_EQ(fast.field.log2_table_geometry, 14);
    EXPECT_EQ(fast.field.log2_table_appearance, 14);
    EXPECT_DOUBLE_EQ(fast.field.voxel_m, f.voxel_m);
    EXPECT_EQ(fast.tracking.edge_margin_px, f.edge_margin_px);
    EXPECT_DOUBLE_EQ(fast.tracking.lr_translation, f.lr_translation);
    EXPECT_DOUBLE_EQ(fast.mapping.lr_grid, f.lr_grid);
    EXPECT_DOUBLE_EQ(fast.mapping.uncertainty_threshold, f.uncertainty_threshold);
    EXPECT_EQ(fast.render.learn_beta, f.learn_beta);
  }
}

TEST(SlamOptions, ConfigOverridesAndRejectsUnknownKeys) {
  auto o = preset_options("paper", "replica");
  auto cfg = Config::parse("tracking:\n  iterations: 12\nmapping:\n  ba: global\n", "my.yaml");
  ASSERT_TRUE(cfg.ok());
  ASSERT_TRUE(apply_config(*cfg, &*o).ok());
  EXPECT_EQ(o->tracking.iterations, 12);
  EXPECT_EQ(o->mapping.ba, BaStrategy::kGlobal);

  auto bad = Config::parse("tracking:\n  iterationz: 12\n", "typo.yaml");
  const Status s = apply_config(*bad, &*o);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("tracking.iterationz"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("typo.yaml:2"), std::string::npos) << s.message();

  auto bad_value = Config::parse("mapping:\n  rays: many\n", "v.yaml");
  const Status s2 = apply_config(*bad_value, &*o);
  ASSERT_FALSE(s2.ok());
  EXPECT_NE(s2.message().find("mapping.rays"), std::string::npos) << s2.message();

  auto out_of_range = Config::parse("mapping:\n  ba: sometimes\n", "r.yaml");
  const Status s3 = apply_config(*out_of_range, &*o);
  ASSERT_FALSE(s3.ok());
  EXPECT_NE(s3.message().find("mapping.ba"), std::string::npos) << s3.message();

  // The sample-skipping threshold is a weight: [0, 1).
  for (const char* v : {"-0.1", "1.0"}) {
    auto o2 = preset_options("paper", "replica");
    auto thr = Config::parse(std::string("render:\n  weight_threshold: ") + v + "\n", "w.yaml");
    const Status s4 = apply_config(*thr, &*o2);
    ASSERT_FALSE(s4.ok()) << v;
    EXPECT_NE(s4.message().find("render.weight_threshold"), std::string::npos) << s4.message();
  }
  auto thr_ok = Config::parse("render:\n  weight_threshold: 0\n", "w.yaml");
  auto o3 = preset_options("paper", "replica");
  ASSERT_TRUE(apply_config(*thr_ok, &*o3).ok());
  EXPECT_EQ(o3->render.weight_threshold, 0.0);
}

TEST(SlamOptions, ResolvedYamlReadsBackToTheSameOptions) {
  auto o = preset_options("fast", "tum");
  o->system.bounds = {-1, 2, -3, 4, 0, 2.5};
  o->system.seed = 42;
  o->tracking.reweight.rgb = false;
  const std::string yaml = options_to_yaml(*o);
  auto cfg = Config::parse(yaml, "config.resolved.yaml");
  ASSERT_TRUE(cfg.ok()) << cfg.status().message();
  auto back = preset_options("paper", "replica");
  ASSERT_TRUE(apply_config(*cfg, &*back).ok());
  back->preset = o->preset;
  back->family = o->family;
  EXPECT_EQ(options_to_yaml(*back), yaml);
}

// Renamed and removed keys fail with a message saying what happened, naming file and line.
TEST(SlamOptions, RenamedAndRemovedKeysAreErrors) {
  auto o = preset_options("paper", "replica");
  auto renamed = Config::parse("mapping:\n  covisibility_pixels: 40\n", "old.yaml");
  Status s = apply_config(*renamed, &*o);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("mapping.covisibility.pixels"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("old.yaml:2"), std::string::npos) << s.message();
  // field.decoupled was removed while it was ignored, and is back with its meaning.
  auto decoupled = Config::parse("field:\n  decoupled: false\n", "d.yaml");
  ASSERT_TRUE(apply_config(*decoupled, &*o).ok());
  EXPECT_FALSE(o->field.decoupled);
  o->field.decoupled = true;
  auto now = Config::parse("mapping:\n  covisibility:\n    pixels: 40\n    points_per_ray: 5\n", "new.yaml");
  ASSERT_TRUE(apply_config(*now, &*o).ok());
  EXPECT_EQ(o->mapping.covisibility.pixels, 40);
  EXPECT_EQ(o->mapping.covisibility.points_per_ray, 5);
}

// Every enum-valued key reads each of its names and writes it back unchanged.
TEST(SlamOptions, EnumKeysRoundTripByName) {
  for (const char* ba : {"none", "global", "local", "global+local", "global+local+llco"}) {
    auto o = preset_options("paper", "replica");
    auto cfg = Config::parse(std::string("mapping:\n  ba: ") + ba + "\n", "b.yaml");
    ASSERT_TRUE(apply_config(*cfg, &*o).ok()) << ba;
    EXPECT_STREQ(to_string(o->mapping.ba), ba);
    EXPECT_NE(options_to_yaml(*o).find(std::string("ba: ") + ba + "\n"), std::string::npos) << ba;
  }
  for (const char* mode : {"sync", "threaded"}) {
    auto o = preset_options("paper", "replica");
    auto cfg = Config::parse(std::string("system:\n  mode: ") + mode + "\n", "m.yaml");
    ASSERT_TRUE(apply_config(*cfg, &*o).ok()) << mode;
    EXPECT_STREQ(to_string(o->system.mode), mode);
  }
  auto o = preset_options("paper", "replica");
  auto bad = Config::parse("system:\n  mode: async\n", "m.yaml");
  const Status s = apply_config(*bad, &*o);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("system.mode"), std::string::npos) << s.message();
  for (const char* fo : {"persistent", "per_call"}) {
    auto o2 = preset_options("paper", "replica");
    auto cfg = Config::parse(std::string("mapping:\n  field_optimizer: ") + fo + "\n", "f.yaml");
    ASSERT_TRUE(apply_config(*cfg, &*o2).ok()) << fo;
    EXPECT_STREQ(to_string(o2->mapping.field_optimizer), fo);
    EXPECT_NE(options_to_yaml(*o2).find(std::string("field_optimizer: ") + fo + "\n"), std::string::npos) << fo;
  }
  EXPECT_EQ(preset_options("paper", "replica")->mapping.field_optimizer, FieldOptimizerMode::kPersistent);
  // The reference code's window details default on in every preset; each key reads and writes.
  for (const char* key : {"equal_ray_shares", "local_window_overlap_only", "fix_window_oldest", "non_keyframes_follow"}) {
    for (const char* family : {"synthetic", "replica", "scannet", "tum"})
      for (const char* preset : {"paper", "fast"})
        EXPECT_NE(options_to_yaml(*preset_options(preset, family)).find(std::string("  ") + key + ": true\n"),
                  std::string::npos)
            << key << " " << preset << " " << family;
    auto o6 = preset_options("paper", "replica");
    auto cfg = Config::parse(std::string("mapping:\n  ") + key + ": false\n", "w.yaml");
    ASSERT_TRUE(apply_config(*cfg, &*o6).ok()) << key;
    EXPECT_NE(options_to_yaml(*o6).find(std::string("  ") + key + ": false\n"), std::string::npos) << key;
  }
  {
    auto o7 = preset_options("paper", "replica");
    auto cfg = Config::parse("mapping:\n  equal_ray_shares: false\n  fix_window_oldest: false\n", "w.yaml");
    ASSERT_TRUE(apply_config(*cfg, &*o7).ok());
    EXPECT_FALSE(o7->mapping.equal_ray_shares);
    EXPECT_FALSE(o7->mapping.fix_window_oldest);
    EXPECT_TRUE(o7->mapping.local_window_overlap_only);
    EXPECT_TRUE(o7->mapping.non_keyframes_follow);
  }
  auto bad_fo = Config::parse("mapping:\n  field_optimizer: fresh\n", "f.yaml");
  auto o4 = preset_options("paper", "replica");
  const Status s5 = apply_config(*bad_fo, &*o4);
  ASSERT_FALSE(s5.ok());
  EXPECT_NE(s5.message().find("mapping.field_optimizer"), std::string::npos) << s5.message();
  for (const char* key : {"geometry_encoding", "appearance_encoding"})
    for (const char* kind : {"hash", "triplane"}) {
      auto o5 = preset_options("paper", "replica");
      auto cfg = Config::parse(std::string("field:\n  ") + key + ": " + kind + "\n", "e.yaml");
      ASSERT_TRUE(apply_config(*cfg, &*o5).ok()) << key << " " << kind;
      const field::EncodingKind k = std::string(key) == "geometry_encoding" ? o5->field.geometry_encoding
                                                                            : o5->field.appearance_encoding;
      EXPECT_STREQ(field::to_string(k), kind);
      EXPECT_NE(options_to_yaml(*o5).find(std::string(key) + ": " + kind + "\n"), std::string::npos) << key;
    }
  EXPECT_EQ(preset_options("paper", "replica")->field.appearance_encoding, field::EncodingKind::kHash);
  auto bad_enc = Config::parse("field:\n  appearance_encoding: planes\n", "e.yaml");
  auto o6 = preset_options("paper", "replica");
  EXPECT_EQ(apply_config(*bad_enc, &*o6).message(),
            "option 'field.appearance_encoding' must be hash or triplane; got 'planes'");
  // One shared encoding needs both decoders on the same kind.
  auto mixed = Config::parse("field:\n  decoupled: false\n  appearance_encoding: triplane\n", "e.yaml");
  EXPECT_EQ(apply_config(*mixed, &*o6).message(),
            "field.decoupled is false (one encoding for both decoders), so field.appearance_encoding must equal "
            "field.geometry_encoding (hash), got triplane");
  for (const auto& f : dataset_families()) EXPECT_EQ(to_string(parse_dataset_family(f).value()), f);
  EXPECT_EQ(parse_preset("fast").value(), Preset::kFast);
  EXPECT_FALSE(parse_preset("slow").ok());
}

// Each component reads its section directly: the options the system holds are the ones the
// tracker, mapper, renderer and field are built from (no renaming layer in between).
TEST(SlamOptions, PresetsSetTheFieldAndRendererSections) {
  const SlamOptions fast = preset_options(Preset::kFast, DatasetFamily::kReplica);
  EXPECT_EQ(fast.render.samples_per_ray(), 20);
  EXPECT_EQ(fast.field.log2_table_appearance, 14);
  EXPECT_DOUBLE_EQ(fast.render.weight_threshold, 1e-3);
  const SlamOptions tum = preset_options(Preset::kPaper, DatasetFamily::kTum);
  EXPECT_EQ(tum.field.log2_table_appearance, 16);
  const render::LossConfig lt = tum.tracking.loss(tum.render);
  EXPECT_DOUBLE_EQ(lt.weights.tail, 50);
  EXPECT_TRUE(lt.drop_depth_outliers);
  EXPECT_DOUBLE_EQ(lt.pixel_uncertainty_threshold, tum.render.pixel_uncertainty_threshold);
  const render::LossConfig lm = tum.mapping.loss(tum.render);
  EXPECT_DOUBLE_EQ(lm.weights.depth, 0.1);
  EXPECT_FALSE(lm.reweight.rgb);
  EXPECT_FALSE(lm.drop_depth_outliers);
  // Both presets leave a moving object out of mapping (beyond the paper); the option's own
  // default is the paper's mapping.
  EXPECT_DOUBLE_EQ(fast.mapping.moving_margin_m, 0.3);
  EXPECT_DOUBLE_EQ(tum.mapping.moving_margin_m, 0.3);
  EXPECT_DOUBLE_EQ(MappingOptions{}.moving_margin_m, 0.0);
}

TEST(SlamOptions, EveryKeyIsDocumented) {
  const auto keys = option_keys();
  EXPECT_GT(keys.size(), 60u);
  for (const auto& [k, doc] : keys) EXPECT_FALSE(doc.empty()) << k;
}

}  // namespace
}  // namespace unislam
