// Writes the seed corpora of fuzz/corpus/ (one folder per harness, a few small valid inputs
// each) into the folder given as argument, with the project's own writers for the binary
// formats: fuzz_make_seeds fuzz/corpus. The output is committed; rerun it after changing a format.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "core/fileutil.h"
#include "core/image_io.h"
#include "core/mesh.h"
#include "fuzz/fuzz_support.h"
#include "slam/system/checkpoint.h"

namespace {
using namespace unislam;
namespace fs = std::filesystem;

std::string g_root;

void text(const std::string& harness, const std::string& name, const std::string& content) {
  fs::create_directories(g_root + "/" + harness);
  std::ofstream(g_root + "/" + harness + "/" + name, std::ios::binary) << content;
}

void check(const Status& s) {
  if (!s.ok()) {
    std::fprintf(stderr, "fuzz_make_seeds: %s\n", s.message().c_str());
    std::exit(1);
  }
}

// A tetrahedron with per-vertex colours.
TriangleMesh tetrahedron() {
  TriangleMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  m.colors = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {9, 9, 9}};
  return m;
}

void ply_seeds() {
  fs::create_directories(g_root + "/fuzz_ply");
  check(write_ply(g_root + "/fuzz_ply/binary.ply", tetrahedron()));
  check(write_ply(g_root + "/fuzz_ply/ascii.ply", tetrahedron(), PlyEncoding::kAscii));
  // A quad (fan-triangulated), double coordinates, float colours and skipped properties.
  text("fuzz_ply", "quad.ply",
       "ply\nformat ascii 1.0\ncomment seed\nelement vertex 4\nproperty double x\nproperty double y\n"
       "property double z\nproperty float nx\nproperty float red\nproperty float green\nproperty float blue\n"
       "element face 1\nproperty list uchar int vertex_indices\nproperty uchar flags\nelement extra 1\n"
       "property int value\nend_header\n0 0 0 1 0.5 0.5 0.5\n1 0 0 1 1 0 0\n1 1 0 1 0 1 0\n0 1 0 1 0 0 1\n"
       "4 0 1 2 3 7\n42\n");
}

void trajectory_seeds() {
  text("fuzz_trajectory", "tum.txt",
       "# timestamp tx ty tz qx qy qz qw\n1305031102.175304 1.3405 0.6266 1.6575 0.6574 0.6126 -0.2949 -0.3248\n"
       "1305031102.211214 1.3303 0.6256 1.6464 0.6579 0.6161 -0.2932 -0.3189\n");
  text("fuzz_trajectory", "replica.txt",
       "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n0 -1 0 0.5 1 0 0 0.25 0 0 1 -1 0 0 0 1\n");
  text("fuzz_trajectory", "kitti.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0.1 0 1 0 0 0 0 1 0.2\n");
  // EuRoC ground truth (state_groundtruth_estimate0/data.csv): its header names the [ns] column.
  text("fuzz_trajectory", "euroc.csv",
       "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], "
       "v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], "
       "b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]\n"
       "1403636580838555648,4.688319,-1.786938,0.783338,0.534108,-0.153029,-0.827383,-0.082152,-0.027876,"
       "0.033207,0.800006,-0.003172,0.021267,0.078502,-0.025266,0.136696,0.075593\n"
       "1403636580843555328,4.688177,-1.786770,0.787350,0.534640,-0.152990,-0.826976,-0.082863,-0.029272,"
       "0.033992,0.804161,-0.003172,0.021267,0.078502,-0.025266,0.136696,0.075593\n");
  text("fuzz_trajectory", "scannet_pose.txt", "-inf -inf -inf -inf\n-inf -inf -inf -inf\n"
                                              "-inf -inf -inf -inf\n-inf -inf -inf -inf\n");
  text("fuzz_trajectory", "intrinsic.txt", "577.59 0 318.91 0\n0 578.73 242.68 0\n0 0 1 0\n0 0 0 1\n");
}

void tum_seeds() {
  const std::string sep = fuzz::kFileSeparator;
  const std::string rgb = "# color images\n# timestamp filename\n1305031102.175304 rgb/1305031102.175304.png\n"
                          "1305031102.211214 rgb/1305031102.211214.png\n1305031102.243211 rgb/1305031102.243211.png\n";
  const std::string depth = "# depth maps\n1305031102.160407 depth/1305031102.160407.png\n"
                            "1305031102.226738 depth/1305031102.226738.png\n1305031102.262886 depth/1305031102.262886.png\n";
  const std::string gt = "# ground truth trajectory\n1305031102.1758 1.3405 0.6266 1.6575 0.6574 0.6126 -0.2949 -0.3248\n"
                         "1305031102.2158 1.3303 0.6256 1.6464 0.6579 0.6161 -0.2932 -0.3189\n"
                         "1305031102.2458 1.3160 0.6254 1.6302 0.6609 0.6199 -0.2893 -0.3086\n";
  text("fuzz_tum", "lists.txt", rgb + sep + depth);
  text("fuzz_tum", "lists_gt.txt", rgb + sep + depth + sep + gt);
  text("fuzz_tum", "lists_gt_cam.txt",
       rgb + sep + depth + sep + gt + sep +
           "{\"width\": 640, \"height\": 480, \"fx\": 525, \"fy\": 525, \"cx\": 319.5, \"cy\": 239.5, "
           "\"depth_scale\": 5000}");
}

void config_seeds() {
  const std::string sep = fuzz::kFileSeparator;
  text("fuzz_config", "flat.yaml",
       "# comment\npreset: paper\ndataset: replica\nfield:\n  voxel_m: 0.01  # finest\n  levels: 16\n"
       "tracking:\n  iterations: 10\n  enabled: true\nsystem:\n  bounds: [-1.5, 1.5, -1, 1, 0, 2.5]\n"
       "  name: \"room 0\"\n");
  text("fuzz_config", "inherit.yaml",
       "inherit_from: [a.yaml, b.yaml]\nfield:\n  levels: 8\n" + sep +
           "field:\n  levels: 4\n  voxel_m: 0.02\nrender:\n  n_stratified: 32\n" + sep +
           "inherit_from: a.yaml\nrender:\n  n_surface: 10\n" + sep +
           "tracking.iterations=3\nsystem.bounds=[0, 1, 0, 1, 0, 1]\nrender.n_surface=x\n");
  text("fuzz_config", "anchors.yaml",
       "base: &b\n  lr: 0.001\n  steps: 5\nmapping:\n  <<: *b\n  steps: 7\nlist:\n  - 1\n  - 2.5\n");
}

void json_seeds() {
  text("fuzz_cam_json", "cam.json",
       "{\"width\": 1200, \"height\": 680, \"fx\": 600.0, \"fy\": 600.0, \"cx\": 599.5, \"cy\": 339.5, "
       "\"depth_scale\": 6553.5}\n");
  text("fuzz_cam_json", "distorted.json",
       "{\"width\": 640, \"height\": 480, \"fx\": 517.3, \"fy\": 516.5, \"cx\": 318.6, \"cy\": 255.3, "
       "\"k1\": 0.2624, \"k2\": -0.9531, \"p1\": -0.0054, \"p2\": 0.0026, \"k3\": 1.1633, \"note\": \"x\"}\n");
  text("fuzz_bounds_json", "bounds.json",
       "{\"bounds\": [[-1.5, 1.5], [-1.0, 1.0], [0.0, 2.5]], \"margin_m\": 0.1}\n");
  text("fuzz_bounds_json", "bare.json", "[[0, 1], [0, 2], [-3e-1, 4.5E0]]\n");
}

// A checkpoint as a run writes it (detail::write_checkpoint): state.json, the field file and the
// keyframes file in one input, of a field small enough to keep inputs short (two hash levels of
// 8 and 27 rows, no hidden layer). Also older state.json versions without the checksums (4) and
// the fingerprint (2), and a field file without optimiser state.
void checkpoint_seeds() {
  const std::string sep = fuzz::kFileSeparator;
  const std::string dir = g_root + "/fuzz_checkpoint.tmp";
  field::SceneFieldConfig fc;
  fc.levels = 2;
  fc.base_resolution = 2;
  fc.voxel_m = 0.7;
  fc.log2_table_geometry = 10;
  fc.log2_table_appearance = 10;
  fc.hidden_width = 2;
  fc.hidden_layers = 0;
  const field::SceneField<float> field(fc, 1);
  const field::FieldOptimizer<float> optimizer(field, field::FieldOptimizerConfig{});
  KeyframeDatabase kfs(0.5);
  Rng rng(3);
  for (int k = 0; k < 2; ++k) {
    RgbdFrame f;
    f.index = 3 * k;
    f.color = ImageF(4, 2, 3, 0.25f * k);
    f.depth_m = DepthImage(4, 2, 1, 1.0f + k);
    kfs.add(f, SE3d::Identity(), rng);
  }
  detail::Checkpoint c;
  c.next_frame = 4;
  c.bounds = {-1, 1, -1, 1, -1, 1};
  c.rng = Rng(1).state();
  c.rng_mapper = Rng(2).state();
  c.schedule.last_local_ba_frame = 3;
  for (int i = 0; i < 4; ++i) c.poses.push_back(SE3d::Identity());
  c.frames.resize(1);
  c.fingerprint = {{"tracking.iterations", "8"}};
  fs::remove_all(dir);
  check(detail::write_checkpoint(dir, c, field, &optimizer, kfs));
  auto read = [](const std::string& path) {
    auto r = read_file(path);
    check(r.status());
    return *r;
  };
  const std::string state = read(dir + "/state.json");
  const std::string field_bytes = read(dir + "/field_000004.bin");
  const std::string keyframes = read(dir + "/keyframes_000004.bin");
  text("fuzz_checkpoint", "v5.txt", state + sep + field_bytes + sep + keyframes);
  nlohmann::json v4 = nlohmann::json::parse(state);
  v4["version"] = 4;
  v4.erase("keyframes_sha256");
  v4.erase("state_sha256");
  nlohmann::json v2 = v4;
  v2["version"] = 2;
  v2.erase("fingerprint");
  check(field::save_field_state<float>(dir + "/no_optimizer.bin", field, nullptr));
  text("fuzz_checkpoint", "v4.txt", v4.dump(1) + "\n" + sep + field_bytes + sep + keyframes);
  text("fuzz_checkpoint", "v2_no_optimizer.txt", v2.dump(1) + "\n" + sep + read(dir + "/no_optimizer.bin") + sep + keyframes);
  fs::remove_all(dir);
}

void image_seeds() {
  fs::create_directories(g_root + "/fuzz_image");
  ImageU8 rgb(4, 3, 3);
  for (size_t i = 0; i < rgb.data.size(); ++i) rgb.data[i] = static_cast<uint8_t>(i * 20);
  check(write_rgb8(g_root + "/fuzz_image/rgb.png", rgb));
  check(write_rgb8(g_root + "/fuzz_image/rgb.jpg", rgb, 90));
  ImageU16 depth(4, 3, 1);
  for (size_t i = 0; i < depth.data.size(); ++i) depth.data[i] = static_cast<uint16_t>(i * 1000);
  check(write_u16(g_root + "/fuzz_image/depth.png", depth));
  fs::create_directories(g_root + "/fuzz_exr");
  ImageF y(3, 2, 1), c(2, 2, 3);
  for (size_t i = 0; i < y.data.size(); ++i) y.data[i] = 0.5f * i;
  for (size_t i = 0; i < c.data.size(); ++i) c.data[i] = 0.1f * i;
  check(write_exr(g_root + "/fuzz_exr/y.exr", y));
  check(write_exr(g_root + "/fuzz_exr/rgb.exr", c));
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_make_seeds OUT_DIR (e.g. fuzz/corpus)\n");
    return 1;
  }
  g_root = argv[1];
  ply_seeds();
  trajectory_seeds();
  tum_seeds();
  config_seeds();
  json_seeds();
  image_seeds();
  checkpoint_seeds();
  return 0;
}
