// Riemannian Newton steps on the augmented Lagrangian judged by the gradient
// norm alone (docs/sdp_solver.md Sec. 3, "Gradient polish"), for when the
// inner solver stops at the round-off floor of L: a trust region or line
// search compares values of L, and with a dense C (gpp100: ~5000 terms, L
// noise ~1e-12 scaled) a decrease g^2 / L is below that noise once
// |grad| ~ 1e-6, far from the 1e-9 the certificate needs. The gradient
// itself is accurate to ~1e-15.
#ifndef CERES_IK_SDP_INTERNAL_GRADIENT_POLISH_H_
#define CERES_IK_SDP_INTERNAL_GRADIENT_POLISH_H_

#include <Eigen/Core>

#include "sdp/internal/clock.h"
#include "sdp/internal/model.h"

namespace ceres_ik {
namespace sdp {
namespace internal {

// eta from CG on Hess eta = -grad (stopped at negative curvature or a
// relative residual of 1e-2), x <- R(x + t eta) with t halved until the
// gradient norm falls by (1 - t / 10) while L does not rise beyond its
// noise; at most max_steps steps. Returns the final (tangent) gradient norm.
double PolishByGradient(const Model& model, Eigen::VectorXd* x,
                        const Eigen::VectorXd& y, double sigma,
                        double tolerance, int max_steps,
                        Clock::time_point deadline);

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_SDP_INTERNAL_GRADIENT_POLISH_H_
