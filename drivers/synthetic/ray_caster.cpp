#include "drivers/synthetic/ray_caster.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "core/common/check.hpp"
#include "drivers/synthetic/parallel_for.hpp"
#include "drivers/synthetic/ray_box.hpp"

namespace splatmap::synthetic {
namespace {

constexpr int kMaxBoxes = 16;     // furniture + person per frame
constexpr double kNearZM = 1e-3;  // corners closer than this disable screen-rectangle culling
constexpr uint8_t kMaskOn = 255;  // mask value where the person is the first hit

// Pixel rectangle that can see the box: around its projected corners; empty when all corners are
// behind the camera, the whole image when only some are (conservative).
void set_screen_rect(const SceneBox& box, const Eigen::Vector3d& center_w, const SE3& T_w_c,
                     const PinholeCamera& cam, BoxView& v) {
  const SE3 T_c_w = T_w_c.inverse();
  const Eigen::Matrix3d R_w_b = box.rotation();
  double u_min = kInf, u_max = -kInf, v_min = kInf, v_max = -kInf;
  int behind = 0;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d corner_b((i & 1 ? 1 : -1) * box.half_m.x(),
                                   (i & 2 ? 1 : -1) * box.half_m.y(),
                                   (i & 4 ? 1 : -1) * box.half_m.z());
    const Eigen::Vector3d p_c = T_c_w * (center_w + R_w_b * corner_b);
    if (p_c.z() < kNearZM) {
      ++behind;
      continue;
    }
    const Eigen::Vector2d uv = cam.project(p_c);
    u_min = std::min(u_min, uv.x()), u_max = std::max(u_max, uv.x());
    v_min = std::min(v_min, uv.y()), v_max = std::max(v_max, uv.y());
  }
  if (behind == 8) return;  // the default rectangle is empty
  if (behind > 0) u_min = v_min = -kInf, u_max = v_max = kInf;
  const auto clamp_px = [](double x, int hi) {
    return static_cast<int>(std::clamp(x, -1.0, static_cast<double>(hi)));
  };
  v.u0 = std::max(0, clamp_px(std::floor(u_min), cam.width) - 1);
  v.u1 = std::min(cam.width - 1, clamp_px(std::ceil(u_max), cam.width) + 1);
  v.v0 = std::max(0, clamp_px(std::floor(v_min), cam.height) - 1);
  v.v1 = std::min(cam.height - 1, clamp_px(std::ceil(v_max), cam.height) + 1);
}

BoxView make_view(const SceneBox& box, const Eigen::Vector3d& center_w, const SE3& T_w_c,
                  const PinholeCamera& cam) {
  BoxView v;
  v.box = &box;
  const Eigen::Matrix3d R_w_b = box.rotation();
  const Eigen::Matrix3d R_b_c = R_w_b.transpose() * T_w_c.rotation_matrix();
  const Eigen::Vector3d o_b = R_w_b.transpose() * (T_w_c.translation() - center_w);
  for (size_t r = 0; r < 3; ++r) {
    for (size_t c = 0; c < 3; ++c) {
      v.m[3 * r + c] = static_cast<float>(R_b_c(static_cast<int>(r), static_cast<int>(c)));
    }
    v.o[r] = static_cast<float>(o_b[static_cast<int>(r)]);
    v.h[r] = static_cast<float>(box.half_m[static_cast<int>(r)]);
  }
  set_screen_rect(box, center_w, T_w_c, cam, v);
  return v;
}

// Every box the camera may see this frame.
struct FrameView {
  BoxView room;
  std::array<BoxView, kMaxBoxes> boxes;
  int count = 0;
};

// Where one frame's pixels go.
struct Outputs {
  cv::Mat& rgb;
  cv::Mat& depth_m;
  const RenderExtras& extras;
};

// The boxes one image row can see (slot 0 = room) with the row's part of their ray directions.
struct RowBoxes {
  std::array<const BoxView*, kMaxBoxes + 1> box{};
  std::array<std::array<float, 3>, kMaxBoxes + 1> base{};  // m * (0, y/z, 1)
  int count = 0;
};

void setup_row(const FrameView& view, float y, int v, RowBoxes& row) {
  auto add = [&](const BoxView& b) {
    auto& base = row.base[static_cast<size_t>(row.count)];
    for (int k = 0; k < 3; ++k) base[k] = b.m[3 * k + 1] * y + b.m[3 * k + 2];
    row.box[static_cast<size_t>(row.count++)] = &b;
  };
  row.count = 0;
  add(view.room);
  for (int i = 0; i < view.count; ++i) {
    const BoxView& b = view.boxes[static_cast<size_t>(i)];
    if (v >= b.v0 && v <= b.v1) add(b);
  }
}

// Colour, depth and extras of pixel u whose nearest hit is (t, slot, face).
inline void shade_pixel(const Scene& scene, const RowBoxes& row, int u, float x, float t, int slot,
                        int face, const Outputs& out, int v) {
  const BoxView& b = *row.box[static_cast<size_t>(slot)];
  const auto& base = row.base[static_cast<size_t>(slot)];
  float d[3];
  for (int k = 0; k < 3; ++k) d[k] = b.m[3 * k] * x + base[k];
  const int axis = face / 2;
  const auto uv = face_uv_axes(axis);
  const float u_m = b.o[uv[0]] + t * d[uv[0]] + b.h[uv[0]];
  const float v_m = b.o[uv[1]] + t * d[uv[1]] + b.h[uv[1]];
  const Texture& tex =
      scene.textures[static_cast<size_t>(b.box->texture[static_cast<size_t>(face)])];
  float colour[3];
  tex.sample(u_m, v_m, colour);
  auto* rgb = out.rgb.ptr<uint8_t>(v) + 3 * u;
  for (int c = 0; c < 3; ++c) rgb[c] = static_cast<uint8_t>(colour[c] + 0.5f);
  out.depth_m.ptr<float>(v)[u] = t;
  if (out.extras.mask) out.extras.mask->ptr<uint8_t>(v)[u] = b.is_person ? kMaskOn : 0;
  if (out.extras.cos_incidence) {
    out.extras.cos_incidence->ptr<float>(v)[u] =
        std::abs(d[axis]) / std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  }
}

// x_over_z: [W padded to a multiple of kBlock], y_over_z: [H].
void render_rows(const Scene& scene, const FrameView& view, const std::vector<float>& x_over_z,
                 const std::vector<float>& y_over_z, int v_begin, int v_end, const Outputs& out) {
  RowBoxes row;
  BlockHits hits;
  const int width = out.rgb.cols;
  for (int v = v_begin; v < v_end; ++v) {
    setup_row(view, y_over_z[static_cast<size_t>(v)], v, row);
    for (int u0 = 0; u0 < width; u0 += kBlock) {
      const float* x = x_over_z.data() + u0;
      hit_inside_block(*row.box[0], row.base[0], x, hits);
      for (int slot = 1; slot < row.count; ++slot) {
        const BoxView& b = *row.box[static_cast<size_t>(slot)];
        if (b.u1 < u0 || b.u0 >= u0 + kBlock) continue;
        hit_outside_block(b, row.base[static_cast<size_t>(slot)], slot, x, hits);
      }
      for (int j = 0; j < kBlock && u0 + j < width; ++j) {
        shade_pixel(scene, row, u0 + j, x[j], hits.t[static_cast<size_t>(j)],
                    hits.slot[static_cast<size_t>(j)], hits.face[static_cast<size_t>(j)], out, v);
      }
    }
  }
}

}  // namespace

RayCaster::RayCaster(const PinholeCamera& camera, int num_threads)
    : camera_(camera), num_threads_(num_threads) {
  SPLATMAP_CHECK(num_threads >= 1, "RayCaster needs num_threads >= 1");
  SPLATMAP_CHECK(!camera.validate() && !camera.has_distortion(),
                 "RayCaster needs a pinhole camera");
  const int padded = (camera.width + kBlock - 1) / kBlock * kBlock;
  x_over_z_.resize(static_cast<size_t>(padded));
  y_over_z_.resize(static_cast<size_t>(camera.height));
  for (int u = 0; u < padded; ++u) {
    x_over_z_[static_cast<size_t>(u)] = static_cast<float>((u - camera.cx) / camera.fx);
  }
  for (int v = 0; v < camera.height; ++v) {
    y_over_z_[static_cast<size_t>(v)] = static_cast<float>((v - camera.cy) / camera.fy);
  }
}

void RayCaster::render(const Scene& scene, const SE3& T_w_c,
                       const std::optional<Eigen::Vector3d>& person_offset_w, cv::Mat& rgb,
                       cv::Mat& depth_m, const RenderExtras& extras) const {
  FrameView view;
  view.room = make_view(scene.room, scene.room.center_w, T_w_c, camera_);
  for (size_t k = 0; k < 3; ++k) {
    SPLATMAP_CHECK(std::abs(view.room.o[k]) < view.room.h[k], "the camera must be inside the room");
  }
  auto add = [&](const SceneBox& box, const Eigen::Vector3d& center_w, bool is_person) {
    SPLATMAP_CHECK(view.count < kMaxBoxes, "too many boxes in the synthetic scene");
    BoxView b = make_view(box, center_w, T_w_c, camera_);
    b.is_person = is_person;
    if (b.u0 <= b.u1 && b.v0 <= b.v1) view.boxes[static_cast<size_t>(view.count++)] = b;
  };
  for (const SceneBox& box : scene.furniture) add(box, box.center_w, false);
  if (person_offset_w) add(scene.person, scene.person.center_w + *person_offset_w, true);

  rgb.create(camera_.height, camera_.width, CV_8UC3);
  depth_m.create(camera_.height, camera_.width, CV_32FC1);
  if (extras.mask) extras.mask->create(camera_.height, camera_.width, CV_8UC1);
  if (extras.cos_incidence) extras.cos_incidence->create(camera_.height, camera_.width, CV_32FC1);
  parallel_for_chunks(camera_.height, num_threads_, [&](int64_t begin, int64_t end, int) {
    render_rows(scene, view, x_over_z_, y_over_z_, static_cast<int>(begin), static_cast<int>(end),
                {rgb, depth_m, extras});
  });
}

}  // namespace splatmap::synthetic
