// Camera path construction (see path.h). The position loop is a perturbed ellipse in the scene's
// free region, reparametrised by arc length so every frame moves the same distance; the view
// direction is a smooth periodic function of the sequence phase, so the loop closes in pose.
#include "datasets/synth/path.h"

#include <algorithm>
#include <cmath>

#include "core/rng.h"

namespace unislam::synth {
namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

struct Curve {
  Vec3d center;
  double rx = 1, ry = 1, a2 = 0, a3 = 0, p2 = 0, p3 = 0, hz = 0, pz = 0;
  // Orientation (radians): yaw = yaw0 + (full ? u : yaw_amp sin u); pitch, roll oscillate.
  bool full_turn = true;
  double yaw0 = 0, yaw_amp = 0, pitch0 = 0, pitch_amp = 0, pitch_phase = 0, roll_amp = 0, roll_phase = 0;
  int laps = 1;

  Vec3d position(double theta, double scale) const {
    return Vec3d(center.x() + scale * rx * (std::cos(theta) + a2 * std::cos(2 * theta + p2)),
                 center.y() + scale * ry * (std::sin(theta) + a3 * std::sin(3 * theta + p3)),
                 center.z() + hz * std::sin(2 * theta + pz));
  }
  // u in [0, 2 pi): the sequence phase (fraction of the path travelled).
  Mat3d rotation(double u) const {
    const double yaw = yaw0 + (full_turn ? u : yaw_amp * std::sin(u));
    const double pitch = pitch0 + pitch_amp * std::sin(2 * u + pitch_phase);
    const double roll = roll_amp * std::sin(3 * u + roll_phase);
    const Vec3d f(std::cos(pitch) * std::cos(yaw), std::cos(pitch) * std::sin(yaw), std::sin(pitch));
    return look_rotation(f, roll);
  }
};
}  // namespace

Status PathOptions::Check() const {
  if (frames < 2) return Status::Error("frames must be >= 2, got " + std::to_string(frames));
  if (!(step_m > 0 && step_m <= 0.2)) return Status::Error("step_m must be in (0, 0.2] m");
  if (!(deg_per_frame > 0 && deg_per_frame <= 10)) return Status::Error("deg_per_frame must be in (0, 10]");
  if (!(clearance_m >= 0 && clearance_m <= 1.0)) return Status::Error("clearance_m must be in [0, 1] m");
  if (!(height_m > 0.3 && height_m < 2.5)) return Status::Error("height_m must be in (0.3, 2.5) m");
  if (burst) {
    if (burst_frames < 1) return Status::Error("burst_frames must be >= 1");
    if (!(burst_speed >= 1 && burst_speed <= 20)) return Status::Error("burst_speed must be in [1, 20]");
    if (!(burst_start >= 0 && burst_start <= 1)) return Status::Error("burst_start must be in [0, 1]");
  }
  return Status::Ok();
}

Mat3d look_rotation(const Vec3d& forward, double roll) {
  const Vec3d f = forward.normalized();
  const Vec3d right = f.cross(Vec3d::UnitZ()).normalized();
  const Vec3d down = f.cross(right);
  Mat3d r;
  r.col(0) = right;
  r.col(1) = down;
  r.col(2) = f;
  return r * Eigen::AngleAxisd(roll, Vec3d::UnitZ()).toRotationMatrix();
}

Result<SynthPath> make_path(const SynthScene& scene, const RayCaster& caster, const PathOptions& opt) {
  const std::string bad = opt.Check().message();
  if (!bad.empty()) return Status::Error("path options: " + bad);
  const int n = opt.frames;
  Rng rng(opt.seed ^ 0x5EED0F0A7Bull);
  const double wanted_length = n * opt.step_m;
  const double sweep_deg = n * opt.deg_per_frame;

  for (int attempt = 0; attempt < 40; ++attempt) {
    Curve c;
    c.center = scene.free_center + Vec3d(0, 0, opt.height_m + rng.uniform(-0.05, 0.05));
    const double shrink = std::pow(0.85, attempt);
    c.rx = scene.free_half.x() * shrink * rng.uniform(0.8, 1.0);
    c.ry = scene.free_half.y() * shrink * rng.uniform(0.8, 1.0);
    c.a2 = rng.uniform(0.05, 0.15);
    c.a3 = rng.uniform(0.03, 0.1);
    c.p2 = rng.uniform(0, 2 * kPi);
    c.p3 = rng.uniform(0, 2 * kPi);
    c.hz = rng.uniform(0.03, 0.08);
    c.pz = rng.uniform(0, 2 * kPi);
    // A full turn of the view when the rotation budget allows (~1.2 deg/frame at most), else a
    // yaw oscillation whose peak rate is deg_per_frame; pitch and roll add less than a third.
    c.full_turn = sweep_deg * 1.25 >= 360.0;
    c.yaw0 = rng.uniform(0, 2 * kPi);
    c.yaw_amp = std::min(70.0, sweep_deg / (2 * kPi)) * kDeg;
    c.pitch0 = rng.uniform(-22, -14) * kDeg;
    c.pitch_amp = std::min(10.0, 0.3 * sweep_deg / (4 * kPi)) * kDeg;
    c.pitch_phase = rng.uniform(0, 2 * kPi);
    c.roll_amp = std::min(3.0, 0.1 * sweep_deg / (6 * kPi)) * kDeg;
    c.roll_phase = rng.uniform(0, 2 * kPi);

    // Perimeter of one lap at full size, then the laps and scale giving ~step_m per frame.
    const int samples_per_lap = 4096;
    auto lap_length = [&](double scale) {
      double len = 0;
      Vec3d prev = c.position(0, scale);
      for (int i = 1; i <= samples_per_lap; ++i) {
        const Vec3d p = c.position(2 * kPi * i / samples_per_lap, scale);
        len += (p - prev).norm();
        prev = p;
      }
      return len;
    };
    const double full_len = lap_length(1.0);
    c.laps = std::max(1, static_cast<int>(std::ceil(wanted_length / full_len - 1e-9)));
    // A full turn on a single lap looks inward: across the room, past its centre, at the far side.
    if (c.full_turn && c.laps == 1) c.yaw0 = kPi + 0.2 * (c.yaw0 / kPi - 1.0);
    double scale = 1.0;
    for (int it = 0; it < 30; ++it) {  // fixed point: the xy length is linear in the scale
      const double len = lap_length(scale);
      const double target = wanted_length / c.laps;
      if (std::abs(len - target) < 1e-4 * target) break;
      scale *= target / len;
      scale = std::min(scale, 1.0);
      if (scale == 1.0 && len <= target) break;
    }

    // Cumulative arc length over all laps.
    const int m = samples_per_lap * c.laps;
    std::vector<double> cum(m + 1, 0.0);
    Vec3d prev = c.position(0, scale);
    for (int i = 1; i <= m; ++i) {
      const Vec3d p = c.position(2 * kPi * i / samples_per_lap, scale);
      cum[i] = cum[i - 1] + (p - prev).norm();
      prev = p;
    }
    const double total = cum[m];

    // Speed profile: step i goes from frame i to i+1; step n-1 closes the loop back to frame 0.
    std::vector<double> speed(n, 1.0);
    SynthPath out;
    out.laps = c.laps;
    if (opt.burst) {
      const int nb = std::min(opt.burst_frames, std::max(1, n / 3));
      const int b0 = std::clamp(static_cast<int>(std::lround(opt.burst_start * n)), 1, std::max(1, n - 1 - nb));
      for (int i = b0; i < std::min(n - 1, b0 + nb); ++i) speed[i] = opt.burst_speed;
      out.burst_begin = b0;
      out.burst_end = std::min(n - 1, b0 + nb);
    }
    double speed_sum = 0;
    for (double v : speed) speed_sum += v;

    out.world_from_cam.resize(n);
    double acc = 0;
    size_t seg = 0;
    for (int k = 0; k < n; ++k) {
      const double s = total * acc / speed_sum;
      while (seg + 1 < cum.size() - 1 && cum[seg + 1] < s) ++seg;
      const double ds = cum[seg + 1] - cum[seg];
      const double f = ds > 0 ? (s - cum[seg]) / ds : 0.0;
      const double theta = 2 * kPi * (seg + f) / samples_per_lap;
      SE3d pose = SE3d::Identity();
      // The view phase follows the fraction of the path travelled (not theta), so rotation per
      // frame is uniform even where the loop curves tightly, and speeds up with the burst.
      pose.linear() = c.rotation(2 * kPi * s / total);
      pose.translation() = c.position(theta, scale);
      out.world_from_cam[k] = pose;
      acc += speed[k];
    }

    // Clearance along the whole loop (dense samples, not only the frames).
    double min_clear = std::numeric_limits<double>::infinity();
    for (int i = 0; i < samples_per_lap; i += 4) {
      const Vec3d p = c.position(2 * kPi * i / samples_per_lap, scale);
      min_clear = std::min(min_clear, static_cast<double>(caster.closest_point(p.cast<float>()).distance));
      if (min_clear < opt.clearance_m) break;
    }
    if (min_clear < opt.clearance_m) continue;
    out.min_clearance_m = min_clear;
    return out;
  }
  return Status::Error("scene '" + scene.name + "': no camera loop keeps " + std::to_string(opt.clearance_m) +
                       " m clearance from the furniture (try another --seed)");
}

}  // namespace unislam::synth
