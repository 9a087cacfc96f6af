// Rendering throughput of the synthetic generator on one thread: a 640x480 RGB-D frame (depth +
// exact texture colour), the depth-only Embree pass, and the depth degradations. Inputs (scene,
// BVH, poses) are built once, seeded; the loop cycles through the path's poses.
#include <benchmark/benchmark.h>

#include "core/parallel.h"
#include "core/raycaster.h"
#include "datasets/synth/sequence.h"

namespace {
using namespace unislam;

struct Fixture {
  synth::SequencePlan plan;
  explicit Fixture(const std::string& scene) {
    synth::SequenceOptions o;
    o.scene = scene;
    o.frames = 300;
    o.seed = 1;
    plan = plan_sequence(o).value();
  }
};

const Fixture& fixture(const std::string& scene) {
  static Fixture room("room"), thin("thin");
  return scene == "thin" ? thin : room;
}

void BM_RenderRgbd(benchmark::State& state, const std::string& scene) {
  set_num_threads(1);
  const Fixture& f = fixture(scene);
  const auto& poses = f.plan.path.world_from_cam;
  size_t k = 0;
  for (auto _ : state) {
    synth::RgbdImage img = synth::render_rgbd(f.plan.scene, *f.plan.caster, f.plan.camera, poses[k]);
    benchmark::DoNotOptimize(img.color.data.data());
    k = (k + 7) % poses.size();
  }
  const double rays = static_cast<double>(f.plan.camera.width) * f.plan.camera.height;
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["rays/s"] = benchmark::Counter(rays * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["triangles"] = static_cast<double>(f.plan.scene.mesh.faces.size());
}

void BM_RenderDepthOnly(benchmark::State& state) {
  set_num_threads(1);
  const Fixture& f = fixture("room");
  const auto& poses = f.plan.path.world_from_cam;
  size_t k = 0;
  for (auto _ : state) {
    CameraRender r = f.plan.caster->render(f.plan.camera, poses[k]);
    benchmark::DoNotOptimize(r.depth_m.data.data());
    k = (k + 7) % poses.size();
  }
  const double rays = static_cast<double>(f.plan.camera.width) * f.plan.camera.height;
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["rays/s"] = benchmark::Counter(rays * state.iterations(), benchmark::Counter::kIsRate);
}

void BM_DegradeDepth(benchmark::State& state) {
  set_num_threads(1);
  const Fixture& f = fixture("room");
  const DepthImage clean = synth::render_rgbd(f.plan.scene, *f.plan.caster, f.plan.camera,
                                              f.plan.path.world_from_cam[0]).depth_m;
  synth::DegradeOptions opt;
  uint64_t k = 0;
  for (auto _ : state) {
    DepthImage d = clean;
    Rng rng = Rng(7).fork(k++);
    synth::degrade_depth(&d, opt, 6553.5, &rng);
    benchmark::DoNotOptimize(d.data.data());
  }
  state.counters["pixels/s"] = benchmark::Counter(static_cast<double>(clean.pixel_count()) * state.iterations(),
                                                  benchmark::Counter::kIsRate);
}

BENCHMARK_CAPTURE(BM_RenderRgbd, room, std::string("room"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RenderRgbd, thin, std::string("thin"))->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderDepthOnly)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DegradeDepth)->Unit(benchmark::kMillisecond);

}  // namespace
