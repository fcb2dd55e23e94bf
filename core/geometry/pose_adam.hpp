#pragma once
// Adam (Kingma & Ba defaults) on a pose increment xi = (rho, phi) (se3.hpp), re-linearised at
// xi = 0 every step: the fine tracker's pose and the mapper's keyframe pose refinement.

#include <cmath>

#include "core/geometry/se3.hpp"

namespace splatmap {

struct PoseAdam {
  static constexpr double kBeta1 = 0.9;    ///< first-moment decay
  static constexpr double kBeta2 = 0.999;  ///< second-moment decay
  /// Denominator guard. Pose gradients of the mean L1 losses are O(1e-2..1e1) per unit (m, rad)
  /// on the scenes measured, so 1e-8 never dominates sqrt(v) unless a direction has no signal.
  static constexpr double kEps = 1e-8;

  Vector6d m = Vector6d::Zero();
  Vector6d v = Vector6d::Zero();
  int t = 0;

  void reset() { *this = PoseAdam{}; }
  /// The step for gradient dL/dxi with per-component rates `lr`: lr (.) m_hat / (sqrt(v_hat) +
  /// eps). Apply it as T(new) = exp(-step) * T.
  Vector6d step(const Vector6d& grad, const Vector6d& lr) {
    ++t;
    m = kBeta1 * m + (1.0 - kBeta1) * grad;
    v = kBeta2 * v + (1.0 - kBeta2) * grad.cwiseAbs2();
    const double c1 = 1.0 - std::pow(kBeta1, t);
    const double c2 = 1.0 - std::pow(kBeta2, t);
    const Vector6d denom = ((v / c2).cwiseSqrt().array() + kEps).matrix();
    return lr.cwiseProduct((m / c1).cwiseQuotient(denom));
  }
};

}  // namespace splatmap
