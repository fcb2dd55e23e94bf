#pragma once
// Stage 2 of the rasterizer: EWA projection of one Gaussian (mean, Sigma = M M^T) to the image,
// and its VJP to the camera point, to M and to the camera pose (left perturbation, xi = (rho,
// phi)).
//   p_c = R_c_w p_w + t_c_w, mean2d = (fx x/z + cx, fy y/z + cy),
//   Sigma2d = J W Sigma W^T J^T + low_pass I = K K^T + low_pass I, K = J W M, W = R_c_w,
//   J with x/z, y/z clamped (3DGS).

#include <Eigen/Core>

#include "core/geometry/se3.hpp"

namespace splatmap::raster {

/// Camera and pose of one render. S: float (forward pass) or double (backward pass).
template <typename S>
struct ViewParamsT {
  S fx = 0, fy = 0, cx = 0, cy = 0;  ///< intrinsics, pixels
  S lim_x = 0, lim_y = 0;            ///< clamp of x/z and y/z in J (kFrustumClamp * half fov)
  S low_pass_px2 = 0;                ///< added to the Sigma2d diagonal, px^2
  Eigen::Matrix<S, 3, 3> R_c_w = Eigen::Matrix<S, 3, 3>::Identity();
  Eigen::Matrix<S, 3, 1> t_c_w = Eigen::Matrix<S, 3, 1>::Zero();
};
using ViewParams = ViewParamsT<double>;

/// EWA Jacobian d(mean2d)/d(p_c) with x/z and y/z clamped.
template <typename S>
struct EwaJacobianT {
  Eigen::Matrix<S, 2, 3> J;
  S ux = 0, uy = 0;                   ///< clamped x/z, y/z
  bool free_x = true, free_y = true;  ///< false where the ratio was clamped (no gradient)
};

template <typename S>
struct ProjectionT {
  EwaJacobianT<S> ewa;
  Eigen::Matrix<S, 2, 3> T;       ///< J W
  Eigen::Matrix<S, 2, 3> K;       ///< T M, Sigma2d = K K^T + low-pass
  Eigen::Matrix<S, 2, 1> mean2d;  ///< pixels
  Eigen::Matrix<S, 2, 2> cov2d;   ///< Sigma2d including the low-pass term, px^2
  Eigen::Matrix<S, 2, 2> conic;   ///< Sigma2d^-1
};
using Projection = ProjectionT<double>;

/// Projects a Gaussian with camera point p_c (z > 0) and world covariance M M^T.
template <typename S>
ProjectionT<S> project(const ViewParamsT<S>& view, const Eigen::Matrix<S, 3, 1>& p_c,
                       const Eigen::Matrix<S, 3, 3>& M);

/// Per-pixel depth (the depth of maximum response along each pixel's ray, linearised at the
/// mean): z(u) = z + g . (u - mean2d). Along the ray r = (x', y', 1), x' = (u - cx) / fx, the
/// response peaks at t(r) = r^T P p_c / r^T P r (P = Sigma_c^-1, Sigma_c = M_c M_c^T, M_c = W M);
/// at r = p_c / z its derivative is dt/dr = -P p_c z^2 / q, q = p_c^T P p_c, so
///   g = -(z^2 / q) ((P p_c)_x / fx, (P p_c)_y / fy),  computed as h = B^T B p_c, B = M_c^-1.
/// For a flat Gaussian this is the slope of its plane; for a sphere that of the ray-facing
/// surface. Each component is clamped to +-kMaxDepthSlope z / f (grazing planes).
inline constexpr double kMaxDepthSlope = 4.0;

template <typename S>
struct DepthSlopeT {
  Eigen::Matrix<S, 2, 1> g = Eigen::Matrix<S, 2, 1>::Zero();  ///< dz/du, dz/dv, metres per px
  bool free_x = true, free_y = true;  ///< false where the component was clamped
};

template <typename S>
DepthSlopeT<S> depth_slope(const ViewParamsT<S>& view, const Eigen::Matrix<S, 3, 1>& p_c,
                           const Eigen::Matrix<S, 3, 3>& M);

/// VJP of depth_slope(): adds to v_p_c and v_M, and returns A = dL/dW W^T (pose_vjp's form).
Eigen::Matrix3d depth_slope_vjp(const ViewParams& view, const Eigen::Vector3d& p_c,
                                const Eigen::Matrix3d& M, const Eigen::Vector2d& v_g,
                                Eigen::Vector3d& v_p_c, Eigen::Matrix3d& v_M);

/// Gradients of project() plus the depth z = p_c.z. Matrix gradients are dL/dX_ij.
struct ProjectionGrad {
  Eigen::Vector3d v_p_c = Eigen::Vector3d::Zero();
  Eigen::Matrix3d v_M = Eigen::Matrix3d::Zero();
  Eigen::Matrix<double, 2, 3> v_J = Eigen::Matrix<double, 2, 3>::Zero();  ///< dL/dJ (EWA)
};

/// VJP of project(): v_conic is the symmetric matrix gradient dL/dconic_ij.
ProjectionGrad project_vjp(const ViewParams& view, const Eigen::Vector3d& p_c,
                           const Eigen::Matrix3d& M, const Projection& proj,
                           const Eigen::Vector2d& v_mean2d, const Eigen::Matrix2d& v_conic,
                           double v_depth);

/// dL/dxi of one Gaussian for T_c_w(xi) = exp(xi) T_c_w: the mean moves as
/// dp_c/dxi = [I, -[p_c]x] and W = R_c_w as dW = [dphi]x W (T = J W, so dL/dW W^T = J^T v_J,
/// plus `A_extra`, the dL/dW W^T of other uses of W).
Vector6d pose_vjp(const Eigen::Matrix<double, 2, 3>& J, const Eigen::Vector3d& p_c,
                  const Eigen::Vector3d& v_p_c, const Eigen::Matrix<double, 2, 3>& v_J,
                  const Eigen::Matrix3d& A_extra = Eigen::Matrix3d::Zero());

}  // namespace splatmap::raster
