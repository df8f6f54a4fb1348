// The primal factors and dual multipliers of an SDP (docs/sdp_solver.md
// Sec. 2, 4): output of Solver::Solve, input for a warm start, and the
// `current` iterate an IterationCallback sees.
#ifndef CERES_IK_SDP_SOLUTION_H_
#define CERES_IK_SDP_SOLUTION_H_

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <vector>

#include "sdp/problem.h"

namespace ceres_ik {
namespace sdp {

// Primal factors and dual multipliers; input for a warm start, output of
// Solve().
struct Solution {
  // Y_k: n_k x r_k for PSD blocks, n_k x 1 for diagonal blocks (x = Y.^2).
  std::vector<Eigen::MatrixXd> factors;
  // Multipliers of the m constraints of the Problem (its order).
  Eigen::VectorXd y;
  // Lambda_g (size x size) per Problem::identity_subblocks() entry.
  std::vector<Eigen::MatrixXd> subblock_multipliers;
  // Augmented-Lagrangian penalty sigma at exit (scaled problem units); a
  // warm start continues with it.
  double penalty = 0.0;

  bool empty() const { return factors.empty(); }
  // X_k as a dense matrix (Y Y^T, or Diagonal(Y.^2)). Only for small blocks
  // or output; the solver never forms it.
  Eigen::MatrixXd DenseBlock(const Problem& problem, int k) const;
};

// The certificate matrix S_k (eq. 6) in the problem's sign convention, both
// triangles stored.
Eigen::SparseMatrix<double> DualSlackBlock(const Problem& problem,
                                           const Solution& solution, int k);

}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_SDP_SOLUTION_H_
