// Procedural indoor scenes in metres (world z up, floor at z = 0): a closed room seen from inside
// with furniture, thin structures and small objects, coloured by procedural solid textures.
// Everything derives from the scene name and a seed, so a scene is reproducible bit for bit.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "core/se3.h"
#include "core/status.h"
#include "datasets/synth/texture.h"

namespace unislam::synth {

// A thin cylindrical part (table leg, chair post, lamp pole, rod) as built: its axis from a to b
// and radius. Tests check that the mesh really has surface at this radius around the axis.
struct ThinPart {
  std::string name;
  Vec3d a = Vec3d::Zero(), b = Vec3d::Zero();
  double radius_m = 0;
};

struct SceneOptions {
  std::string name = "room";  // one of scene_names()
  uint64_t seed = 0;          // varies room size, layout and textures
  double max_edge_m = 0.05;   // no triangle edge longer than this (vertex colours sample finely)
};

struct SynthScene {
  std::string name;
  uint64_t seed = 0;
  TriangleMesh mesh;                   // ground truth with vertex colours (normals face the camera side)
  std::vector<uint16_t> face_material; // material id per face
  std::vector<Material> materials;
  Vec3d room_lo = Vec3d::Zero(), room_hi = Vec3d::Zero();  // inner room box (m)
  std::vector<ThinPart> thin_parts;
  // Free region for the camera: centre of the room's open floor area and the half-extents of an
  // axis-aligned ellipse the path may use (tall furniture stays outside it).
  Vec3d free_center = Vec3d::Zero();
  Eigen::Vector2d free_half = Eigen::Vector2d::Zero();

  // Colour of face `face` at world point p (the exact texture, not the vertex colours).
  Vec3f color_at(int32_t face, const Vec3f& p_world) const {
    return shade(materials[face_material[face]], p_world);
  }
};

// Names of the built-in scenes, and a one-line description of each.
std::vector<std::string> scene_names();
std::string scene_description(const std::string& name);

// Builds a scene; an error names the unknown scene and lists the known ones.
Result<SynthScene> make_scene(const SceneOptions& options);

}  // namespace unislam::synth
