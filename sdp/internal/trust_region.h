// Riemannian trust region with truncated CG (Steihaug-Toint) and the exact
// Hessian of the augmented Lagrangian (hessian.h) for the subproblems
// (docs/sdp_solver.md Sec. 3, InnerSolverType::kTrustRegion).
#ifndef CERES_IK_SDP_INTERNAL_TRUST_REGION_H_
#define CERES_IK_SDP_INTERNAL_TRUST_REGION_H_

#include <Eigen/Core>

#include "sdp/internal/hessian.h"
#include "sdp/internal/inner_solver.h"
#include "sdp/internal/model.h"

namespace ceres_ik {
namespace sdp {
namespace internal {

class TrustRegionSolver : public InnerSolver {
 public:
  // `model` must outlive the solver.
  explicit TrustRegionSolver(const Model& model)
      : model_(model), hessian_(model) {}

  // The radius carries over calls (ResetRadius: sqrt(sum_k n_k) / 8 at the
  // next call).
  InnerResult Minimize(Eigen::VectorXd* x, const Eigen::VectorXd& y,
                       double sigma, double tolerance, int max_iterations,
                       Clock::time_point deadline,
                       InnerObserver* observer) override;

  // Hessian-vector products so far, over all calls.
  long cg_iterations() const { return cg_iterations_; }
  void ResetRadius() { radius_ = 0.0; }

 private:
  // Steihaug-Toint CG on Hess eta = -g within the radius (at most
  // min(num_vars, 500) steps, relative residual min(|g|, 0.1)); heta =
  // Hess eta.
  void TruncatedCg(const Eigen::VectorXd& g, Eigen::VectorXd* eta,
                   Eigen::VectorXd* heta);

  const Model& model_;
  AugmentedLagrangianHessian hessian_;
  double radius_ = 0.0;
  long cg_iterations_ = 0;
  Eigen::VectorXd eta_try_, r_, dlt_, hd_;  // CG scratch
};

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_SDP_INTERNAL_TRUST_REGION_H_
