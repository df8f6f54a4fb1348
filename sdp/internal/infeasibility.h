// Certificates of primal infeasibility (Farkas; docs/sdp_solver.md Sec. 4.1).
//
// {X : A(X) = b, X_k PSD / non-negative} is empty exactly when the
// feasibility problem  min <0, X>  s.t. the same constraints  has no
// feasible point, and any rigorous lower bound above 0 on that problem's
// optimum proves it (a feasible X would give 0 >= bound). The bound is the
// certificate's (eq. 8, 8a, 9) with C = 0, at a direction y: b^T y plus the
// manifold groups' terms, corrected by lambda_min(-A^*(y) - Lambda) times the
// trace bound. Where the augmented Lagrangian cannot reach feasibility its
// residual r = A(X) - b and its multipliers (which grow along -r) point along
// such a y: at a least-squares point X of ||A(X) - b|| over the cone,
// A^*(-r) is negative semidefinite on X's range and b^T (-r) = ||r||^2 > 0.
#ifndef CERES_IK_SDP_INTERNAL_INFEASIBILITY_H_
#define CERES_IK_SDP_INTERNAL_INFEASIBILITY_H_

#include <Eigen/Core>
#include <limits>
#include <memory>
#include <vector>

#include "sdp/eigensolver.h"
#include "sdp/internal/model.h"
#include "sdp/problem.h"

namespace ceres_ik {
namespace sdp {
namespace internal {

struct FarkasCertificate {
  // Rigorous lower bound on min <0, X> over the feasible set at y (scaled
  // units, ||y|| = 1); > 0 proves the set empty. -inf: no bound.
  double bound = -std::numeric_limits<double>::infinity();
  Eigen::VectorXd y;  // ALM-constraint multipliers, scaled units, ||y|| = 1
  double min_eigenvalue = 0.0;  // min_k lambda_min of the slack at y
};

// The problem's constraints without its objective, compiled once (the same
// layout and scaling as the solver's model: Model::Build scales constraints
// and LP columns from the constraints alone).
class InfeasibilityTest {
 public:
  InfeasibilityTest(const Problem& problem, bool boundary);

  // The best certificate over the candidate directions (each normalized;
  // zero or non-finite ones are skipped) at the factors x of `model` (the
  // solver's model, for the ranks). bound = -inf if the constraints could
  // not be compiled or no candidate gives a bound.
  FarkasCertificate Test(const Model& model, const Eigen::VectorXd& x,
                         const std::vector<Eigen::VectorXd>& candidates,
                         const MinEigenOptions& eig_options);

 private:
  const Problem& problem_;
  const bool boundary_;
  std::unique_ptr<Model> constraints_;  // built on first Test
  bool built_ = false;
};

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_SDP_INTERNAL_INFEASIBILITY_H_
