// Protocol presets hold the values of docs/evaluation.md, overrides are checked by key, the JSON
// form round-trips, and result headers record sizes and SHA-256 hashes of the inputs.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "eval/protocol.h"
#include "eval/result_json.h"
#include "tests/support/temp_dir.h"

namespace unislam::eval {
namespace {

TEST(EvalProtocol, PresetsFollowTheProtocolTable) {
  auto nice = protocol_preset("nice-slam");
  auto co = protocol_preset("co-slam");
  auto uni = protocol_preset("uni-slam");
  ASSERT_TRUE(nice.ok() && co.ok() && uni.ok());
  EXPECT_EQ(nice->culling.mode, CullingMode::kFrustum);
  EXPECT_EQ(nice->samples, 200000u);
  EXPECT_EQ(nice->metrics.completion_ratio_thresholds_m, std::vector<double>{0.05});
  EXPECT_EQ(nice->depth_l1.variant, DepthL1Variant::kAllPixels);
  EXPECT_EQ(nice->depth_l1.views, 1000);
  EXPECT_EQ(co->culling.mode, CullingMode::kOcclusion);
  EXPECT_EQ(co->culling.frame_stride, 2);
  EXPECT_DOUBLE_EQ(co->culling.occlusion_eps_m, 0.03);
  EXPECT_FLOAT_EQ(co->culling.pixel_offset, 0.5f);
  EXPECT_EQ(co->depth_l1.variant, DepthL1Variant::kGtValid);
  EXPECT_EQ(uni->culling.mode, CullingMode::kSensorDepth);
  EXPECT_EQ(uni->samples, 450000u);
  EXPECT_EQ(uni->metrics.completion_ratio_thresholds_m, (std::vector<double>{0.01, 0.03, 0.05}));
  EXPECT_EQ(uni->depth_l1.views, 100);
  for (const auto* p : {&*nice, &*co, &*uni}) {
    EXPECT_TRUE(p->icp);
    EXPECT_DOUBLE_EQ(p->icp_options.max_correspondence_m, 0.1);
    EXPECT_EQ(p->icp_options.max_iterations, 30);
    EXPECT_EQ(p->trajectory.alignment, Alignment::kSE3);
  }
  EXPECT_FALSE(protocol_preset("eslam").ok());
}

TEST(EvalProtocol, JsonRoundTripAndOverrides) {
  EvalProtocol p = *protocol_preset("co-slam");
  auto back = protocol_from_json(to_json(p));
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(to_json(*back), to_json(p));
  ASSERT_TRUE(override_protocol(&p, "culling.occlusion_eps_m=0.05").ok());
  EXPECT_DOUBLE_EQ(p.culling.occlusion_eps_m, 0.05);
  ASSERT_TRUE(override_protocol(&p, "culling.mode=frustum").ok());
  EXPECT_EQ(p.culling.mode, CullingMode::kFrustum);
  ASSERT_TRUE(override_protocol(&p, "completion_ratio_thresholds_m=[0.02,0.04]").ok());
  EXPECT_EQ(p.metrics.completion_ratio_thresholds_m, (std::vector<double>{0.02, 0.04}));
  ASSERT_TRUE(override_protocol(&p, "depth_l1.origin_shift_m=[0,0.4,0]").ok());
  EXPECT_DOUBLE_EQ(p.depth_l1.origin_shift_m.y(), 0.4);
  const Status unknown = override_protocol(&p, "culling.epsilon=1");
  EXPECT_FALSE(unknown.ok());
  EXPECT_NE(unknown.message().find("culling.epsilon"), std::string::npos);
  EXPECT_FALSE(override_protocol(&p, "samples=many").ok());
  EXPECT_FALSE(override_protocol(&p, "samples=0").ok());  // validated
  EXPECT_FALSE(override_protocol(&p, "culling.mode=sideways").ok());
  EXPECT_FALSE(override_protocol(&p, "no-equals-sign").ok());
  nlohmann::json j = to_json(p);
  j["depth_l1"]["colour"] = 1;
  EXPECT_FALSE(protocol_from_json(j).ok());
}

TEST(EvalResultJson, RecordsVersionProtocolAndInputHashes) {
  const test::TempDir tmp;
  const std::string path = tmp.file("input.txt");
  {
    std::ofstream out(path, std::ios::binary);
    out << "abc";
  }
  auto f = describe_input("gt", path);
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f->size_bytes, 3u);
  EXPECT_EQ(f->sha256, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");  // FIPS 180-2 "abc"
  const EvalProtocol p = *protocol_preset("uni-slam");
  const nlohmann::json h = result_header("mesh", &p, {*f});
  EXPECT_EQ(h["version"], UNISLAM_VERSION);
  EXPECT_EQ(h["protocol"]["name"], "uni-slam");
  EXPECT_EQ(h["protocol"]["samples"], 450000);
  EXPECT_EQ(h["seed"], 0);
  EXPECT_EQ(h["inputs"][0]["sha256"], f->sha256);
  std::filesystem::remove(path);
  EXPECT_FALSE(describe_input("gt", path).ok());
}

}  // namespace
}  // namespace unislam::eval
