// Riemannian L-BFGS for the augmented-Lagrangian subproblems
// (docs/sdp_solver.md Sec. 3, InnerSolverType::kLbfgs): two-loop recursion,
// vector transport by projection, Armijo backtracking.
#ifndef CERES_IK_SDP_INTERNAL_LBFGS_H_
#define CERES_IK_SDP_INTERNAL_LBFGS_H_

#include "sdp/internal/inner_solver.h"
#include "sdp/internal/model.h"

namespace ceres_ik {
namespace sdp {
namespace internal {

class LbfgsSolver : public InnerSolver {
 public:
  // `model` must outlive the solver.
  LbfgsSolver(const Model& model, int memory)
      : model_(model), memory_(memory) {}

  InnerResult Minimize(Eigen::VectorXd* x, const Eigen::VectorXd& y,
                       double sigma, double tolerance, int max_iterations,
                       Clock::time_point deadline,
                       InnerObserver* observer) override;

 private:
  const Model& model_;
  int memory_;
};

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_SDP_INTERNAL_LBFGS_H_
