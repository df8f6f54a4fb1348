#include "sdp/internal/dual_correction.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <limits>
#include <vector>

#include "sdp/internal/certificate.h"

namespace ceres_ik {
namespace sdp {
namespace internal {
namespace {
// At most this many eigenpairs per block are moved (q = p (p + 1) / 2 rows
// of the constraint system per block).
constexpr int kMaxEigenpairs = 16;
// The cluster moved: eigenvalues below this multiple of |lambda_min|.
constexpr double kClusterFactor = 10.0;
}  // namespace

namespace {
// The tangent Jacobian of A(Y Y^T): row i is P (2 A_i Y) (dense, m x nv).
Eigen::MatrixXd TangentJacobian(const Model& model, const Eigen::VectorXd& x) {
  const int m = model.num_alm(), nv = model.num_vars();
  Eigen::MatrixXd J;
  model.DenseConstraintJacobian(x, &J);
  Eigen::VectorXd row(nv);
  for (int i = 0; i < m; ++i) {
    row = J.row(i).transpose();
    model.Project(x, &row);
    J.row(i) = row.transpose();
  }
  return J;
}
}  // namespace

bool RestoreFeasibility(const Model& model, const Eigen::VectorXd& x, int steps,
                        Eigen::VectorXd* x_new) {
  const int m = model.num_alm();
  if (m == 0 || m > kDualCorrectionMaxConstraints ||
      static_cast<double>(m) * model.num_vars() > kRestoreMaxJacobian)
    return false;
  *x_new = x;
  Eigen::VectorXd h;
  double obj;
  model.Forward(*x_new, &obj, &h);
  h -= model.b();
  double hn = h.norm();
  for (int it = 0; it < steps; ++it) {
    const Eigen::MatrixXd J = TangentJacobian(model, *x_new);
    Eigen::MatrixXd G = J * J.transpose();
    G.diagonal().array() += 1e-14 * std::max(1e-300, G.diagonal().maxCoeff());
    const Eigen::LDLT<Eigen::MatrixXd> gf(G);
    if (gf.info() != Eigen::Success) return false;
    Eigen::VectorXd xt = *x_new - J.transpose() * gf.solve(h);
    model.Retract(&xt);
    Eigen::VectorXd ht;
    model.Forward(xt, &obj, &ht);
    ht -= model.b();
    if (!(ht.norm() < hn)) break;
    x_new->swap(xt);
    h.swap(ht);
    hn = h.norm();
  }
  return hn < std::numeric_limits<double>::infinity() && *x_new != x;
}

bool CorrectDual(const Model& model, const Eigen::VectorXd& x,
                 const Eigen::VectorXd& y, double margin,
                 Eigen::VectorXd* y_new) {
  const int m = model.num_alm();
  const int K = model.num_blocks();
  if (m == 0 || m > kDualCorrectionMaxConstraints) return false;
  const auto lambdas = GroupMultipliers(model, x, y);
  std::vector<Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>> es(K);
  double lmin = 0.0;
  for (int k = 0; k < K; ++k) {
    const Block& b = model.block(k);
    if (b.n > kDualCorrectionMaxBlock) return false;
    es[k].compute(Eigen::MatrixXd(SlackMatrix(model, k, y, lambdas[k])));
    if (es[k].info() != Eigen::Success) return false;
    lmin = std::min(lmin, es[k].eigenvalues()(0));
  }
  if (!(lmin < 0.0)) return false;
  // The cluster: eigenvalues below cutoff (the negative ones and the small
  // positive ones next to them, which the correction would otherwise rotate
  // into negative ones: hinf2, block 1: -7.6e-6, 1.2e-7, 6.4e-7), at most
  // m conditions in all.
  double cutoff = kClusterFactor * -lmin;
  std::vector<int> p(K);
  for (;;) {
    int nq = 0;
    for (int k = 0; k < K; ++k) {
      const Block& b = model.block(k);
      p[k] = 0;
      while (p[k] < b.n && p[k] < kMaxEigenpairs &&
             es[k].eigenvalues()(p[k]) < cutoff)
        ++p[k];
      nq += p[k] * (p[k] + 1) / 2;
    }
    if (nq <= m) break;
    // Drop the largest eigenvalue of the cluster.
    double top = -std::numeric_limits<double>::infinity();
    for (int k = 0; k < K; ++k)
      if (p[k] > 0) top = std::max(top, es[k].eigenvalues()(p[k] - 1));
    cutoff = top;
  }
  // Rows of E: the coefficient of dy_q in (V^T A_q V)_ac, a <= c, with
  // target lambda_a - max(lambda_a, margin) on the diagonal, 0 off it.
  std::vector<Eigen::VectorXd> erows;
  std::vector<double> target;
  for (int k = 0; k < K; ++k) {
    const Block& b = model.block(k);
    if (p[k] == 0) continue;
    const Eigen::MatrixXd V = es[k].eigenvectors().leftCols(p[k]);
    for (int a = 0; a < p[k]; ++a) {
      for (int c = a; c < p[k]; ++c) {
        Eigen::VectorXd row = Eigen::VectorXd::Zero(m);
        for (size_t pos = 0; pos < b.prow.size(); ++pos) {
          const int i = b.prow[pos], j = b.pcol[pos];
          const double w = i == j ? V(i, a) * V(i, c)
                                  : V(i, a) * V(j, c) + V(j, a) * V(i, c);
          for (int q = b.pstart[pos]; q < b.pstart[pos + 1]; ++q)
            row(b.cidx[q]) += w * b.cval[q];
        }
        erows.push_back(std::move(row));
        const double l = es[k].eigenvalues()(a);
        target.push_back(a == c ? l - std::max(l, margin) : 0.0);
      }
    }
  }
  const int nq = static_cast<int>(erows.size());
  if (nq == 0 || nq > m) return false;
  // M = J J^T, J the tangent Jacobian of A(Y Y^T).
  const Eigen::MatrixXd J = TangentJacobian(model, x);
  Eigen::MatrixXd M = J * J.transpose();
  const double mu = 1e-10 * std::max(1e-300, M.diagonal().maxCoeff());
  M.diagonal().array() += mu;
  Eigen::MatrixXd E(nq, m);
  for (int i = 0; i < nq; ++i) E.row(i) = erows[i].transpose();
  const Eigen::VectorXd t = Eigen::Map<Eigen::VectorXd>(target.data(), nq);
  // dy = W (E W)^{-1} t with W = M^{-1} E^T: the minimiser of
  // dy^T M dy subject to E dy = t.
  const Eigen::LDLT<Eigen::MatrixXd> mf(M);
  if (mf.info() != Eigen::Success) return false;
  const Eigen::MatrixXd W = mf.solve(E.transpose());
  Eigen::MatrixXd EW = E * W;
  EW.diagonal().array() += 1e-14 * std::max(1e-300, EW.diagonal().maxCoeff());
  const Eigen::LDLT<Eigen::MatrixXd> ef(EW);
  if (ef.info() != Eigen::Success) return false;
  const Eigen::VectorXd dy = W * ef.solve(t);
  if (!dy.allFinite()) return false;
  *y_new = y + dy;
  return true;
}

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik
