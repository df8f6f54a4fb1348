// Newton's method on the KKT system of the factored problem at a fixed rank
// (docs/sdp_solver.md Sec. 3.2):
//   min <C, YY^T>  s.t.  A(YY^T) = b,  Y on the manifold,
//   grad_M l(Y; y) = 0,  h(Y) = A(YY^T) - b = 0,  l = <C, YY^T> - y^T h,
// one step solving, in an orthonormal basis B of the tangent space,
//   [B^T (H - W) B + delta I,  B^T J^T] [u ]   [-g]
//   [J B,                     -delta I ] [-dy] = [-h]
// (dense LDL^T) with H = 2 S_y (x) I_r the Euclidean Hessian of l, W the
// Weingarten term (eq. 5), J the constraint Jacobian, then
// Y <- R(Y + B u), y <- y + dy. delta = clamp(|F|, 1e-12, 1e-4) (F the KKT
// residual) regularises the O(r) gauge directions Y Omega (null vectors of
// both H and J) and the near-singular directions of a degenerate SDP
// (not strictly complementary, non-unique optimum), vanishing at a solution.
// A full step whose residual |F|^2 does not fall gets a second-order
// correction (the O(|u|^2) error of the quadratic constraints, the Maratos
// effect), then halvings. The caller adopts the iterate only when it
// converges, and any KKT point it reaches is checked by the certificate: a
// saddle of the rank-r problem shows as lambda_min(S) < 0 and the staircase
// climbs.
#ifndef CERES_IK_SDP_INTERNAL_KKT_NEWTON_H_
#define CERES_IK_SDP_INTERNAL_KKT_NEWTON_H_

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <vector>

#include "sdp/internal/clock.h"
#include "sdp/internal/model.h"

namespace ceres_ik {
namespace sdp {
namespace internal {

struct KktResult {
  int iterations = 0;
  double gradient_norm = 0.0;
  double residual_norm = 0.0;
  bool converged = false;
};

class KktNewtonSolver {
 public:
  // `model` must outlive the solver; verbosity >= 3 logs every step.
  KktNewtonSolver(const Model& model, int verbosity)
      : model_(model), verbosity_(verbosity) {}

  // Largest problem (factor variables + ALM constraints) it is used for.
  // (theta1, 803: 6.8 s with the polish, 1.9 s without, same machine.)
  static constexpr int kMaxDimension = 800;

  bool Applicable() const {
    return model_.num_alm() > 0 &&
           model_.num_vars() + model_.num_alm() <= kMaxDimension;
  }

  // Iterates from (x, y) while the KKT residual falls; returns the result
  // and leaves (x, y) at the last accepted iterate. converged: ||g|| <=
  // gradient_tolerance and ||h|| <= feasibility_tolerance (scaled units).
  KktResult Solve(Eigen::VectorXd* x, Eigen::VectorXd* y,
                  double gradient_tolerance, double feasibility_tolerance,
                  int max_iterations, Clock::time_point deadline);

  // Multipliers at a KKT point x: y = y_anchor + z with z minimising
  // |grad_M l(x; y_anchor + z)|^2 + mu |z|^2 (linear least squares in z).
  // Newton's dy is arbitrary (up to 1 / eps) along dependent constraints,
  // which leaves grad l unchanged but spoils S_y and the bound (truss1);
  // anchored at the augmented-Lagrangian multipliers those components are
  // kept as the ALM left them.
  void LeastSquaresMultipliers(const Eigen::VectorXd& x,
                               const Eigen::VectorXd& y_anchor,
                               Eigen::VectorXd* y);

 private:
  // ||P grad l(Y; y)|| and ||h(Y)|| (scaled).
  void Residual(const Eigen::VectorXd& x, const Eigen::VectorXd& y, double* gn,
                double* hn) const;

  struct Segment {
    int var_offset = 0, var_count = 0, tan_offset = 0;
    Eigen::MatrixXd Q;  // var_count x tangent dimension, orthonormal
  };

  // Orthonormal tangent basis, block diagonal by row groups.
  void TangentBasis(const Eigen::VectorXd& x);

  // Computes the Newton step; false when the factorisation fails.
  bool Step(const Eigen::VectorXd& x, const Eigen::VectorXd& y,
            Eigen::VectorXd* u, Eigen::VectorXd* dy);

  // Solves K [uc; w] = [0; -h] with the last factorisation (ambient uc).
  void Correction(const Eigen::VectorXd& h, Eigen::VectorXd* uc) const;

  const Model& model_;
  std::vector<Segment> segments_;
  int tangent_dim_ = 0;
  Eigen::MatrixXd H_, J_, HB_, JB_, K_;
  Eigen::LDLT<Eigen::MatrixXd> ldlt_;
  int verbosity_ = 0;
  double reg_ = 1e-10;
};

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_SDP_INTERNAL_KKT_NEWTON_H_
