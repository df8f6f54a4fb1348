// Preconditioner of the truncated CG for the augmented-Lagrangian Hessian
// (docs/sdp_solver.md Sec. 3.3):
//   M = I + (sigma / c) J_t^T J_t  on the tangent space,
// J_t the Jacobian of A(YY^T) with tangent-projected rows, applied through
// the Woodbury identity
//   M^{-1} = I - J_t^T (c / sigma I + J_t J_t^T)^{-1} J_t
// with a sparse Cholesky factorisation of the m x m matrix (dense, in single
// precision where that is safe, when the sparse factor fills). The penalty term
// sigma J_t^T J_t of the Hessian (eq. 4) is what makes the subproblems
// ill-conditioned as sigma grows; c is the curvature scale of the rest.
// A projected row of J is supported on the row groups its constraint
// touches (free rows: the row itself; a block with Block::lin: the whole
// block), so J_t and J_t J_t^T stay sparse. On a block with a trace group
// (the Frobenius sphere) the rows of J are used unprojected and Apply's
// result must be projected (project_output()). Not used when J_t has more
// than twice the nonzeros of one Hessian-vector product.
#ifndef CERES_IK_SDP_INTERNAL_PRECONDITIONER_H_
#define CERES_IK_SDP_INTERNAL_PRECONDITIONER_H_

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <vector>

#include "sdp/internal/dense_cholesky.h"
#include "sdp/internal/model.h"

namespace ceres_ik {
namespace sdp {
namespace internal {

class PenaltyPreconditioner {
 public:
  explicit PenaltyPreconditioner(const Model& model) : model_(model) {}

  // Forms M at x for penalty sigma and curvature scale c > 0. False when
  // there are no ALM constraints, it does not apply (above) or the
  // factorisation fails (then Apply must not be used).
  bool Setup(const Eigen::VectorXd& x, double sigma, double c);
  // z = M^{-1} r. For r tangent at the x of Setup, z is tangent there.
  void Apply(const Eigen::VectorXd& r, Eigen::VectorXd* z);
  // True when M is formed from an approximation of J_t (rows not projected
  // on a block with a trace group): the caller must project Apply's result.
  bool project_output() const { return project_output_; }
  // The current factorisation is dense (its sparse one filled, Setup).
  bool dense() const { return dense_active_; }
  // The current dense factor is in single precision (Setup).
  bool single_precision() const { return dense_active_ && single_; }
  // Flops of the last Setup's factorisation: m^3 / 3 dense, sum_j c_j^2
  // sparse (c_j the nonzeros of column j of the factor).
  double setup_flops() const { return setup_flops_; }

 private:
  // The sparsity pattern of J_t for the current ranks.
  void BuildStructure();
  // The pattern of gram_'s lower triangle and the dot products that form it.
  void BuildGramPattern();
  // Dense Cholesky of gram_ = c / sigma I + J_t J_t^T (regularization =
  // c / sigma), in single precision where kSingleMargin allows.
  bool FactorizeDense(double regularization);

  // Contribution v <Y_i, Y_j> of a position to a constraint (v includes the
  // factor 2 of an off-diagonal entry).
  struct Term {
    int block = 0, i = 0, j = 0;
    double v = 0.0;
  };
  // Rows [start, start + size) of a block, projected as one unit: a group
  // (group >= 0), a free row (group = -1) or the whole block (group = -2).
  struct Unit {
    int block = 0, start = 0, size = 0, group = -1;
    // Its variables [var_begin, var_begin + length) and their values in
    // jt_.valuePtr() from value_begin on.
    int var_begin = 0, length = 0, value_begin = 0;
  };

  const Model& model_;
  bool applicable_ = false;
  bool project_output_ = false;
  std::vector<int> ranks_;  // of the structure below
  std::vector<int> term_start_, unit_start_;
  std::vector<Term> terms_;
  std::vector<Unit> units_;
  Eigen::SparseMatrix<double, Eigen::RowMajor> jt_;
  // Lower triangle (with the diagonal) of c / sigma I + J_t J_t^T.
  Eigen::SparseMatrix<double> gram_;
  // gram_ value += <values [first, first + length), [second, ...)> of jt_.
  struct GramTerm {
    int value = 0, first = 0, second = 0, length = 0;
  };
  std::vector<GramTerm> gram_terms_;
  void BuildGather();
  // Apply's J_t^T w by variable range (BuildGather; empty: the scatter):
  // range g = gather_ranges_[g] (var_begin, length) takes the terms
  // gather_start_[g] .. gather_start_[g + 1]) of constraint gather_a_ with
  // the J_t values from gather_value_ on.
  std::vector<std::pair<int, int>> gather_ranges_;
  std::vector<int> gather_start_, gather_a_, gather_value_;
  std::vector<double> neg_w_;
  std::vector<int> gram_diagonal_;  // value index of each diagonal entry
  Eigen::SimplicialLLT<Eigen::SparseMatrix<double>> llt_;
  Eigen::Index analyzed_nonzeros_ = -1;
  // Dense factorisation instead of llt_ (decided after the first sparse
  // one, see Setup); dense_active_: the current factor is dense_llt_.
  bool dense_ = false, dense_active_ = false;
  double setup_flops_ = 0.0;
  Eigen::LLT<Eigen::MatrixXd> dense_llt_;
  Eigen::MatrixXd dense_gram_;  // its input, kept: no 2 MB per set-up
  // The dense factor in single precision where that is safe (Setup):
  // half the set-up and triangular-solve cost (theta2, Sec. 7.10), and
  // with AVX2 / AVX-512 where the CPU has them (Sec. 7.12). Assembled in
  // place from gram_.
  bool single_ = false;
  DenseCholeskyF dense_single_;
  Eigen::VectorXf w_single_;
  std::vector<RowMatrix> scratch_;  // per block, n_k x r_k, kept zero
  Eigen::VectorXd w_, u_;
};

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_SDP_INTERNAL_PRECONDITIONER_H_
