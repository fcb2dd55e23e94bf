#pragma once
// The static geometry of the synthetic room: boxes with one texture per face. World frame: z up,
// floor at z = 0, room centred on the origin in x and y. The room box is seen from inside, every
// other box from outside.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "drivers/synthetic/texture.hpp"

namespace splatmap::synthetic {

/// Face of a box with normal along `axis` (0 = x, 1 = y, 2 = z), on the negative side or not.
/// Faces are numbered +x, -x, +y, -y, +z, -z.
constexpr int face_index(int axis, bool negative) { return 2 * axis + (negative ? 1 : 0); }

/// Texture axes (u, v) of faces with normal along `axis`: x-faces (y, z), y-faces (x, z),
/// z-faces (x, y); so v points up on vertical faces. Coordinates run from the box's min corner.
constexpr std::array<int, 2> face_uv_axes(int axis) {
  return axis == 0 ? std::array<int, 2>{1, 2}
                   : (axis == 1 ? std::array<int, 2>{0, 2} : std::array<int, 2>{0, 1});
}

struct SceneBox {
  std::string name;                                    ///< e.g. "table", "shelf"
  Eigen::Vector3d center_w = Eigen::Vector3d::Zero();  ///< centre in world, metres
  Eigen::Vector3d half_m = Eigen::Vector3d::Ones();    ///< half extents along the box axes, metres
  double yaw_rad = 0.0;                                ///< box axes rotated about world z, radians
  std::array<int, 6> texture{};                        ///< Scene::textures index of each face

  /// Rotation R_w_b from box axes to world.
  Eigen::Matrix3d rotation() const;
};

struct Scene {
  SceneBox room;                    ///< walls, floor and ceiling, seen from inside
  std::vector<SceneBox> furniture;  ///< static boxes in the room
  SceneBox person;                  ///< the optional moving object, at its rest position
  std::vector<Texture> textures;    ///< referenced by SceneBox::texture
};

/// The default room (6 x 5 x 3 m) with a table, cabinet, shelf, sofa, crate and sideboard, and a
/// 0.5 x 0.3 x 1.75 m person. Geometry is fixed; textures and colours follow `seed`.
Scene make_room_scene(uint64_t seed);

}  // namespace splatmap::synthetic
