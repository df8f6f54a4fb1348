// The Riemannian Hessian of the augmented Lagrangian at a fixed point
// (docs/sdp_solver.md eq. 4, 5):
//   Hess L[U] = Proj(2 S_lambda U + 2 sigma sum_i <A_i, YU^T + UY^T> A_i Y
//                    - W(U)),
// lambda = y - sigma (A(X) - b), W the Weingarten term of the row groups.
// Used by the truncated CG of the trust region and of the gradient polish.
#ifndef CERES_IK_SDP_INTERNAL_HESSIAN_H_
#define CERES_IK_SDP_INTERNAL_HESSIAN_H_

#include <Eigen/Core>
#include <vector>

#include "sdp/internal/model.h"

namespace ceres_ik {
namespace sdp {
namespace internal {

class AugmentedLagrangianHessian {
 public:
  explicit AugmentedLagrangianHessian(const Model& model) : model_(model) {}

  // Fixes the point: x (referenced until the next call, must not change
  // meanwhile), multipliers y, penalty sigma, residual = A(X) - b at x and
  // grad_e the Euclidean gradient of L at x.
  void Linearize(const Eigen::VectorXd& x, const Eigen::VectorXd& y,
                 double sigma, const Eigen::VectorXd& residual,
                 const Eigen::VectorXd& grad_e);

  // RMS eigenvalue of 2 S_lambda, sqrt(sum_k ||2 S_k||_F^2 / sum_k n_k): the
  // curvature scale of the Hessian without its penalty term.
  double CurvatureScale() const;

  // *out = Hess L[u] (a tangent vector).
  void Apply(const Eigen::VectorXd& u, Eigen::VectorXd* out);
  // The point of the last Linearize (referenced, not copied).
  const Eigen::VectorXd* point() const { return x_; }

 private:
  const Model& model_;
  const Eigen::VectorXd* x_ = nullptr;
  double sigma_ = 0.0;
  std::vector<std::vector<double>> coef_;
  std::vector<std::vector<Eigen::MatrixXd>> wein_;
  Eigen::VectorXd lin_, w_;  // scratch
};

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_SDP_INTERNAL_HESSIAN_H_
