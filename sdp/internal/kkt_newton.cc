#include "sdp/internal/kkt_newton.h"

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <utility>

#include "sdp/internal/logging.h"

namespace ceres_ik {
namespace sdp {
namespace internal {

KktResult KktNewtonSolver::Solve(Eigen::VectorXd* x, Eigen::VectorXd* y,
                                 double gradient_tolerance,
                                 double feasibility_tolerance,
                                 int max_iterations,
                                 Clock::time_point deadline) {
  KktResult res;
  double gn, hn;
  Residual(*x, *y, &gn, &hn);
  double phi = gn * gn + hn * hn;
  Eigen::VectorXd x_new, y_new, u, dy;
  for (int it = 0; it < max_iterations; ++it) {
    res.gradient_norm = gn;
    res.residual_norm = hn;
    if (!std::isfinite(phi)) return res;
    if (gn <= gradient_tolerance && hn <= feasibility_tolerance) {
      res.converged = true;
      // One more step polishes to round-off for free when it helps.
      if (gn <= 1e-3 * gradient_tolerance && hn <= 1e-3 * feasibility_tolerance)
        return res;
    }
    if (Clock::now() > deadline) return res;
    // Levenberg-Marquardt-like regularisation: large far away (the KKT
    // matrix of a degenerate SDP is nearly singular), vanishing near a
    // solution so that the convergence stays fast.
    reg_ = std::min(1e-4, std::max(1e-12, std::sqrt(phi)));
    if (!Step(*x, *y, &u, &dy)) return res;
    ++res.iterations;
    bool accepted = false;
    double alpha = 1.0;
    for (int ls = 0; ls < 5; ++ls) {
      const bool soc = ls == 1;
      if (ls >= 2) alpha *= 0.5;
      if (soc) {
        // Second-order correction (Maratos effect): the full step's
        // constraint error is O(|u|^2); remove it with the same
        // factorisation, a least-norm step back towards h = 0.
        Eigen::VectorXd h_new;
        double obj;
        model_.Forward(x_new, &obj, &h_new);
        h_new -= model_.b();
        Eigen::VectorXd uc;
        Correction(h_new, &uc);
        x_new += uc;
        model_.Retract(&x_new);
      } else {
        x_new = *x + alpha * u;
        model_.Retract(&x_new);
      }
      y_new = *y + alpha * dy;
      double gn2, hn2;
      Residual(x_new, y_new, &gn2, &hn2);
      const double phi2 = gn2 * gn2 + hn2 * hn2;
      if (verbosity_ >= 3)
        LOG(INFO) << "    kkt step " << it << " alpha " << alpha
                  << (soc ? " soc" : "") << " |g| " << gn2 << " |h| " << hn2
                  << " reg " << reg_;
      if (std::isfinite(phi2) && phi2 < phi) {
        accepted = true;
        x->swap(x_new);
        y->swap(y_new);
        const double ratio = phi2 / phi;
        gn = gn2;
        hn = hn2;
        phi = phi2;
        // Round-off floor reached: stop once the tolerances hold.
        if (ratio > 0.25 && res.converged) {
          res.gradient_norm = gn;
          res.residual_norm = hn;
          return res;
        }
        break;
      }
    }
    if (!accepted) break;
  }
  res.gradient_norm = gn;
  res.residual_norm = hn;
  res.converged = gn <= gradient_tolerance && hn <= feasibility_tolerance;
  return res;
}

void KktNewtonSolver::LeastSquaresMultipliers(const Eigen::VectorXd& x,
                                              const Eigen::VectorXd& y_anchor,
                                              Eigen::VectorXd* y) {
  const int nv = model_.num_vars(), m = model_.num_alm();
  TangentBasis(x);
  const int d = tangent_dim_;
  model_.DenseConstraintJacobian(x, &J_);
  Eigen::VectorXd grad = Eigen::VectorXd::Zero(nv), gt(d);
  model_.Backward(x, y_anchor, &grad);
  JB_.resize(m, d);
  for (const Segment& s : segments_) {
    JB_.middleCols(s.tan_offset, s.Q.cols()).noalias() =
        J_.middleCols(s.var_offset, s.var_count) * s.Q;
    gt.segment(s.tan_offset, s.Q.cols()).noalias() =
        s.Q.transpose() * grad.segment(s.var_offset, s.var_count);
  }
  Eigen::MatrixXd G = JB_ * JB_.transpose();
  const double mu = 1e-12 * std::max(1.0, G.diagonal().maxCoeff());
  G.diagonal().array() += mu;
  const Eigen::VectorXd z = G.ldlt().solve(JB_ * gt);
  *y = y_anchor + z;
}

void KktNewtonSolver::Residual(const Eigen::VectorXd& x,
                               const Eigen::VectorXd& y, double* gn,
                               double* hn) const {
  Eigen::VectorXd g, h;
  model_.Evaluate(x, y, 0.0, &g, &h);
  model_.Project(x, &g);
  *gn = g.norm();
  *hn = h.norm();
}

void KktNewtonSolver::TangentBasis(const Eigen::VectorXd& x) {
  segments_.clear();
  int tan = 0;
  for (size_t k = 0; k < model_.blocks().size(); ++k) {
    const Block& b = model_.blocks()[k];
    const auto Yk = model_.Y(x, static_cast<int>(k));
    const int r = b.rank;
    auto add = [&](int row0, int rows, const Eigen::MatrixXd& normals) {
      Segment s;
      s.var_offset = b.offset + row0 * r;
      s.var_count = rows * r;
      s.tan_offset = tan;
      if (normals.cols() == 0) {
        s.Q = Eigen::MatrixXd::Identity(s.var_count, s.var_count);
      } else {
        Eigen::HouseholderQR<Eigen::MatrixXd> qr(normals);
        const Eigen::MatrixXd Qf = qr.householderQ();
        s.Q = Qf.rightCols(s.var_count - normals.cols());
      }
      tan += static_cast<int>(s.Q.cols());
      segments_.push_back(std::move(s));
    };
    bool trace = false;
    for (const Group& g : b.groups) trace = trace || g.trace;
    if (trace) {
      // Frobenius sphere: the only normal is vec(Y) (row-major).
      Eigen::MatrixXd nrm(b.n * r, 1);
      for (int i = 0; i < b.n; ++i)
        for (int c = 0; c < r; ++c) nrm(i * r + c, 0) = Yk(i, c);
      add(0, b.n, nrm);
      continue;
    }
    for (int i = 0; i < b.n;) {
      const int gi = b.row_group[i];
      if (gi < 0) {
        add(i, 1, Eigen::MatrixXd(r, 0));
        ++i;
        continue;
      }
      const Group& g = b.groups[gi];
      const int p = g.size;
      Eigen::MatrixXd nrm = Eigen::MatrixXd::Zero(p * r, p * (p + 1) / 2);
      int col = 0;
      for (int a = 0; a < p; ++a) {
        for (int c = a; c < p; ++c, ++col) {
          // d sym(V Y^T)_ac: rows a and c of V against rows c and a of Y.
          for (int q = 0; q < r; ++q) {
            nrm(a * r + q, col) += Yk(g.start + c, q);
            nrm(c * r + q, col) += Yk(g.start + a, q);
          }
        }
      }
      add(g.start, p, nrm);
      i = g.start + p;
    }
  }
  tangent_dim_ = tan;
}

bool KktNewtonSolver::Step(const Eigen::VectorXd& x, const Eigen::VectorXd& y,
                           Eigen::VectorXd* u, Eigen::VectorXd* dy) {
  const int nv = model_.num_vars(), m = model_.num_alm();
  TangentBasis(x);
  const int d = tangent_dim_;
  // Euclidean Hessian 2 S_y (x) I minus the Weingarten term.
  std::vector<std::vector<double>> coef;
  model_.Coefficients(y, &coef);
  Eigen::VectorXd grad = Eigen::VectorXd::Zero(nv), h;
  double obj;
  model_.Forward(x, &obj, &h);
  h -= model_.b();
  model_.Backward(x, y, &grad);
  std::vector<std::vector<Eigen::MatrixXd>> wein;
  model_.Weingarten(x, grad, &wein);
  H_.setZero(nv, nv);
  model_.DenseConstraintJacobian(x, &J_);
  for (size_t k = 0; k < model_.blocks().size(); ++k) {
    const Block& b = model_.blocks()[k];
    const int r = b.rank, o = b.offset;
    for (size_t p = 0; p < b.prow.size(); ++p) {
      const int i = b.prow[p], j = b.pcol[p];
      const double s = 2.0 * coef[k][p];
      for (int c = 0; c < r; ++c) {
        H_(o + i * r + c, o + j * r + c) += s;
        if (i != j) H_(o + j * r + c, o + i * r + c) += s;
      }
    }
    for (size_t gi = 0; gi < b.groups.size(); ++gi) {
      const Group& g = b.groups[gi];
      if (g.trace) {
        const double w = wein[k][gi](0, 0);
        for (int v = 0; v < b.n * r; ++v) H_(o + v, o + v) -= w;
        continue;
      }
      const Eigen::MatrixXd& M = wein[k][gi];
      for (int a = 0; a < g.size; ++a)
        for (int c = 0; c < g.size; ++c)
          for (int q = 0; q < r; ++q)
            H_(o + (g.start + a) * r + q, o + (g.start + c) * r + q) -= M(a, c);
    }
  }
  // Reduce: K = [B^T H B + delta I, B^T J^T; J B, -eps I].
  HB_.resize(nv, d);
  JB_.resize(m, d);
  for (const Segment& s : segments_) {
    HB_.middleCols(s.tan_offset, s.Q.cols()).noalias() =
        H_.middleCols(s.var_offset, s.var_count) * s.Q;
    JB_.middleCols(s.tan_offset, s.Q.cols()).noalias() =
        J_.middleCols(s.var_offset, s.var_count) * s.Q;
  }
  K_.setZero(d + m, d + m);
  for (const Segment& s : segments_) {
    K_.block(s.tan_offset, 0, s.Q.cols(), d).noalias() =
        s.Q.transpose() * HB_.middleRows(s.var_offset, s.var_count);
  }
  const double hmax =
      std::max(1.0, K_.topLeftCorner(d, d).cwiseAbs().maxCoeff());
  const double delta = reg_ * hmax, eps = reg_;
  K_.topLeftCorner(d, d).diagonal().array() += delta;
  K_.block(d, 0, m, d) = JB_;
  K_.block(0, d, d, m) = JB_.transpose();
  K_.bottomRightCorner(m, m).diagonal().setConstant(-eps);
  Eigen::VectorXd rhs(d + m);
  for (const Segment& s : segments_)
    rhs.segment(s.tan_offset, s.Q.cols()).noalias() =
        -s.Q.transpose() * grad.segment(s.var_offset, s.var_count);
  rhs.tail(m) = -h;
  ldlt_.compute(K_);
  if (ldlt_.info() != Eigen::Success) return false;

  const Eigen::VectorXd sol = ldlt_.solve(rhs);
  if (!sol.allFinite()) return false;
  u->setZero(nv);
  for (const Segment& s : segments_)
    u->segment(s.var_offset, s.var_count).noalias() =
        s.Q * sol.segment(s.tan_offset, s.Q.cols());
  *dy = -sol.tail(m);
  return true;
}

void KktNewtonSolver::Correction(const Eigen::VectorXd& h,
                                 Eigen::VectorXd* uc) const {
  const int d = tangent_dim_, m = model_.num_alm();
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(d + m);
  rhs.tail(m) = -h;
  const Eigen::VectorXd sol = ldlt_.solve(rhs);
  uc->setZero(model_.num_vars());
  for (const Segment& s : segments_)
    uc->segment(s.var_offset, s.var_count).noalias() =
        s.Q * sol.segment(s.tan_offset, s.Q.cols());
}

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik
