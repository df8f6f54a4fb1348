// The compiled problem the solver works on (docs/sdp_solver.md Sec. 1-4):
// blocks with their merged sparsity pattern, the row groups kept by the
// manifold (user identity sub-blocks, detected identity runs, fixed
// diagonals, trace constraints, a^T Y = 0), the remaining constraints for
// the augmented Lagrangian, all scaled so that ||A_i||_F = ||C||_F = 1 and C
// is in minimisation form, plus the data the dual bound needs (trace bounds,
// eq. 8, 8b; least-squares directions, eq. 9, 9c).
//
// Model::Build compiles a Problem; the evaluation functions (eq. 4, 5) take
// the flat factor vector x (all Y_k row-major, Block::offset) and never form
// an n x n matrix. Immutable after Build except for the ranks (set_rank,
// Layout) and the lazily inferred trace bounds.
#ifndef CERES_IK_SDP_INTERNAL_MODEL_H_
#define CERES_IK_SDP_INTERNAL_MODEL_H_

#include <Eigen/Core>
#include <string>
#include <vector>

#include "sdp/internal/block.h"
#include "sdp/problem.h"

namespace ceres_ik {
namespace sdp {
namespace internal {

// Only for moderate sizes: a dense m x m Gram system and dense blocks.
constexpr int kMaxLeastSquaresConstraints = 1000;
constexpr int kMaxLeastSquaresBlock = 400;

// Fallback direction of the dual bound (eq. 9): (d, alpha) minimising
// ||sum_i d_i A_i + alpha C - I||_F (alpha = 0 for the first, free for the
// second, eq. 9c), with mu_k = lambda_min(D_k) per block and b^T d.
struct LeastSquaresDirection {
  Eigen::VectorXd d;
  double alpha = 0.0;
  std::vector<double> mu;
  double rhs = 0.0;
};

// One entry of a constraint or of the objective after merging duplicates.
struct MergedEntry {
  int block = 0;
  int row = 0;  // row <= col
  int col = 0;
  double value = 0.0;
};
// Sorted by (block, row, col), each position once, duplicates summed.
using MergedEntries = std::vector<MergedEntry>;
// The merged form of `triplets` (a sort, not a tree: Build merges every
// constraint, and std::map nodes were a third of its time on the IK hand).
void MergeTriplets(const std::vector<Triplet>& triplets, MergedEntries* out);

class Model {
 public:
  // Compiles `problem` (from scratch, whatever the model held); `boundary`:
  // detect boundary constraints (docs/sdp_solver.md Sec. 3.1). False with
  // *error when the problem is invalid.
  bool Build(const Problem& problem, bool boundary, std::string* error);
  // Replaces the objective of a model built from a problem with the same
  // constraints as `problem` (Problem::HasSameConstraints: the caller's
  // check) by problem's objective, as Build would compile it, bit for bit.
  // False, the model unchanged, when the objective has another sparsity
  // pattern or a non-finite entry (the caller then builds anew).
  bool ReplaceObjective(const Problem& problem);

  // ---- Layout of the factor vector.
  int num_alm() const { return static_cast<int>(b_.size()); }
  int num_vars() const { return num_vars_; }
  int num_blocks() const { return static_cast<int>(blocks_.size()); }
  const std::vector<Block>& blocks() const { return blocks_; }
  const Block& block(int k) const { return blocks_[k]; }
  // Sets r_k; call Layout() afterwards.
  void set_rank(int k, int rank) { blocks_[k].rank = rank; }
  // Recomputes the block offsets and num_vars() from the ranks.
  void Layout() {
    num_vars_ = 0;
    for (Block& blk : blocks_) {
      blk.offset = num_vars_;
      num_vars_ += blk.n * blk.rank;
    }
  }
  Eigen::Map<RowMatrix> Y(Eigen::VectorXd& x, int k) const {
    const Block& b = blocks_[k];
    return Eigen::Map<RowMatrix>(x.data() + b.offset, b.n, b.rank);
  }
  Eigen::Map<const RowMatrix> Y(const Eigen::VectorXd& x, int k) const {
    const Block& b = blocks_[k];
    return Eigen::Map<const RowMatrix>(x.data() + b.offset, b.n, b.rank);
  }

  // ---- The augmented Lagrangian and its derivatives (eq. 4, 5), scaled
  // units (augmented_lagrangian.cc).
  // Objective <C, X> (obj may be null: A(X) only, without the low-rank
  // objective's products) and A(X).
  void Forward(const Eigen::VectorXd& x, double* obj,
               Eigen::VectorXd* ax) const;
  // grad += 2 (C - sum lambda_i A_i) Y.
  void Backward(const Eigen::VectorXd& x, const Eigen::VectorXd& lambda,
                Eigen::VectorXd* grad) const;
  // The dense Jacobian of A(YY^T) in x: num_alm() x num_vars(), row i =
  // 2 A_i Y (for the dense Newton-KKT and dual-correction systems).
  void DenseConstraintJacobian(const Eigen::VectorXd& x,
                               Eigen::MatrixXd* jacobian) const;
  // coef_p = C_p - sum_i lambda_i (A_i)_p per block position; with
  // without_low_rank, C_p is left out on blocks with Block::low_rank_c()
  // (coef_p = 0 at positions without constraint entries there).
  void Coefficients(const Eigen::VectorXd& lambda,
                    std::vector<std::vector<double>>* coef,
                    bool without_low_rank = false) const;
  // out += 2 S Z with S given by its position coefficients from
  // Coefficients(lambda, coef, true) plus the low-rank C.
  void ApplyCoefficients(const std::vector<std::vector<double>>& coef,
                         const Eigen::VectorXd& z, Eigen::VectorXd* out) const;
  // delta = A(Y U^T + U Y^T), the derivative of A(X) along U.
  void LinearizedA(const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                   Eigen::VectorXd* delta) const;
  // out += 2 sum_i w_i A_i Y.
  void ApplyConstraints(const Eigen::VectorXd& x, const Eigen::VectorXd& w,
                        Eigen::VectorXd* out) const;
  // L(Y; y, sigma) (eq. 4); grad (if not null) is Euclidean, residual =
  // A(X) - b. Returns L.
  double Evaluate(const Eigen::VectorXd& x, const Eigen::VectorXd& y,
                  double sigma, Eigen::VectorXd* grad,
                  Eigen::VectorXd* residual) const;

  // ---- The manifold, block by block (manifold.h).
  // Weingarten term: m[k][g] = sym(G_I Y_I^T) / t from the Euclidean
  // gradient G (the curvature part of the Riemannian Hessian, eq. 5) ...
  void Weingarten(const Eigen::VectorXd& x, const Eigen::VectorXd& g,
                  std::vector<std::vector<Eigen::MatrixXd>>* m) const;
  // ... and out -= M_g U_I.
  void ApplyWeingarten(const std::vector<std::vector<Eigen::MatrixXd>>& m,
                       const Eigen::VectorXd& u, Eigen::VectorXd* out) const;
  // Projection onto the tangent space of the manifold at x.
  void Project(const Eigen::VectorXd& x, Eigen::VectorXd* v) const;
  // Maps a point of the ambient space back onto the manifold.
  void Retract(Eigen::VectorXd* x) const;

  // ---- Scaling between user and scaled units.
  // rhs of the ALM constraints (scaled).
  const Eigen::VectorXd& b() const { return b_; }
  // ALM constraint -> user constraint, and its row scale a_j (A_s = A / a_j).
  int alm_user(int j) const { return alm_user_[j]; }
  double alm_scale(int j) const { return alm_scale_[j]; }
  // C_scaled = sense * C / c_scale.
  double c_scale() const { return c_scale_; }
  double sense() const { return sense_; }
  double c_max() const { return c_max_; }    // max |C| entry (unscaled)
  double b_norm() const { return b_norm_; }  // ||b|| of all user constraints

  // ---- Structure found by Build.
  int num_manifold_constraints() const { return num_manifold_constraints_; }
  // Constraints touching block k (ALM and row groups).
  int block_constraints(int k) const { return block_m_[k]; }
  // Boundary constraints (Sec. 3.1): IsBoundaryConstraint or semidefinite.
  bool is_boundary(int j) const { return boundary_[j] != 0; }
  int num_boundary() const { return num_boundary_; }

  // ---- Dual bound data (dual_bound_data.cc).
  // Trace-bound direction (eq. 8): ALM constraints with all-positive
  // diagonal entries and their weights.
  const std::vector<int>& trace_constraints() const { return trace_cons_; }
  const std::vector<double>& trace_weights() const { return trace_weight_; }
  // Upper bound on trace(X_k) for an optimal X (+inf: none): the caller's
  // Problem::SetTraceBound, the trace fixed by row groups covering the whole
  // block, or (lazily) one implied by the constraints (eq. 8b).
  double TraceBound(int k) const;
  const std::vector<LeastSquaresDirection>& least_squares_directions() const {
    return ls_dirs_;
  }

 private:
  void DetectIdentityRuns(const Problem& problem);
  bool IsBoundaryConstraint(const MergedEntries& merged, double rhs) const;
  void SetLinearConstraint(const MergedEntries& merged);
  void ScaleLpColumns(Block* blk);
  void DetectLowRankObjective(Block* blk) const;
  static void BuildRowIncidence(Block* blk);
  // The objective part of Build at fixed positions: scale, values, the LP
  // column scaling, the low-rank form, the least-squares directions.
  void SetObjectiveValues(const MergedEntries& cmerged);
  void BuildLeastSquaresDirection(bool with_objective);
  double InferTraceBound(int k) const;

  std::vector<Block> blocks_;
  Eigen::VectorXd b_;              // scaled rhs of the ALM constraints
  std::vector<int> alm_user_;      // ALM constraint -> user constraint
  std::vector<double> alm_scale_;  // row scale a_i (A_s = A / a_i)
  std::vector<int> user_group_block_,
      user_group_index_;  // user constraint -> group (block, idx) or -1
  // Position of every merged objective entry, in merged order (block,
  // index into the block's positions).
  std::vector<std::pair<int, int>> objective_positions_;
  std::vector<MergedEntry> objective_keys_;  // values unused
  double c_scale_ = 1.0;
  double sense_ = 1.0;   // +1 minimise, -1 maximise (C_int = sense * C)
  double c_max_ = 0.0;   // max |C_int| entry (unscaled)
  double b_norm_ = 0.0;  // ||b|| over all constraints (user), for infeasibility
  std::vector<int> trace_cons_;
  std::vector<double> trace_weight_;
  std::vector<int> block_m_;  // constraints touching each block
  std::vector<LeastSquaresDirection> ls_dirs_;
  // Per ALM constraint: a boundary constraint (IsBoundaryConstraint, or
  // semidefinite_: rhs 0 and A semidefinite, SemidefiniteSign).
  std::vector<char> boundary_;
  std::vector<char> semidefinite_;
  int num_boundary_ = 0;
  mutable std::vector<double> trace_bound_;  // filled lazily by TraceBound
  mutable std::vector<char> trace_bound_inferred_;
  int num_vars_ = 0;
  int num_groups_ = 0;
  int num_manifold_constraints_ = 0;
};

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_SDP_INTERNAL_MODEL_H_
