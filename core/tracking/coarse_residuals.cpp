#include "core/tracking/coarse_residuals.hpp"

#include <cmath>

namespace splatmap::coarse {

namespace {

constexpr float kMinPointZ = 1e-3f;  // associated points must be this far in front, metres
// Rows of [J | r] buffered (in double) before they join the normal equations: 16 blocks of
// geometric and photometric rows.
constexpr int kChunkRows = 32 * kPointBlock;

using Block = Eigen::Array<float, kPointBlock, 1>;
using BlockD = Eigen::Array<double, kPointBlock, 1>;

/// Float intrinsics of the model maps of one level.
struct Intrinsics {
  float fx, fy, cx, cy, fx_inv, fy_inv;
  int w, h;
  explicit Intrinsics(const PinholeCamera& c)
      : fx(static_cast<float>(c.fx)),
        fy(static_cast<float>(c.fy)),
        cx(static_cast<float>(c.cx)),
        cy(static_cast<float>(c.cy)),
        fx_inv(static_cast<float>(1.0 / c.fx)),
        fy_inv(static_cast<float>(1.0 / c.fy)),
        w(c.width),
        h(c.height) {}
};

/// One block of points after projective association (structure of arrays). Entries of points
/// that are not associated are zero, so the arithmetic on whole blocks stays finite.
struct AssociatedBlock {
  Block X, Y, Z, inv_z;      // P = T_m_c p_c and 1 / z
  Block u, v;                // continuous pixel of P in the model maps
  Block dx, dy, dz;          // P - v_m (nearest model vertex)
  Block nx, ny, nz;          // n_m, zero without normal
  Block geo;                 // 1 where associated and a normal exists, else 0
  Block photo;               // 1 where associated and the photometric sample exists, else 0
  Block gray_m, gx_m, gy_m;  // bilinear model intensity and gradient at (u, v)
  int num_covered = 0;       // points that land on a model pixel with depth (map coverage)
  int num_assoc = 0, num_geo = 0, num_photo = 0;
};

/// P, 1 / z and (u, v) of the points of block `b` (whole-block arithmetic).
void transform_block(const FramePoints& pts, int b, const Eigen::Matrix3f& R,
                     const Eigen::Vector3f& t, const Intrinsics& K, AssociatedBlock& a) {
  using Map = Eigen::Map<const Block>;
  const Map x(pts.x.data() + b), y(pts.y.data() + b), z(pts.z.data() + b);
  a.X = R(0, 0) * x + R(0, 1) * y + R(0, 2) * z + t.x();
  a.Y = R(1, 0) * x + R(1, 1) * y + R(1, 2) * z + t.y();
  a.Z = R(2, 0) * x + R(2, 1) * y + R(2, 2) * z + t.z();
  a.inv_z = a.Z.max(kMinPointZ).inverse();
  a.u = K.fx * a.X * a.inv_z + K.cx;
  a.v = K.fy * a.Y * a.inv_z + K.cy;
}

/// Bilinear sample of the model intensity and gradient at (u, v) into entry i of `a`; false
/// where (u, v) is outside or a corner's gradient is undefined.
bool sample_photo(const LevelView& level, const Intrinsics& K, int i, AssociatedBlock& a) {
  const float u = a.u[i], v = a.v[i];
  if (!(u >= 0.0f && v >= 0.0f)) return false;
  const int x0 = static_cast<int>(u);  // floor (u >= 0)
  const int y0 = static_cast<int>(v);
  if (x0 + 1 >= K.w || y0 + 1 >= K.h) return false;
  const PhotoTexel* r0 = level.photo.data() + static_cast<size_t>(y0) * K.w + x0;
  const PhotoTexel* r1 = r0 + K.w;
  if (r0[0].ok == 0.0f) return false;  // ok of the whole 2x2 block
  const float ax = u - static_cast<float>(x0);
  const float ay = v - static_cast<float>(y0);
  const float w00 = (1 - ax) * (1 - ay), w01 = ax * (1 - ay), w10 = (1 - ax) * ay, w11 = ax * ay;
  a.gray_m[i] = w00 * r0[0].gray + w01 * r0[1].gray + w10 * r1[0].gray + w11 * r1[1].gray;
  a.gx_m[i] = w00 * r0[0].gx + w01 * r0[1].gx + w10 * r1[0].gx + w11 * r1[1].gx;
  a.gy_m[i] = w00 * r0[0].gy + w01 * r0[1].gy + w10 * r1[0].gy + w11 * r1[1].gy;
  return true;
}

/// Nearest-pixel projective association (KinectFusion) of the points of block `b`, within
/// sqrt(max_dist2) of the model vertex, and their photometric samples (per point).
void associate_block(const LevelView& level, int b, const Intrinsics& K,
                     const ResidualParams& params, AssociatedBlock& a) {
  const float u_end = static_cast<float>(K.w) - 0.5f;
  const float v_end = static_cast<float>(K.h) - 0.5f;
  const float* weight = level.points->weight.data() + b;
  a.num_covered = a.num_assoc = a.num_geo = a.num_photo = 0;
  a.dx = a.dy = a.dz = a.nx = a.ny = a.nz = Block::Zero();
  a.geo = a.photo = a.gray_m = a.gx_m = a.gy_m = Block::Zero();
  for (int i = 0; i < kPointBlock; ++i) {
    const float u = a.u[i], v = a.v[i];
    if (!(weight[i] > 0.0f) || !(a.Z[i] > kMinPointZ)) continue;
    if (!(u >= -0.5f && u < u_end && v >= -0.5f && v < v_end)) continue;
    const int ui = static_cast<int>(u + 0.5f);  // round (the argument is >= 0)
    const int vi = static_cast<int>(v + 0.5f);
    const GeoTexel& m = level.geo[static_cast<size_t>(vi) * K.w + ui];
    if (!(m.z > 0.0f)) continue;
    ++a.num_covered;
    const float dx = a.X[i] - (static_cast<float>(ui) - K.cx) * K.fx_inv * m.z;
    const float dy = a.Y[i] - (static_cast<float>(vi) - K.cy) * K.fy_inv * m.z;
    const float dz = a.Z[i] - m.z;
    if (!(dx * dx + dy * dy + dz * dz <= params.max_dist2_m2)) continue;
    ++a.num_assoc;
    a.dx[i] = dx;
    a.dy[i] = dy;
    a.dz[i] = dz;
    if (m.nx != 0.0f || m.ny != 0.0f || m.nz != 0.0f) {
      a.nx[i] = m.nx;
      a.ny[i] = m.ny;
      a.nz[i] = m.nz;
      a.geo[i] = 1.0f;
      ++a.num_geo;
    }
    if (sample_photo(level, K, i, a)) {
      a.photo[i] = 1.0f;
      ++a.num_photo;
    }
  }
}

/// Calls fn(block_start, associated_block) for every block with a covered point.
template <class Fn>
void for_each_block(const LevelView& level, const SE3& T_m_c, const ResidualParams& params,
                    Fn&& fn) {
  const Eigen::Matrix3f R = T_m_c.rotation_matrix().cast<float>();
  const Eigen::Vector3f t = T_m_c.translation().cast<float>();
  const Intrinsics K(level.model_camera);
  AssociatedBlock a;
  for (int b = 0; b < level.points->padded(); b += kPointBlock) {
    transform_block(*level.points, b, R, t, K, a);
    associate_block(level, b, K, params, a);
    if (a.num_covered > 0) fn(b, a);
  }
}

/// Huber weight of scaled residuals: 1 within k, k / |r| beyond.
Block huber_weight(const Block& r_scaled, float k) { return k / r_scaled.abs().max(k); }

/// Blocks of rows sqrt(w) [J | r] (column-major chunk, double), flushed into the upper triangle
/// of A = sum w [J r]^T [J r] (7x7). Rows of weight 0 add nothing.
class Accumulator {
 public:
  /// Residuals r with Jacobians [j, P x j] (translation, rotation part) and weights w.
  void add(const Block& jx, const Block& jy, const Block& jz, const AssociatedBlock& a,
           const Block& r, const Block& w) {
    const Block s = w.sqrt();
    const Block tx = s * jx, ty = s * jy, tz = s * jz;
    column(0) = tx.cast<double>();
    column(1) = ty.cast<double>();
    column(2) = tz.cast<double>();
    column(3) = (a.Y * tz - a.Z * ty).cast<double>();  // P x j
    column(4) = (a.Z * tx - a.X * tz).cast<double>();
    column(5) = (a.X * ty - a.Y * tx).cast<double>();
    column(6) = (s * r).cast<double>();
    n_ += kPointBlock;
    if (n_ == kChunkRows) flush();
  }
  /// Flushes and returns the full symmetric A.
  Eigen::Matrix<double, 7, 7> finish() {
    flush();
    return A_.selfadjointView<Eigen::Upper>();
  }

 private:
  Eigen::Map<BlockD, Eigen::Aligned16> column(int k) {
    return Eigen::Map<BlockD, Eigen::Aligned16>(cols_[k] + n_);
  }
  void flush() {
    using Col = Eigen::Map<const Eigen::VectorXd, Eigen::Aligned16>;
    for (int i = 0; i < 7; ++i) {
      const Col ci(cols_[i], n_);
      for (int j = i; j < 7; ++j) A_(i, j) += ci.dot(Col(cols_[j], n_));
    }
    n_ = 0;
  }

  alignas(64) double cols_[7][kChunkRows];
  Eigen::Matrix<double, 7, 7> A_ = Eigen::Matrix<double, 7, 7>::Zero();
  int n_ = 0;
};

}  // namespace

namespace {

/// Adds the statistics of one associated block to `q` (unscaled residuals).
void add_quality(const AssociatedBlock& a, const Block& gray_c, Quality& q) {
  const Block r_geo = a.nx * a.dx + a.ny * a.dy + a.nz * a.dz;
  const Block r_photo = a.gray_m - gray_c;
  q.num_covered += a.num_covered;
  q.num_inliers += a.num_assoc;
  q.num_geo += a.num_geo;
  q.num_photo += a.num_photo;
  q.sum_geo2_m2 += static_cast<double>((a.geo * r_geo.square()).sum());
  q.sum_photo2 += static_cast<double>((a.photo * r_photo.square()).sum());
}

}  // namespace

void linearize(const LevelView& level, const SE3& T_m_c, const ResidualParams& params,
               NormalEquations& out, Quality* quality) {
  using Map = Eigen::Map<const Block>;
  const FramePoints& pts = *level.points;
  const Intrinsics K(level.model_camera);
  const bool use_photo = params.photo_weight > 0.0f;
  const float sg = params.inv_geo_sigma;
  const float sp = params.inv_photo_sigma;
  Accumulator acc;
  Quality q;
  q.num_points = pts.count;
  int count = 0;
  for_each_block(level, T_m_c, params, [&](int b, const AssociatedBlock& a) {
    const Map weight(pts.weight.data() + b);
    const Map gray_c(pts.gray.data() + b);
    if (quality != nullptr) add_quality(a, gray_c, q);
    if (a.num_assoc == 0) return;
    const Block r_geo = (a.nx * a.dx + a.ny * a.dy + a.nz * a.dz) * sg;
    acc.add(a.nx * sg, a.ny * sg, a.nz * sg, a, r_geo,
            a.geo * weight * huber_weight(r_geo, params.huber_k));
    count += a.num_geo;
    if (!use_photo || a.num_photo == 0) return;
    Block photo = a.photo;
    if (params.min_gradient2 > 0.0f) {
      photo *= ((a.gx_m.square() + a.gy_m.square()) > params.min_gradient2).cast<float>();
    }
    // ESM-style gradient: mean of the model's (at u) and the current frame's (at p).
    const Block gx = 0.5f * (a.gx_m + Map(pts.gx.data() + b));
    const Block gy = 0.5f * (a.gy_m + Map(pts.gy.data() + b));
    // dI/dP = grad I . d pi / dP, pi(P) = (fx x / z + cx, fy y / z + cy).
    const Block jx = gx * (K.fx * sp) * a.inv_z;
    const Block jy = gy * (K.fy * sp) * a.inv_z;
    const Block jz = -(jx * a.X + jy * a.Y) * a.inv_z;
    const Block r_photo = (a.gray_m - gray_c) * sp;
    acc.add(jx, jy, jz, a, r_photo,
            photo * (params.photo_weight * weight) * huber_weight(r_photo, params.huber_k));
    count += static_cast<int>(photo.sum());
  });
  const Eigen::Matrix<double, 7, 7> A = acc.finish();
  out.H = A.topLeftCorner<6, 6>();
  out.b = A.topRightCorner<6, 1>();
  out.cost = A(6, 6);
  out.num_residuals = count;
  if (quality != nullptr) *quality = q;
}

Quality evaluate_quality(const LevelView& level, const SE3& T_m_c, const ResidualParams& params) {
  const FramePoints& pts = *level.points;
  Quality q;
  q.num_points = pts.count;
  for_each_block(level, T_m_c, params, [&](int b, const AssociatedBlock& a) {
    add_quality(a, Eigen::Map<const Block>(pts.gray.data() + b), q);
  });
  return q;
}

}  // namespace splatmap::coarse
