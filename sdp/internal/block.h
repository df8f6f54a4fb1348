// The compiled form of one problem block (docs/sdp_solver.md Sec. 2): the
// merged sparsity pattern of C and the scaled ALM constraints, and the row
// groups that the factor's manifold keeps exactly (eq. 2).
#ifndef CERES_IK_SDP_INTERNAL_BLOCK_H_
#define CERES_IK_SDP_INTERNAL_BLOCK_H_

#include <Eigen/Core>
#include <vector>

namespace ceres_ik {
namespace sdp {
namespace internal {

// Factors Y_k are stored row-major in one flat vector (Block::offset).
using RowMatrix =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Row groups up to this size use stack-allocated scratch matrices.
constexpr int kSmallGroup = 8;
using SmallMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0,
                                  kSmallGroup, kSmallGroup>;

// A group of rows I of one block with Y_I Y_I^T = scale * I (eq. 2).
struct Group {
  int start = 0;
  int size = 1;
  double scale = 1.0;
  int subblock = -1;         // index into Problem::identity_subblocks(), or
  int user_constraint = -1;  // the fixed-diagonal constraint it replaces
  double coefficient = 1.0;  // a of a * X_jj = b (or a * trace X = b)
  // true: ||Y_k||_F^2 = scale over the whole block (a trace constraint
  // a * trace(X_k) = b, the Frobenius sphere) instead of Y_I Y_I^T = t I.
  bool trace = false;
  // A run of rows detected from single-entry user constraints
  // (a X_ii = b, v X_ij = 0 for all i < j in the run, as an SDPA file
  // expands an identity sub-block): constraint, position in the group and
  // coefficient, so that y = Lambda_uv / coefficient.
  struct Entry {
    int constraint = -1;
    int u = 0, v = 0;
    double coefficient = 1.0;
  };
  std::vector<Entry> entries;
};

// One block of the compiled problem. Positions are the union of the
// sparsity patterns of C and all A_i (upper triangle); the constraint
// coefficients of each position are stored CSR-style.
struct Block {
  int n = 0;
  bool diagonal = false;
  int rank = 1;
  std::vector<int> prow, pcol;
  std::vector<double> pc;  // C entry (scaled, minimisation form)
  std::vector<int> pstart;
  std::vector<int> cidx;  // ALM constraint index
  std::vector<double> cval;
  std::vector<Group> groups;
  std::vector<int> row_group;  // -1 = free row
  int offset = 0;              // into the flat variable vector
  // A unit vector a with a^T Y = 0 kept by the manifold (empty: none), from
  // a constraint <s a a^T, X> = 0 (gpp*: <J, X> = 0); only on blocks whose
  // row groups are single rows (spheres). LinearNormal() gives the joint
  // normal-space coefficients.
  Eigen::VectorXd lin;
  // Diagonal blocks: x_j = var_scale[j] * x'_j, the solver works with x'
  // (empty: all 1). See Model::ScaleLpColumns.
  std::vector<double> var_scale;
  // A dense objective of low rank (Model::DetectLowRankObjective; theta*:
  // C = J = e e^T): C_k = cu diag(cs) cu^T (cu n x q, orthonormal columns;
  // empty: not used). pc still holds every entry of C for the certificate,
  // the bound and the Newton-KKT system; the per-iteration functions
  // (Forward, Backward, the Hessian's coefficients) apply C through cu, cs
  // and visit only the positions in alm_pos (those with constraint
  // entries): O((|alm_pos| + q n) r) instead of O(|positions| r).
  Eigen::MatrixXd cu;
  Eigen::VectorXd cs;
  std::vector<int> alm_pos;
  bool low_rank_c() const { return cs.size() > 0; }
  // The positions the per-iteration loops visit (all, or alm_pos with a
  // low-rank C) by row: row i's entries inc_pos / inc_partner[inc_start[i]
  // .. inc_start[i + 1]) are the positions (i, j) and (j, i) in increasing
  // position order, each with its other row j. A scatter over positions
  // (o_i += c_p z_j, o_j += c_p z_i) then becomes one gather per row that
  // keeps o_i in registers and adds the same terms in the same order, so
  // the same bits (Model::BuildRowIncidence, GatherRows).
  std::vector<int> inc_start, inc_pos, inc_partner;
};

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_SDP_INTERNAL_BLOCK_H_
