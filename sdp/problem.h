// A semidefinite program in standard block form (docs/sdp_solver.md, eq. 1):
//
//   minimise    <C, X>
//   subject to  <A_i, X> = b_i,                  i = 0..m-1
//               X_k[s..s+p, s..s+p] = t * I_p    (identity sub-blocks, eq. 2)
//               X = diag(X_0, ..., X_{K-1}),
//               X_k symmetric PSD (kPsd) or a non-negative diagonal
//               (kDiagonal).
//
// <U, V> = trace(U V) = sum_ij U_ij V_ij. C and the A_i are symmetric and
// sparse and stored as upper-triangle triplets (block, row, col, value) with
// row <= col, 0-based. A triplet with row != col stands for BOTH entries
// (row, col) and (col, row), so it contributes 2 * value * X_row,col to the
// inner product (the SDPA convention, docs/sdp_solver.md Sec. 4). Triplets
// at the same position add up.
//
// Building a problem in memory (cheap: appending triplets, no matrices):
//
//   sdp::Problem problem;
//   const int g = problem.AddPsdBlock(12);        // a 12 x 12 PSD block
//   const int lp = problem.AddDiagonalBlock(2);   // two non-negative scalars
//   problem.AddIdentitySubblock(g, 0, 3);         // X_g[0:3, 0:3] = I_3
//   problem.AddObjectiveEntry(g, 0, 5, 0.5);      // C_05 = C_50 = 0.5
//   const int i = problem.AddConstraint(1.0);     // <A_i, X> = 1
//   problem.AddConstraintEntry(i, g, 3, 3, 1.0);  //   A_i has X_g,33 ...
//   problem.AddConstraintEntry(i, lp, 0, 0, 1.0); //   ... plus a slack
//
// An inequality <A, X> <= b is an equality with a slack in a diagonal block
// (as above); AddInequality() does this for you. Identity sub-blocks (and the
// fixed diagonal entries t * I_1 of SetFixedDiagonal) are not general
// constraints: the solver keeps them exactly on a sphere / Stiefel manifold
// (docs/sdp_solver.md Sec. 2). Writing to SDPA expands them into ordinary
// constraints appended after the general ones.
//
// A Problem is a plain value; build it once, then solve it as many times as
// you like (e.g. warm-started along a tracking sequence with changed
// objective values: ObjectiveEntries() may be rewritten in place through
// MutableObjectiveEntries() keeping the same sparsity).
#ifndef CERES_IK_SDP_PROBLEM_H_
#define CERES_IK_SDP_PROBLEM_H_

#include <string>
#include <vector>

namespace ceres_ik {
namespace sdp {

enum class BlockType {
  kPsd,       // symmetric positive semidefinite n x n block
  kDiagonal,  // diagonal block with non-negative entries (LP variables)
};
const char* BlockTypeToString(BlockType type);

enum class Sense {
  kMinimize,  // min <C, X>
  kMaximize,  // max <C, X>; CSDP's reading of an SDPA file (Sec. 4)
};
const char* SenseToString(Sense sense);

// One upper-triangle entry of a symmetric block matrix.
struct Triplet {
  int block = 0;
  int row = 0;  // row <= col
  int col = 0;
  double value = 0.0;
};

// X_block[start..start+size, start..start+size] = scale * I_size.
struct IdentitySubblock {
  int block = 0;
  int start = 0;
  int size = 1;
  double scale = 1.0;
};

class Problem {
 public:
  Problem() = default;

  // Blocks. Return the block index (0-based, in order of creation).
  int AddPsdBlock(int size);
  int AddDiagonalBlock(int size);

  // C_{row,col} (= C_{col,row}) += value. Order of row/col is free; it is
  // stored as row <= col. Diagonal blocks accept only row == col.
  void AddObjectiveEntry(int block, int row, int col, double value);

  // Adds the constraint <A_i, X> = rhs with A_i = 0 and returns i.
  int AddConstraint(double rhs);
  // (A_i)_{row,col} (= (A_i)_{col,row}) += value.
  void AddConstraintEntry(int constraint, int block, int row, int col,
                          double value);
  // <A, X> <= rhs (or >= rhs when `greater` is true) for the A given by
  // `entries` (their `block` fields may differ): appends a one-entry diagonal
  // block holding the slack. Returns the constraint index.
  int AddInequality(const std::vector<Triplet>& entries, double rhs,
                    bool greater = false);

  // Structural constraints, kept exactly by the solver's manifold.
  // X_block[start.., start..] = scale * I_size; scale > 0. Sub-blocks of one
  // block must not overlap.
  void AddIdentitySubblock(int block, int start, int size, double scale = 1.0);
  // X_block[row, row] = value (> 0): AddIdentitySubblock(block, row, 1, value).
  void SetFixedDiagonal(int block, int row, double value);

  // A caller-supplied valid upper bound on trace(X_block) (> 0, finite):
  // every feasible X must satisfy trace(X_block) <= bound. The solver uses it
  // only for the rigorous dual bound (docs/sdp_solver.md eq. 8a):
  //   d = b^T y + sum_k min(0, lambda_min(S_k)) * trace_bound_k,
  // so a wrong (too small) value makes the reported bound invalid. Blocks
  // whose trace is fixed by identity sub-blocks covering every row, or
  // implied by the constraints, get a bound automatically; a larger
  // caller-supplied value never loosens it. Setting it twice keeps the
  // last value.
  void SetTraceBound(int block, double bound);
  // The caller-supplied bound of a block, +infinity when none was set.
  double trace_bound(int block) const;

  void set_sense(Sense sense) { sense_ = sense; }
  Sense sense() const { return sense_; }

  int num_blocks() const { return static_cast<int>(block_sizes_.size()); }
  int block_size(int k) const { return block_sizes_[k]; }
  BlockType block_type(int k) const { return block_types_[k]; }
  int num_constraints() const { return static_cast<int>(rhs_.size()); }
  double rhs(int i) const { return rhs_[i]; }
  const std::vector<double>& rhs_vector() const { return rhs_; }
  void set_rhs(int i, double value) { rhs_[i] = value; }
  // Sum of all block sizes.
  int total_size() const;

  const std::vector<Triplet>& objective_entries() const { return objective_; }
  std::vector<Triplet>* mutable_objective_entries() { return &objective_; }
  // Entries of A_i.
  const std::vector<Triplet>& constraint_entries(int i) const {
    return constraints_[i];
  }
  std::vector<Triplet>* mutable_constraint_entries(int i) {
    return &constraints_[i];
  }
  const std::vector<IdentitySubblock>& identity_subblocks() const {
    return identity_subblocks_;
  }

  // Largest |entry| and |rhs| Validate accepts: the solver forms squared
  // norms of the data (scaling, eq. 4), which overflow beyond ~1e154; 1e100
  // leaves room for sums over many entries.
  static constexpr double kMaxMagnitude = 1e100;

  // The Add* methods CHECK their indices (programmer errors). Validate()
  // checks finiteness and magnitude (kMaxMagnitude), ranges and overlap of
  // identity sub-blocks and returns false with a message naming the field;
  // the solver calls it.
  bool Validate(std::string* error) const;

  // Removes every objective entry (C = 0); the constraints stay. With
  // Solver::Cache, a problem refilled this way between solves is compiled
  // only for its objective.
  void ClearObjective() { objective_.clear(); }
  // True when `other` has the same sense, blocks, constraints (entries in
  // the same order, bit for bit), identity sub-blocks and trace bounds:
  // everything but the objective.
  bool HasSameConstraints(const Problem& other) const;

  // Number of equality constraints the identity sub-blocks stand for
  // (size * (size + 1) / 2 each).
  int NumStructuralConstraints() const;

 private:
  Sense sense_ = Sense::kMinimize;
  std::vector<int> block_sizes_;
  std::vector<BlockType> block_types_;
  std::vector<Triplet> objective_;
  std::vector<std::vector<Triplet>> constraints_;
  std::vector<double> rhs_;
  std::vector<IdentitySubblock> identity_subblocks_;
  std::vector<double> trace_bounds_;  // per block; +inf = none
};

}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_SDP_PROBLEM_H_
