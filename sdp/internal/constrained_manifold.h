// Every linear constraint on the manifold (docs/sdp_solver.md Sec. 3.4):
// instead of the augmented Lagrangian, minimise f(Y) = <C, Y Y^T> over
//
//   M = {Y on the base manifold (row groups) : h(Y) = A(Y Y^T) - b = 0},
//
// a smooth manifold where the Jacobian J of h (row i: 2 A_i Y, sparse),
// restricted to the base tangent space, has full row rank (LICQ; Boumal,
// Voroninski and Bandeira 2018, "smooth SDPs"). With P_b the base tangent
// projection and G = J P_b J^T (m x m):
//
//   tangent projection  P(V) = V - P_b J^T G^{-1} J V   (V tangent to the base)
//   multipliers         y = G^{-1} J P_b grad f          (least squares)
//   Riemannian gradient P_b(2 (C - sum_i y_i A_i) Y)
//   Riemannian Hessian  P(2 S_y U - W(U)),  S_y = C - sum_i y_i A_i
//
// (W the base manifold's Weingarten term of the Euclidean gradient of the
// Lagrangian; S_y is the certificate matrix of eq. 6 up to Lambda), and
// the retraction R_b(Y + eta) followed by chord Gauss-Newton steps
// Y <- R_b(Y - P_b J^T G^{-1} h) with G of the base point. No penalty, no
// outer iterations; y is what the certificate uses.
//
// Supported blocks: free rows, identity groups Y_I Y_I^T = t I of any size
// (sphere rows, Stiefel groups; P_b(V_I) = V_I - sym(V_I Y_I^T) Y_I / t, so
// G gains, per group, -sum <sym(V_i Y_I^T), sym(V_j Y_I^T)> / t and is
// accumulated group by group as Z_I Z_I^T, Z_I the projected rows of J on
// Y_I), or one trace group (the Frobenius sphere, on which P_b = I - u u^T,
// u = Y / |Y|, so G = J J^T - (J u)(J u)^T); no linear constraint
// a^T Y = 0, no boundary constraint (Applicable).
#ifndef CERES_IK_SDP_INTERNAL_CONSTRAINED_MANIFOLD_H_
#define CERES_IK_SDP_INTERNAL_CONSTRAINED_MANIFOLD_H_

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <limits>
#include <vector>

#include "sdp/internal/clock.h"
#include "sdp/internal/hessian.h"
#include "sdp/internal/model.h"

namespace ceres_ik {
namespace sdp {
namespace internal {

// Largest m for which G is formed and factorised densely.
constexpr int kMaxManifoldConstraints = 1000;

// G = J P_b J^T at a point, its Cholesky factor, and the operations above.
class ConstraintProjector {
 public:
  explicit ConstraintProjector(const Model& model) : model_(model) {}

  // True when the structure of `model` is supported (see the file comment).
  static bool Applicable(const Model& model);
  // True when some block has an identity group other than a trace group
  // (sphere rows, Stiefel groups): supported, but not chosen automatically
  // (the IK relaxations fail LICQ on M, docs/sdp_solver.md Sec. 3.4).
  static bool HasIdentityGroups(const Model& model);

  // Forms and factorises G at x (on the base manifold). False when G is
  // singular or ill-conditioned: min pivot^2 < min_ratio * max diag
  // (LICQ fails at x).
  bool Factorize(const Eigen::VectorXd& x, double min_ratio);
  // Smallest / largest squared pivot of the factor (an estimate of G's
  // eigenvalue range).
  double pivot_ratio() const { return pivot_ratio_; }

  // v (tangent to the base at x, the point of Factorize) <- P(v).
  void Project(const Eigen::VectorXd& x, Eigen::VectorXd* v);
  // y = G^{-1} J g for g tangent to the base at x.
  void Multipliers(const Eigen::VectorXd& x, const Eigen::VectorXd& g,
                   Eigen::VectorXd* y);
  // Chord Gauss-Newton steps xt <- R_b(xt - P_b J(xt)^T G^{-1} h(xt)) with
  // the factor of the last Factorize, until ||h|| <= tol, `steps` steps, or
  // a step above stall_above that keeps more than kChordStall of ||h||;
  // returns ||h|| at exit (+inf if non-finite).
  double Restore(Eigen::VectorXd* xt, double tol, int steps,
                 double stall_above = std::numeric_limits<double>::infinity());
  // One Gauss-Newton step with the factor of the last Factorize (at *xt),
  // shortened (1/2, 1/4, ..., 1/1024) until ||h|| falls below `res`, for a
  // start far from M where the full step overshoots; returns ||h|| at exit
  // (`res` and *xt unchanged when no length helps).
  double DampedRestore(Eigen::VectorXd* xt, double res);
  // ||A(X) - b|| at x.
  double Residual(const Eigen::VectorXd& x, Eigen::VectorXd* h) const;

 private:
  // Per block: the constraints touching each row a of Y_k (slots
  // row_start[a] .. row_start[a + 1] - 1, constraint slot_cons[s]) and, per
  // constraint entry q, the slots of its row and column ends.
  // Units: the rows whose part of J J^T is accumulated together (an
  // identity group, or one row: a free row or a row of a trace block);
  // unit u spans rows unit_row[u] .. unit_row[u + 1] - 1, its distinct
  // constraints unit_cons[unit_start[u] .. unit_start[u + 1] - 1], and
  // slot_pos[s] is slot s's position in its unit's list.
  struct BlockStructure {
    std::vector<int> row_start, slot_cons, slot_r, slot_c;
    std::vector<int> unit_row, unit_start, unit_cons, slot_pos;
    std::vector<char> unit_group;  // the unit is an identity group
    std::vector<double> unit_scale;
  };
  void BuildStructure();
  // The pattern of K = J J^T (lower triangle) and its symbolic LDL^T; dense
  // instead when more than one block has a trace group.
  void BuildSparsePattern();
  // z = G^{-1} rhs with the current factor.
  void Solve(const Eigen::VectorXd& rhs, Eigen::VectorXd* z) const;
  // z = K^{-1} rhs with the sparse LDL^T factor of K.
  void SolveK(const Eigen::VectorXd& rhs, Eigen::VectorXd* z) const;

  const Model& model_;
  std::vector<BlockStructure> structure_;
  RowMatrix v_;
  RowMatrix zu_;        // one group unit's projected rows of J (Z)
  Eigen::MatrixXd gu_;  // a unit's part of G (upper triangle)
  Eigen::VectorXd q_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
  bool sparse_ = false;
  Eigen::SparseMatrix<double> k_;
  std::vector<int> pair_index_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt_;
  bool has_q_ = false;
  Eigen::VectorXd kq_;
  double smw_ = 1.0;
  Eigen::MatrixXd g_;
  Eigen::VectorXd z_, w_, t_, x_try_;
  mutable Eigen::VectorXd solve_scratch_;  // Solve's permuted right side
  Eigen::VectorXd inv_d_;                  // 1 / D of ldlt_
  Eigen::VectorXd h_, h_try_;              // Restore's residuals
  double pivot_ratio_ = 0.0;
};

struct ConstrainedResult {
  int iterations = 0;          // trust-region steps
  double gradient_norm = 0.0;  // Riemannian, at exit
  bool converged = false;      // gradient_norm <= tolerance
  bool licq_failed = false;    // G singular / ill-conditioned at an iterate
  bool numerical_failure = false;
};

// Riemannian trust region (Steihaug-Toint truncated CG, exact Hessian) on
// M. x need not be on M at entry (it is restored first).
class ConstrainedManifoldSolver {
 public:
  explicit ConstrainedManifoldSolver(const Model& model)
      : model_(model),
        projectors_{ConstraintProjector(model), ConstraintProjector(model)},
        hessian_(model) {}

  // Minimises f from *x until |grad| <= tolerance, max_iterations steps,
  // the deadline, or a LICQ failure (then *x is the last iterate on M, or
  // the entry point if M was never reached). *y: the multipliers at *x.
  ConstrainedResult Minimize(Eigen::VectorXd* x, Eigen::VectorXd* y,
                             double tolerance, int max_iterations,
                             Clock::time_point deadline);

  long cg_iterations() const { return cg_iterations_; }
  long factorizations() const { return factorizations_; }
  void ResetRadius() { radius_ = 0.0; }
  // ReplayCg after a rejected trial (default on; off: the CG runs again).
  void set_replay_rejected(bool on) { replay_rejected_ = on; }
  // The Hessian's point is the caller's iterate (the x of Minimize).
  bool HessianAt(const Eigen::VectorXd& x) const {
    return hessian_.point() == &x;
  }

 private:
  // f, multipliers y_, Riemannian gradient grad_ and the Hessian at x.
  // factorize = false: G's factor is that of the trial point's Newton
  // refactorisation (see Minimize), already at x up to its Newton steps.
  bool Linearize(const Eigen::VectorXd& x, bool factorize = true);
  void ApplyHessian(const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                    Eigen::VectorXd* out);
  // Steihaug-Toint CG on Hess eta = -grad within radius_.
  void TruncatedCg(const Eigen::VectorXd& x, Eigen::VectorXd* eta,
                   Eigen::VectorXd* heta);
  // The same CG after a rejected trial (same x, gradient and Hessian, a
  // smaller radius) takes the recorded steps up to the new boundary: cut
  // them there without Hessian-vector products (TrustRegionSolver::
  // ReplayPcg without the preconditioner); the same eta.
  void ReplayCg(Eigen::VectorXd* eta, Eigen::VectorXd* heta) const;

  const Model& model_;
  // The base point's G (base()) and the one refactorised at a trial point
  // whose chord retraction stalls (trial()); an accepted trial point with a
  // refactorisation swaps the two (Minimize).
  ConstraintProjector projectors_[2];
  int base_ = 0;
  ConstraintProjector& base() { return projectors_[base_]; }
  ConstraintProjector& trial() { return projectors_[1 - base_]; }
  AugmentedLagrangianHessian hessian_;
  Eigen::VectorXd y_, grad_, egrad_, zero_res_;
  double f_ = 0.0;
  double radius_ = 0.0;
  long cg_iterations_ = 0;
  long factorizations_ = 0;
  Eigen::VectorXd r_, d_, hd_;  // CG scratch
  // TruncatedCg's steps (direction, Hess direction, d^T H d), for ReplayCg;
  // complete when replay_valid_ (at most kMaxReplaySteps).
  std::vector<Eigen::VectorXd> cg_d_, cg_hd_;
  std::vector<double> cg_dhd_;
  bool replay_valid_ = false, replay_rejected_ = true;
  double replay_radius_ = 0.0;
};

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_SDP_INTERNAL_CONSTRAINED_MANIFOLD_H_
