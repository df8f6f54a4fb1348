// Certificate polish at a nearly optimal point (docs/sdp_solver.md Sec. 4),
// scaled units: a dual correction on the negative eigenspace of S and a
// primal feasibility restoration.
//
// CorrectDual: at a nearly optimal X = Y Y^T the augmented-Lagrangian
// multipliers y are fixed by stationarity S(y) Y ~ 0, but S(y) may keep a
// small negative eigenvalue in directions X has not resolved; the bound
// (8a) then loses lambda_min T_k, and without a trace bound (hinf2: no
// positive definite combination of the constraints exists) it is infinite.
// The correction takes the cluster of eigenpairs (V_k, Lambda_k) of S_k
// below 10 |lambda_min| (all blocks, at most m conditions) and solves
//
//   V_k^T A^*(dy)_k V_k = Lambda_k - max(Lambda_k, margin)   (every k)
//   min ||P A^*(dy) Y||^2 + mu ||dy||^2   (stationarity kept to first order,
//                                   so b^T dy = <A^*(dy), X> stays small)
//
// (equality-constrained least squares in dy), which lifts the negative
// eigenvalues of S(y + dy) = S(y) - A^*(dy) to `margin` and keeps the small
// positive ones next to them (which a correction of the negative ones alone
// rotated into new negative ones: hinf2, block 1: -7.6e-6, 1.2e-7, 6.4e-7).
// The caller evaluates the certificate at y + dy (any y gives a rigorous
// bound) and decides whether to keep it.
//
// RestoreFeasibility: Gauss-Newton steps Y <- R(Y - J^T (J J^T)^{-1} h) on
// h(Y) = A(Y Y^T) - b (J the tangent Jacobian). Where the value function is
// steep (hinf1: multipliers ~1e4 and growing, the dual not attained), the
// ALM iterate at infeasibility 1e-9 lies 3e-5 above the optimum; the
// restored point is feasible to round-off, so its objective is an honest
// one for the gap.
#ifndef CERES_IK_SDP_INTERNAL_DUAL_CORRECTION_H_
#define CERES_IK_SDP_INTERNAL_DUAL_CORRECTION_H_

#include <Eigen/Core>

#include "sdp/internal/model.h"

namespace ceres_ik {
namespace sdp {
namespace internal {

// Largest block (rows) whose S is decomposed densely, the most constraints
// the dense m x m systems are formed for, and the largest dense Jacobian
// (entries, m x num_vars) of RestoreFeasibility.
constexpr int kDualCorrectionMaxBlock = 400;
constexpr int kDualCorrectionMaxConstraints = 1000;
constexpr double kRestoreMaxJacobian = 4e6;

// *y_new = y + dy as above. False when no eigenvalue is negative, a block or
// the problem is too large, or a system is singular.
bool CorrectDual(const Model& model, const Eigen::VectorXd& x,
                 const Eigen::VectorXd& y, double margin,
                 Eigen::VectorXd* y_new);

// Up to `steps` Gauss-Newton steps from x, each kept only if ||h|| falls.
// False when too large or no step was kept.
bool RestoreFeasibility(const Model& model, const Eigen::VectorXd& x, int steps,
                        Eigen::VectorXd* x_new);

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_SDP_INTERNAL_DUAL_CORRECTION_H_
