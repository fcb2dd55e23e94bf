#pragma once
// Ray-box intersection kernels of the ray caster (internal to drivers/synthetic). Rays are
// intersected kBlock pixels at a time, so a box is culled once per block, and the per-pixel work
// is branch-free selects (no mispredictions at silhouettes).

#include <array>
#include <cstdint>
#include <limits>

#include "drivers/synthetic/scene.hpp"

namespace splatmap::synthetic {

constexpr int kBlock = 8;  // pixels intersected together
constexpr float kInf = std::numeric_limits<float>::infinity();

/// One box as seen from this frame's camera, in float for the inner loops.
struct BoxView {
  const SceneBox* box = nullptr;
  std::array<float, 9> m{};              ///< R_b_c, row-major: ray in box axes = m * (x/z, y/z, 1)
  std::array<float, 3> o{};              ///< camera centre in box coordinates, metres
  std::array<float, 3> h{};              ///< half extents, metres
  int u0 = 0, u1 = -1, v0 = 0, v1 = -1;  ///< pixels whose rays can hit the box (inclusive)
  bool is_person = false;
};

/// Nearest hits of kBlock neighbouring pixels of one row.
struct BlockHits {
  std::array<float, kBlock> t;       ///< ray parameter = depth along the optical axis (ray z = 1)
  std::array<int32_t, kBlock> slot;  ///< row slot of the hit box (0 = room)
  std::array<int32_t, kBlock> face;  ///< face index, see face_index()
};

// One axis of the room-exit test: keeps the nearer of the current and this axis's wall.
inline void exit_axis(const BoxView& b, const std::array<float, 3>& base, int k, float x,
                      float& best, int32_t& face) {
  const float d = b.m[3 * k] * x + base[k];
  const float inv = 1.0f / d;  // +-inf for d = +-0: that wall is never the nearest
  const float t = ((inv > 0.0f ? b.h[k] : -b.h[k]) - b.o[k]) * inv;
  const bool nearer = t < best;
  best = nearer ? t : best;
  face = nearer ? 2 * k + (inv > 0.0f ? 0 : 1) : face;
}

// One axis (slab) of the box-entry test.
inline void slab_axis(const BoxView& b, const std::array<float, 3>& base, int k, float x,
                      float& t_near, float& t_far, int32_t& face) {
  const float d = b.m[3 * k] * x + base[k];
  const float inv = 1.0f / d;
  const float t0 = (-b.h[k] - b.o[k]) * inv, t1 = (b.h[k] - b.o[k]) * inv;
  const float lo = t0 < t1 ? t0 : t1, hi = t0 < t1 ? t1 : t0;
  const bool enters = lo > t_near;
  t_near = enters ? lo : t_near;
  face = enters ? 2 * k + (inv > 0.0f ? 1 : 0) : face;  // d > 0 enters the negative face
  t_far = hi < t_far ? hi : t_far;
}

/// Exit points from inside box `b` (the room): base = m * (0, y/z, 1), x = x/z of the pixels.
inline void hit_inside_block(const BoxView& b, const std::array<float, 3>& base, const float* x,
                             BlockHits& hits) {  // x: [kBlock]
  for (int j = 0; j < kBlock; ++j) {
    float best = kInf;
    int32_t face = 0;
    exit_axis(b, base, 0, x[j], best, face);
    exit_axis(b, base, 1, x[j], best, face);
    exit_axis(b, base, 2, x[j], best, face);
    hits.t[j] = best;
    hits.slot[j] = 0;
    hits.face[j] = face;
  }
}

/// Entry points into box `b` from outside, kept where nearer than the current hits.
inline void hit_outside_block(const BoxView& b, const std::array<float, 3>& base, int32_t slot,
                              const float* x, BlockHits& hits) {  // x: [kBlock]
  for (int j = 0; j < kBlock; ++j) {
    float t_near = 0.0f, t_far = hits.t[j];
    int32_t face = -1;
    slab_axis(b, base, 0, x[j], t_near, t_far, face);
    slab_axis(b, base, 1, x[j], t_near, t_far, face);
    slab_axis(b, base, 2, x[j], t_near, t_far, face);
    const bool hit = face >= 0 && t_near <= t_far;
    hits.t[j] = hit ? t_near : hits.t[j];
    hits.slot[j] = hit ? slot : hits.slot[j];
    hits.face[j] = hit ? face : hits.face[j];
  }
}

}  // namespace splatmap::synthetic
