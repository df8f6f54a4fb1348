// Triangular solves with the factor of Eigen's SimplicialLLT / SimplicialLDLT
// (L column-major and compressed, rows sorted within a column; for LLT the
// diagonal is each column's first entry, for LDLT it is not stored).
//
// Why not matrixL() / matrixU().solveInPlace: the transposed solve L^T x = b
// walks column i of L as a dot product, tmp -= L_ji x_j, one dependent
// subtraction per entry; on the small, fairly filled factors of the penalty
// preconditioner and of the constraint manifold's Gram matrix (theta1:
// 103 x 103, ~27% of the triangle) that add chain was the hottest spot of the
// solver by perf (docs/sdp_solver.md Sec. 7.11). The transposed solve here
// sums into four independent partial sums (a different rounding from
// Eigen's) or, on request, in Eigen's order; the forward solve does Eigen's
// operations in Eigen's order.
#ifndef CERES_IK_SDP_INTERNAL_SPARSE_SOLVE_H_
#define CERES_IK_SDP_INTERNAL_SPARSE_SOLVE_H_

#include <Eigen/SparseCore>

namespace ceres_ik {
namespace sdp {
namespace internal {

// x <- L^{-1} x. unit_diagonal: the LDL^T layout (no diagonal entries),
// else the LL^T one (diagonal first in each column).
inline void FactorLowerSolve(const Eigen::SparseMatrix<double>& L,
                             bool unit_diagonal, double* x) {
  const int n = static_cast<int>(L.cols());
  const int* outer = L.outerIndexPtr();
  const int* inner = L.innerIndexPtr();
  const double* value = L.valuePtr();
  for (int i = 0; i < n; ++i) {
    double t = x[i];
    if (t == 0.0) continue;  // as Eigen: skips the column entirely
    int p = outer[i];
    if (!unit_diagonal) {
      t /= value[p];
      x[i] = t;
      ++p;
    }
    for (const int end = outer[i + 1]; p < end; ++p)
      x[inner[p]] -= t * value[p];
  }
}

// x <- L^{-T} x (layouts as above). partial_sums = false: one running sum
// in Eigen's order, the same values as matrixU().solveInPlace bit for bit.
inline void FactorLowerTransposeSolve(const Eigen::SparseMatrix<double>& L,
                                      bool unit_diagonal, double* x,
                                      bool partial_sums = true) {
  const int n = static_cast<int>(L.cols());
  const int* outer = L.outerIndexPtr();
  const int* inner = L.innerIndexPtr();
  const double* value = L.valuePtr();
  for (int i = n - 1; i >= 0; --i) {
    int p = outer[i];
    const int end = outer[i + 1];
    const double diagonal = unit_diagonal ? 1.0 : value[p];
    if (!unit_diagonal) ++p;
    if (!partial_sums) {
      double t = x[i];
      for (; p < end; ++p) t -= value[p] * x[inner[p]];
      x[i] = unit_diagonal ? t : t / diagonal;
      continue;
    }
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
    for (; p + 4 <= end; p += 4) {
      s0 += value[p] * x[inner[p]];
      s1 += value[p + 1] * x[inner[p + 1]];
      s2 += value[p + 2] * x[inner[p + 2]];
      s3 += value[p + 3] * x[inner[p + 3]];
    }
    for (; p < end; ++p) s0 += value[p] * x[inner[p]];
    const double t = x[i] - ((s0 + s1) + (s2 + s3));
    x[i] = unit_diagonal ? t : t / diagonal;
  }
}

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_SDP_INTERNAL_SPARSE_SOLVE_H_
