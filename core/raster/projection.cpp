#include "core/raster/projection.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

// Pose gradient, and what differs from the GS-SLAM supplement (Sec. 1, Eqs. 14-19):
// - Eq. 15 has a typo: the (0, 2) entry of dm/dX^c must be -fx x / z^2 (it prints -fx x / z).
// - Eq. 16 (dX^c/dq) is garbled; we do not use quaternion pose derivatives at all. The pose is
//   perturbed on the left, T_c_w(xi) = exp(xi) T_c_w, so dp_c/dxi = [I, -[p_c]x] exactly.
// - The paper drops the covariance term of the pose gradient (Eq. 18, "can be ignored"). We keep
//   it: Sigma2d depends on the pose through W = R_c_w (dW = [dphi]x W) and through J(p_c); both
//   terms are in pose_vjp() / project_vjp(), so the pose gradient is exact.

namespace splatmap::raster {
namespace {

template <typename S>
EwaJacobianT<S> ewa_jacobian(const ViewParamsT<S>& view, const Eigen::Matrix<S, 3, 1>& p_c) {
  EwaJacobianT<S> e;
  const S inv_z = S(1) / p_c.z();
  const S rx = p_c.x() * inv_z, ry = p_c.y() * inv_z;
  e.ux = std::clamp(rx, -view.lim_x, view.lim_x);
  e.uy = std::clamp(ry, -view.lim_y, view.lim_y);
  e.free_x = e.ux == rx;
  e.free_y = e.uy == ry;
  e.J << view.fx * inv_z, S(0), -view.fx * e.ux * inv_z,  //
      S(0), view.fy * inv_z, -view.fy * e.uy * inv_z;
  return e;
}

}  // namespace

template <typename S>
ProjectionT<S> project(const ViewParamsT<S>& view, const Eigen::Matrix<S, 3, 1>& p_c,
                       const Eigen::Matrix<S, 3, 3>& M) {
  ProjectionT<S> out;
  const S inv_z = S(1) / p_c.z();
  out.mean2d = {view.fx * p_c.x() * inv_z + view.cx, view.fy * p_c.y() * inv_z + view.cy};
  out.ewa = ewa_jacobian(view, p_c);
  // T = J W with J's zeros skipped; Sigma2d = K K^T (symmetric by construction).
  const Eigen::Matrix<S, 3, 3>& W = view.R_c_w;
  out.T.row(0) = out.ewa.J(0, 0) * W.row(0) + out.ewa.J(0, 2) * W.row(2);
  out.T.row(1) = out.ewa.J(1, 1) * W.row(1) + out.ewa.J(1, 2) * W.row(2);
  out.K.noalias() = out.T * M;
  const S xx = out.K.row(0).squaredNorm() + view.low_pass_px2;
  const S yy = out.K.row(1).squaredNorm() + view.low_pass_px2;
  const S xy = out.K.row(0).dot(out.K.row(1));
  out.cov2d << xx, xy, xy, yy;
  const S inv_det = S(1) / (xx * yy - xy * xy);
  out.conic << yy * inv_det, -xy * inv_det, -xy * inv_det, xx * inv_det;
  return out;
}

template ProjectionT<float> project<float>(const ViewParamsT<float>& view,
                                           const Eigen::Vector3f& p_c, const Eigen::Matrix3f& M);
template ProjectionT<double> project<double>(const ViewParamsT<double>& view,
                                             const Eigen::Vector3d& p_c, const Eigen::Matrix3d& M);

template <typename S>
DepthSlopeT<S> depth_slope(const ViewParamsT<S>& view, const Eigen::Matrix<S, 3, 1>& p_c,
                           const Eigen::Matrix<S, 3, 3>& M) {
  DepthSlopeT<S> out;
  const Eigen::Matrix<S, 3, 3> B = (view.R_c_w * M).inverse();
  const Eigen::Matrix<S, 3, 1> w = B * p_c;
  const Eigen::Matrix<S, 3, 1> h = B.transpose() * w;
  const S q = w.squaredNorm();
  if (!(q > S(0)) || !std::isfinite(q)) return out;  // degenerate factor: flat depth
  const S c = p_c.z() * p_c.z() / q;
  const S raw_x = -c * h.x() / view.fx, raw_y = -c * h.y() / view.fy;
  const S lim_x = S(kMaxDepthSlope) * p_c.z() / view.fx;
  const S lim_y = S(kMaxDepthSlope) * p_c.z() / view.fy;
  out.g = {std::clamp(raw_x, -lim_x, lim_x), std::clamp(raw_y, -lim_y, lim_y)};
  out.free_x = out.g.x() == raw_x;
  out.free_y = out.g.y() == raw_y;
  return out;
}

template DepthSlopeT<float> depth_slope<float>(const ViewParamsT<float>& view,
                                               const Eigen::Vector3f& p_c,
                                               const Eigen::Matrix3f& M);
template DepthSlopeT<double> depth_slope<double>(const ViewParamsT<double>& view,
                                                 const Eigen::Vector3d& p_c,
                                                 const Eigen::Matrix3d& M);

Eigen::Matrix3d depth_slope_vjp(const ViewParams& view, const Eigen::Vector3d& p_c,
                                const Eigen::Matrix3d& M, const Eigen::Vector2d& v_g,
                                Eigen::Vector3d& v_p_c, Eigen::Matrix3d& v_M) {
  const Eigen::Matrix3d M_c = view.R_c_w * M;
  const Eigen::Matrix3d B = M_c.inverse();
  const Eigen::Vector3d w = B * p_c;
  const Eigen::Vector3d h = B.transpose() * w;
  const double q = w.squaredNorm();
  if (!(q > 0.0) || !std::isfinite(q)) return Eigen::Matrix3d::Zero();
  const double z = p_c.z(), c = z * z / q;
  const DepthSlopeT<double> slope = depth_slope(view, p_c, M);
  // g_x = -c h_x / fx where free, else +-kMaxDepthSlope z / fx; the same for y.
  Eigen::Vector3d v_h = Eigen::Vector3d::Zero();
  double v_c = 0.0;
  if (slope.free_x) {
    v_h.x() = -c * v_g.x() / view.fx;
    v_c -= h.x() * v_g.x() / view.fx;
  } else {
    v_p_c.z() += (slope.g.x() > 0.0 ? 1.0 : -1.0) * kMaxDepthSlope / view.fx * v_g.x();
  }
  if (slope.free_y) {
    v_h.y() = -c * v_g.y() / view.fy;
    v_c -= h.y() * v_g.y() / view.fy;
  } else {
    v_p_c.z() += (slope.g.y() > 0.0 ? 1.0 : -1.0) * kMaxDepthSlope / view.fy * v_g.y();
  }
  // c = z^2 / q, q = w^T w, h = B^T w, w = B p_c, B = M_c^-1, M_c = W M.
  v_p_c.z() += v_c * 2.0 * z / q;
  const double v_q = -v_c * c / q;
  const Eigen::Vector3d v_w = 2.0 * v_q * w + B * v_h;
  const Eigen::Matrix3d v_B = w * v_h.transpose() + v_w * p_c.transpose();
  v_p_c += B.transpose() * v_w;
  const Eigen::Matrix3d v_Mc = -B.transpose() * v_B * B.transpose();
  v_M += view.R_c_w.transpose() * v_Mc;
  return v_Mc * M_c.transpose();
}

ProjectionGrad project_vjp(const ViewParams& view, const Eigen::Vector3d& p_c,
                           const Eigen::Matrix3d& M, const Projection& proj,
                           const Eigen::Vector2d& v_mean2d, const Eigen::Matrix2d& v_conic,
                           double v_depth) {
  ProjectionGrad g;
  const EwaJacobianT<double>& e = proj.ewa;
  const Eigen::Matrix<double, 2, 3>& T = proj.T;
  const Eigen::Matrix2d& conic = proj.conic;
  // conic = Sigma2d^-1: dL/dSigma2d = -conic v_conic conic.
  const Eigen::Matrix2d v_cov2d = -conic * v_conic * conic;
  // Sigma2d = K K^T with v_cov2d symmetric: v_K = 2 v_cov2d K; K = T M, T = J W.
  const Eigen::Matrix<double, 2, 3> v_K = 2.0 * v_cov2d * proj.K;
  g.v_M = T.transpose() * v_K;
  g.v_J = v_K * M.transpose() * view.R_c_w.transpose();
  const Eigen::Matrix<double, 2, 3>& v_J = g.v_J;

  const double x = p_c.x(), y = p_c.y(), inv_z = 1.0 / p_c.z(), inv_z2 = inv_z * inv_z;
  // J00 = fx/z, J11 = fy/z, J02 = -fx ux/z, J12 = -fy uy/z with u = x/z where not clamped.
  const double dux_dx = e.free_x ? inv_z : 0.0, dux_dz = e.free_x ? -x * inv_z2 : 0.0;
  const double duy_dy = e.free_y ? inv_z : 0.0, duy_dz = e.free_y ? -y * inv_z2 : 0.0;
  g.v_p_c.x() = v_J(0, 2) * (-view.fx * inv_z * dux_dx);
  g.v_p_c.y() = v_J(1, 2) * (-view.fy * inv_z * duy_dy);
  g.v_p_c.z() = -view.fx * inv_z2 * v_J(0, 0) - view.fy * inv_z2 * v_J(1, 1) +
                v_J(0, 2) * view.fx * (e.ux * inv_z2 - inv_z * dux_dz) +
                v_J(1, 2) * view.fy * (e.uy * inv_z2 - inv_z * duy_dz);
  // mean2d = (fx x/z + cx, fy y/z + cy) (unclamped) and depth z.
  g.v_p_c.x() += v_mean2d.x() * view.fx * inv_z;
  g.v_p_c.y() += v_mean2d.y() * view.fy * inv_z;
  g.v_p_c.z() += -(v_mean2d.x() * view.fx * x + v_mean2d.y() * view.fy * y) * inv_z2 + v_depth;
  return g;
}

Vector6d pose_vjp(const Eigen::Matrix<double, 2, 3>& J, const Eigen::Vector3d& p_c,
                  const Eigen::Vector3d& v_p_c, const Eigen::Matrix<double, 2, 3>& v_J,
                  const Eigen::Matrix3d& A_extra) {
  Vector6d v_xi;
  v_xi.head<3>() = v_p_c;
  // Mean: v^T (-[p_c]x dphi) = (p_c x v)^T dphi. W: dL = sum_ij A_ij [dphi]x_ij with
  // A = v_W W^T = J^T v_T W^T = J^T v_J.
  const Eigen::Matrix3d A = J.transpose() * v_J + A_extra;
  v_xi.tail<3>() =
      p_c.cross(v_p_c) + Eigen::Vector3d(A(2, 1) - A(1, 2), A(0, 2) - A(2, 0), A(1, 0) - A(0, 1));
  return v_xi;
}

}  // namespace splatmap::raster
