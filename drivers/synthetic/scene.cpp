#include "drivers/synthetic/scene.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <numbers>

#include "drivers/synthetic/materials.hpp"
#include "drivers/synthetic/random.hpp"

namespace splatmap::synthetic {
namespace {

constexpr double kRoomTexelM = 0.01;     // texel size of walls, floor and ceiling
constexpr double kObjectTexelM = 0.005;  // texel size of furniture and person
constexpr double kAmbient = 0.62;        // shading: ambient part
constexpr double kDiffuse = 0.38;        // shading: Lambertian part under kLightDir
constexpr double kDegToRad = std::numbers::pi / 180.0;
const Eigen::Vector3d kLightDir = Eigen::Vector3d(0.35, -0.45, 0.82).normalized();  // to light

struct BoxSpec {
  const char* name;
  Eigen::Vector3d center_w;
  Eigen::Vector3d half_m;
  double yaw_deg;
  Material sides;         // material of every face but `special_face`
  int special_face = -1;  // face with the `special` material (a cabinet's front...), -1 none
  Material special = Material::kWood;
  bool inside = false;  // true for the room: faces are seen from inside
};

constexpr int kFacePlusX = face_index(0, false), kFaceMinusX = face_index(0, true);
constexpr int kFaceMinusY = face_index(1, true), kFacePlusZ = face_index(2, false);

// The room: 6 x 5 x 3 m, floor at z = 0. Walls plaster, ceiling tiles, floor planks.
BoxSpec room_spec() {
  return {"room", {0.0, 0.0, 1.5}, {3.0, 2.5, 1.5}, 0.0, Material::kPlaster, -1, Material::kPlaster,
          true};
}

// Table top and legs.
constexpr double kTableHalfXM = 0.6, kTableHalfYM = 0.4, kTableTopHalfM = 0.025;
constexpr double kTableHeightM = 0.75;  // centre of the top
constexpr double kLegHalfM = 0.025, kLegInsetM = 0.05;

std::vector<BoxSpec> furniture_specs() {
  using M = Material;
  constexpr Material kPaint = M::kPaintedPanel;
  const Eigen::Vector3d table_half(kTableHalfXM, kTableHalfYM, kTableTopHalfM);
  std::vector<BoxSpec> s = {
      {"table", {0.0, 0.0, kTableHeightM}, table_half, 0.0, M::kWood},
      {"cabinet", {2.65, -1.0, 0.5}, {0.3, 0.5, 0.5}, 0.0, M::kWood, kFaceMinusX, kPaint},
      {"shelf", {-2.78, 0.6, 1.0}, {0.2, 0.7, 1.0}, 0.0, M::kWood, kFacePlusX, M::kBookshelf},
      {"sofa", {0.3, -2.08, 0.4}, {0.95, 0.4, 0.4}, 0.0, M::kFabric},
      {"crate", {-2.0, -1.7, 0.35}, {0.35, 0.3, 0.35}, 30.0, M::kWood},
      {"sideboard", {2.2, 1.95, 0.45}, {0.55, 0.3, 0.45}, -20.0, M::kWood, kFaceMinusY, kPaint},
  };
  const double leg_half_z = (kTableHeightM - kTableTopHalfM) / 2;
  for (double sx : {-1.0, 1.0}) {
    for (double sy : {-1.0, 1.0}) {
      const Eigen::Vector3d c(sx * (kTableHalfXM - kLegInsetM), sy * (kTableHalfYM - kLegInsetM),
                              leg_half_z);
      s.push_back({"table leg", c, {kLegHalfM, kLegHalfM, leg_half_z}, 0.0, M::kWood});
    }
  }
  return s;
}

// Shoulders (0.5 m) along the box x axis, turned 90 degrees to face across its walk along x.
BoxSpec person_spec() {
  return {"person",   {-0.25, 1.75, 0.875}, {0.25, 0.15, 0.875}, 90.0, Material::kClothing,
          kFacePlusZ, Material::kFabric};
}

Material face_material(const BoxSpec& spec, int face) {
  if (face == spec.special_face) return spec.special;
  if (!spec.inside) return spec.sides;
  if (face == face_index(2, false)) return Material::kCeilingTiles;
  if (face == face_index(2, true)) return Material::kWoodFloor;
  return spec.sides;
}

SceneBox build_box(const BoxSpec& spec, uint64_t seed, std::vector<Texture>& textures) {
  SceneBox box;
  box.name = spec.name;
  box.center_w = spec.center_w;
  box.half_m = spec.half_m;
  box.yaw_rad = spec.yaw_deg * kDegToRad;
  const Eigen::Matrix3d R_w_b = box.rotation();
  const double texel_m = spec.inside ? kRoomTexelM : kObjectTexelM;
  for (int axis = 0; axis < 3; ++axis) {
    const auto uv = face_uv_axes(axis);
    for (bool negative : {false, true}) {
      const int face = face_index(axis, negative);
      const bool points_negative = negative != spec.inside;  // room normals point inwards
      const Eigen::Vector3d n_w = R_w_b.col(axis) * (points_negative ? -1.0 : 1.0);
      const double shade = kAmbient + kDiffuse * std::max(0.0, n_w.dot(kLightDir));
      Rng rng(hash64(seed, textures.size()));
      box.texture[static_cast<size_t>(face)] = static_cast<int>(textures.size());
      textures.push_back(make_material(face_material(spec, face), 2 * spec.half_m[uv[0]],
                                       2 * spec.half_m[uv[1]], texel_m, shade, rng));
    }
  }
  return box;
}

}  // namespace

Eigen::Matrix3d SceneBox::rotation() const {
  return Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

Scene make_room_scene(uint64_t seed) {
  Scene scene;
  scene.room = build_box(room_spec(), seed, scene.textures);
  for (const BoxSpec& spec : furniture_specs()) {
    scene.furniture.push_back(build_box(spec, seed, scene.textures));
  }
  scene.person = build_box(person_spec(), seed, scene.textures);
  return scene;
}

}  // namespace splatmap::synthetic
