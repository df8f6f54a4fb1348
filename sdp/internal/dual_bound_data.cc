// The data of the rigorous dual bound that depends on the problem only:
// trace bounds implied by the constraints (eq. 8b) and the least-squares
// directions of eq. (9), (9c).
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "sdp/internal/model.h"

namespace ceres_ik {
namespace sdp {
namespace internal {

double Model::TraceBound(int k) const {
  if (std::isfinite(trace_bound_[k]) || trace_bound_inferred_[k])
    return trace_bound_[k];
  trace_bound_inferred_[k] = 1;
  const double t = InferTraceBound(k);
  trace_bound_[k] = t;
  return t;
}

// A trace bound implied by the ALM constraints (docs/sdp_solver.md eq. 8b):
// d = argmin ||sum_i d_i (A_i)_k - I||_F over the constraints touching block
// k, D_j = sum_i d_i (A_i)_j. If mu = lambda_min(D_k) > 0 then for feasible X
//   mu tr(X_k) <= <D_k, X_k> = b^T d - sum_{j != k} <D_j, X_j>
//              <= b^T d + sum_{j != k} max(0, -lambda_min(D_j)) T_j,
// finite when every other block touched has a trace bound T_j (e.g. fixed
// by its manifold). Dense, so only for moderate sizes; +inf otherwise.
double Model::InferTraceBound(int k) const {
  const double inf = std::numeric_limits<double>::infinity();
  const Block& bk = blocks_[k];
  if (bk.n > kMaxLeastSquaresBlock) return inf;
  std::vector<int> cons;
  std::vector<int> local(num_alm(), -1);
  for (int q : bk.cidx) {
    if (local[q] < 0) {
      local[q] = static_cast<int>(cons.size());
      cons.push_back(q);
    }
  }
  const int mk = static_cast<int>(cons.size());
  if (mk == 0 || mk > kMaxLeastSquaresConstraints) return inf;
  // Normal equations of the least-squares problem on block k.
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(mk, mk);
  Eigen::VectorXd t = Eigen::VectorXd::Zero(mk);
  for (size_t p = 0; p + 1 < bk.pstart.size(); ++p) {
    const bool diag = bk.prow[p] == bk.pcol[p];
    const double w = diag ? 1.0 : 2.0;
    for (int q = bk.pstart[p]; q < bk.pstart[p + 1]; ++q) {
      const int a = local[bk.cidx[q]];
      if (diag) t(a) += bk.cval[q];
      for (int q2 = bk.pstart[p]; q2 < bk.pstart[p + 1]; ++q2)
        G(a, local[bk.cidx[q2]]) += w * bk.cval[q] * bk.cval[q2];
    }
  }
  G.diagonal().array() += 1e-12 * std::max(1.0, G.diagonal().maxCoeff());
  const Eigen::VectorXd d = G.ldlt().solve(t);
  if (!d.allFinite()) return inf;
  Eigen::VectorXd dfull = Eigen::VectorXd::Zero(num_alm());
  double rhs = 0.0, rhs_abs = 0.0;
  for (int a = 0; a < mk; ++a) {
    dfull(cons[a]) = d(a);
    rhs += d(a) * b_(cons[a]);
    rhs_abs += std::fabs(d(a) * b_(cons[a]));
  }
  double mu = 0.0;
  for (size_t j = 0; j < blocks_.size(); ++j) {
    const Block& b = blocks_[j];
    Eigen::MatrixXd D = Eigen::MatrixXd::Zero(b.n, b.n);
    bool touched = false;
    for (size_t p = 0; p + 1 < b.pstart.size(); ++p) {
      double v = 0.0;
      for (int q = b.pstart[p]; q < b.pstart[p + 1]; ++q)
        v += dfull(b.cidx[q]) * b.cval[q];
      if (v == 0.0) continue;
      touched = true;
      D(b.prow[p], b.pcol[p]) = v;
      D(b.pcol[p], b.prow[p]) = v;
    }
    if (static_cast<int>(j) != k && !touched) continue;
    if (b.n > kMaxLeastSquaresBlock) return inf;
    const double lmin = b.diagonal
                            ? D.diagonal().minCoeff()
                            : Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(
                                  D, Eigen::EigenvaluesOnly)
                                  .eigenvalues()(0);
    if (static_cast<int>(j) == k) {
      mu = lmin;
      continue;
    }
    if (lmin >= 0.0) continue;
    // Only blocks with an explicit bound (no recursion).
    if (!std::isfinite(trace_bound_[j])) return inf;
    rhs += -lmin * trace_bound_[j];
    rhs_abs += -lmin * trace_bound_[j];
  }
  // Round-off margin of the dense computations.
  mu -= 1e-12 * std::max(1.0, std::fabs(mu)) * bk.n;
  if (!(mu > 1e-3)) return inf;
  return (rhs + 1e-10 * (1.0 + rhs_abs)) / mu;
}

// Eq. (9): d minimising ||sum_i d_i A_i - I||_F over all blocks (an m x m
// Gram system). With `with_objective` the objective is a further column:
// (d, alpha) minimising ||sum_i d_i A_i + alpha C - I||_F (eq. 9c). Then
// S + t D = (1 + t alpha) C - sum_i (y - t d)_i A_i, so when it is PSD and
// 1 + t alpha > 0, (y - t d) / (1 + t alpha) is dual feasible. This covers
// blocks that no combination of constraints alone makes positive definite,
// e.g. truss*, where the trace of the bar blocks is tied to the objective
// variable: sum_k tr(X_k) = 2 x + 1 with the objective min x.
void Model::BuildLeastSquaresDirection(bool with_objective) {
  const int m = num_alm();
  if (m == 0 || m > kMaxLeastSquaresConstraints) return;
  for (const Block& b : blocks_) {
    if (!b.groups.empty() || b.n > kMaxLeastSquaresBlock) return;
  }
  const int nc = m + (with_objective ? 1 : 0);
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(nc, nc);
  Eigen::VectorXd t = Eigen::VectorXd::Zero(nc);
  for (const Block& b : blocks_) {
    for (size_t p = 0; p + 1 < b.pstart.size(); ++p) {
      const bool diag = b.prow[p] == b.pcol[p];
      const double w = diag ? 1.0 : 2.0;
      for (int q = b.pstart[p]; q < b.pstart[p + 1]; ++q) {
        if (diag) t(b.cidx[q]) += b.cval[q];
        for (int q2 = b.pstart[p]; q2 < b.pstart[p + 1]; ++q2) {
          G(b.cidx[q], b.cidx[q2]) += w * b.cval[q] * b.cval[q2];
        }
        if (with_objective) {
          G(b.cidx[q], m) += w * b.cval[q] * b.pc[p];
          G(m, b.cidx[q]) += w * b.cval[q] * b.pc[p];
        }
      }
      if (with_objective) {
        G(m, m) += w * b.pc[p] * b.pc[p];
        if (diag) t(m) += b.pc[p];
      }
    }
  }
  G.diagonal().array() += 1e-12 * std::max(1.0, G.diagonal().maxCoeff());
  const Eigen::VectorXd sol = G.ldlt().solve(t);
  if (!sol.allFinite()) return;
  LeastSquaresDirection dir;
  dir.d = sol.head(m);
  dir.alpha = with_objective ? sol(m) : 0.0;
  dir.rhs = b_.dot(dir.d);
  for (const Block& b : blocks_) {
    Eigen::MatrixXd D = Eigen::MatrixXd::Zero(b.n, b.n);
    for (size_t p = 0; p + 1 < b.pstart.size(); ++p) {
      double v = dir.alpha * b.pc[p];
      for (int q = b.pstart[p]; q < b.pstart[p + 1]; ++q)
        v += dir.d(b.cidx[q]) * b.cval[q];
      D(b.prow[p], b.pcol[p]) = v;
      D(b.pcol[p], b.prow[p]) = v;
    }
    double mu;
    if (b.diagonal) {
      mu = D.diagonal().minCoeff();
    } else {
      mu = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(
               D, Eigen::EigenvaluesOnly)
               .eigenvalues()(0);
    }
    // Round-off margin of the dense eigenvalue (the bound must stay valid).
    double dmax = 0.0;
    for (int i = 0; i < b.n; ++i)
      dmax = std::max(dmax, D.row(i).cwiseAbs().sum());
    dir.mu.push_back(mu - 1e-13 * std::max(1.0, dmax) * b.n);
  }
  ls_dirs_.push_back(std::move(dir));
}

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik
