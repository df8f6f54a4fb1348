#include "sdp/internal/constrained_manifold.h"

#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "sdp/internal/row_axpy.h"
#include "sdp/internal/sparse_solve.h"

namespace ceres_ik {
namespace sdp {
namespace internal {

namespace {

// The Steihaug-Toint exit: eta += tau d (and heta += tau H d) with tau >= 0
// such that |eta + tau d| = radius.
void StepToBoundary(double radius, const Eigen::VectorXd& d,
                    const Eigen::VectorXd& hd, Eigen::VectorXd* eta,
                    Eigen::VectorXd* heta) {
  const double ed = eta->dot(d), dd = d.squaredNorm(), ee = eta->squaredNorm();
  const double tau =
      (-ed + std::sqrt(std::max(0.0, ed * ed + dd * (radius * radius - ee)))) /
      std::max(1e-300, dd);
  *eta += tau * d;
  *heta += tau * hd;
}

// rho regularisation of the trust region (the f round-off near the optimum).
constexpr double kRhoRegularization = 1e3;
// Relative CG residual floor (theta2: 17909 CG steps without, 305 with).
constexpr double kCgFloor = 0.1;
// Most CG steps per trust-region step.
constexpr int kMaxCgSteps = 500;
// Pivot ratio of G (min / max of the LDL^T pivots of K = J J^T and
// 1 - q^T K^{-1} q, or the squared Cholesky pivots of a dense G: an
// estimate of lambda_min / lambda_max) below which LICQ counts as failing:
// the solver hands over to the augmented Lagrangian. theta1, whose optimum
// violates LICQ (21 of 50 diagonal entries of X vanish there, and with them
// the gradients of the edge constraints between them), median solve
// 10.9 / 9.2 / 8.6 / 8.5 / 9.2 / 9.4 ms for 1e-2 / 3e-3 / 1e-3 / 3e-4 /
// 1e-4 / 1e-5 (docs/sdp_solver.md Sec. 3.4; 58 ms without a hand-off).
constexpr double kLicqRatio = 1e-3;
// Feasibility target of the restoration (scaled ||h||, times 1 + ||b||).
constexpr double kFeasibility = 1e-13;
// Trial points: restored to kTrialFeasibility and accepted up to
// kAcceptFeasibility (their f corrected by -y^T h); the iterate at exit is
// restored to kFeasibility. The trust region needs neither to the
// restoration's round-off floor: theta1 seeds 1-5 (callgrind Solver::Solve,
// docs/sdp_solver.md Sec. 7.11) 445.0 M in all with 1e-13 / 1e-10,
// 438.4 / 427.3 / 425.7 / 424.4 M with 1e-11 / 1e-9, 1e-11 / 1e-8,
// 1e-10 / 1e-8, 1e-9 / 1e-8 (fewer chord steps and trial
// refactorisations), 432.0 with 1e-10 / 3e-8 and 441.1 with 1e-8 / 1e-6
// (one seed's ALM after the hand-off doubled).
constexpr double kTrialFeasibility = 1e-10;
constexpr double kAcceptFeasibility = 1e-8;
// Chord steps of the retraction (3-10, with 2-4 Newton-chord steps after the
// refactorisation: theta1 within 3%); Newton steps of the initial
// restoration.
constexpr int kRetractionSteps = 10;
// Then up to this many refactorisations at the trial point (Newton).
constexpr int kRetractionNewton = 1;
// ... only when the chord steps ended with a scaled ||h|| up to this (times
// 1 + ||b||): from farther, 2 Newton steps never reached the acceptance
// residual (theta1, truss1/3/4: every one of the 12 such trials failed;
// those that passed started from <= 1.2e-4), and the trial factorisation
// costs as much as ~5 chord steps.
constexpr double kNewtonReach = 1e-3;
// A chord step that keeps more than this fraction of ||h|| above that
// residual ends the chord steps of a trial retraction (its linear rate would
// not bring ||h|| below kNewtonReach in the steps left: the trial fails).
constexpr double kChordStall = 0.8;
constexpr int kRestorationSteps = 30;
// Most CG steps TruncatedCg records for ReplayCg (theta1: 1-3 per step).
constexpr int kMaxReplaySteps = 64;

// The Frobenius-sphere group of block b (or null): Applicable allows a trace
// group only as the block's one group.
const Group* TraceGroup(const Block& b) {
  return b.groups.size() == 1 && b.groups[0].trace ? &b.groups[0] : nullptr;
}

// V -= sym(V Y^T) Y / t (the tangent projection of an identity group).
template <typename Square, typename Rows>
void ProjectRows(const Rows& Y, double inv_t, Eigen::Map<RowMatrix> V) {
  Square M(Y.rows(), Y.rows());
  M.noalias() = V * Y.transpose();
  const Square sym = (0.5 * inv_t) * (M + M.transpose());
  V.noalias() -= sym * Y;
}

}  // namespace

bool ConstraintProjector::Applicable(const Model& model) {
  if (model.num_alm() == 0 || model.num_alm() > kMaxManifoldConstraints ||
      model.num_boundary() > 0)
    return false;
  for (const Block& b : model.blocks()) {
    if (b.lin.size() > 0) return false;
    // A trace group covers the whole block: only alone.
    for (const Group& g : b.groups)
      if (g.trace && b.groups.size() > 1) return false;
  }
  return true;
}

bool ConstraintProjector::HasIdentityGroups(const Model& model) {
  for (const Block& b : model.blocks())
    for (const Group& g : b.groups)
      if (!g.trace) return true;
  return false;
}

double ConstraintProjector::Residual(const Eigen::VectorXd& x,
                                     Eigen::VectorXd* h) const {
  model_.Forward(x, nullptr, h);  // A(X) only
  *h -= model_.b();
  const double r = h->norm();
  return std::isfinite(r) ? r : std::numeric_limits<double>::infinity();
}

void ConstraintProjector::BuildStructure() {
  structure_.assign(model_.num_blocks(), BlockStructure());
  for (int k = 0; k < model_.num_blocks(); ++k) {
    const Block& b = model_.block(k);
    BlockStructure& st = structure_[k];
    // Distinct constraints per row of Y_k (the rows of J restricted to Y_a).
    std::vector<std::vector<int>> row_cons(b.n);
    const int np = static_cast<int>(b.prow.size());
    for (int p = 0; p < np; ++p) {
      for (int q = b.pstart[p]; q < b.pstart[p + 1]; ++q) {
        row_cons[b.prow[p]].push_back(b.cidx[q]);
        row_cons[b.pcol[p]].push_back(b.cidx[q]);
      }
    }
    st.row_start.assign(b.n + 1, 0);
    for (int a = 0; a < b.n; ++a) {
      std::sort(row_cons[a].begin(), row_cons[a].end());
      row_cons[a].erase(std::unique(row_cons[a].begin(), row_cons[a].end()),
                        row_cons[a].end());
      st.row_start[a + 1] = st.row_start[a] + row_cons[a].size();
      st.slot_cons.insert(st.slot_cons.end(), row_cons[a].begin(),
                          row_cons[a].end());
    }
    const auto slot = [&](int a, int i) {
      const auto it =
          std::lower_bound(row_cons[a].begin(), row_cons[a].end(), i);
      return st.row_start[a] + static_cast<int>(it - row_cons[a].begin());
    };
    st.slot_r.resize(b.cval.size());
    st.slot_c.resize(b.cval.size());
    for (int p = 0; p < np; ++p) {
      for (int q = b.pstart[p]; q < b.pstart[p + 1]; ++q) {
        st.slot_r[q] = slot(b.prow[p], b.cidx[q]);
        st.slot_c[q] = slot(b.pcol[p], b.cidx[q]);
      }
    }
    // Units: identity groups (not a trace group: its block is handled row
    // by row plus the rank-one correction), and single rows.
    st.unit_row.assign(1, 0);
    st.unit_start.assign(1, 0);
    st.unit_cons.clear();
    st.unit_group.clear();
    st.unit_scale.clear();
    st.slot_pos.assign(st.slot_cons.size(), 0);
    const bool trace_block = TraceGroup(b) != nullptr;
    for (int a = 0; a < b.n;) {
      const int gi = trace_block ? -1 : b.row_group[a];
      const int end = gi >= 0 ? b.groups[gi].start + b.groups[gi].size : a + 1;
      std::vector<int> cons;
      for (int r = a; r < end; ++r)
        cons.insert(cons.end(), row_cons[r].begin(), row_cons[r].end());
      std::sort(cons.begin(), cons.end());
      cons.erase(std::unique(cons.begin(), cons.end()), cons.end());
      for (int r = a; r < end; ++r)
        for (int s = st.row_start[r]; s < st.row_start[r + 1]; ++s)
          st.slot_pos[s] = static_cast<int>(
              std::lower_bound(cons.begin(), cons.end(), st.slot_cons[s]) -
              cons.begin());
      st.unit_cons.insert(st.unit_cons.end(), cons.begin(), cons.end());
      st.unit_start.push_back(static_cast<int>(st.unit_cons.size()));
      st.unit_row.push_back(end);
      st.unit_group.push_back(gi >= 0);
      st.unit_scale.push_back(gi >= 0 ? b.groups[gi].scale : 1.0);
      a = end;
    }
  }
}

void ConstraintProjector::BuildSparsePattern() {
  const int m = model_.num_alm();
  int trace_blocks = 0;
  for (const Block& b : model_.blocks())
    trace_blocks += TraceGroup(b) != nullptr && !b.cidx.empty();
  sparse_ = trace_blocks <= 1;
  if (!sparse_) return;
  // Every (lower, upper) pair of constraints that meet in a unit, in the
  // order Factorize accumulates them.
  const auto for_each_pair = [&](const auto& visit) {
    for (int k = 0; k < model_.num_blocks(); ++k) {
      if (model_.block(k).cidx.empty()) continue;
      const BlockStructure& st = structure_[k];
      for (size_t u = 0; u + 1 < st.unit_start.size(); ++u)
        for (int s = st.unit_start[u]; s < st.unit_start[u + 1]; ++s)
          for (int t = s; t < st.unit_start[u + 1]; ++t) {
            const int i = st.unit_cons[s], j = st.unit_cons[t];
            visit(std::max(i, j), std::min(i, j));
          }
    }
  };
  std::vector<Eigen::Triplet<double>> trip;
  for_each_pair([&](int r, int c) { trip.emplace_back(r, c, 0.0); });
  for (int i = 0; i < m; ++i) trip.emplace_back(i, i, 0.0);
  k_.resize(m, m);
  k_.setFromTriplets(trip.begin(), trip.end());
  k_.makeCompressed();
  // Value index of every accumulated pair, in the order of Factorize.
  pair_index_.clear();
  const auto index = [&](int r, int c) {
    const int* begin = k_.innerIndexPtr() + k_.outerIndexPtr()[c];
    const int* end = k_.innerIndexPtr() + k_.outerIndexPtr()[c + 1];
    return static_cast<int>(std::lower_bound(begin, end, r) -
                            k_.innerIndexPtr());
  };
  for_each_pair([&](int r, int c) { pair_index_.push_back(index(r, c)); });
  ldlt_.analyzePattern(k_);
}

bool ConstraintProjector::Factorize(const Eigen::VectorXd& x,
                                    double min_ratio) {
  const int m = model_.num_alm();
  if (structure_.empty()) {
    BuildStructure();
    BuildSparsePattern();
  }
  // K = J P_b J^T accumulated unit by unit (BlockStructure): with V_a the
  // rows of J on Y_a (one per constraint touching row a), a single row adds
  // V_a V_a^T and an identity group I adds Z_I Z_I^T (Z_I: the group's
  // rows of J, projected onto its tangent space); then G = K - q q^T on a
  // trace sphere. Sparse: K's lower triangle in k_
  // (sparse LDL^T, G^{-1} by Sherman-Morrison); dense: G in g_.
  if (sparse_) {
    std::fill(k_.valuePtr(), k_.valuePtr() + k_.nonZeros(), 0.0);
  } else {
    g_.setZero(m, m);
  }
  has_q_ = false;
  size_t pair = 0;
  for (int k = 0; k < model_.num_blocks(); ++k) {
    const Block& b = model_.block(k);
    if (b.cidx.empty()) continue;
    const BlockStructure& st = structure_[k];
    const auto Yk = model_.Y(x, k);
    v_.setZero(st.slot_cons.size(), b.rank);
    const int np = static_cast<int>(b.prow.size());
    for (int p = 0; p < np; ++p) {
      const int r = b.prow[p], c = b.pcol[p];
      for (int q = b.pstart[p]; q < b.pstart[p + 1]; ++q) {
        const double v = 2.0 * b.cval[q];
        const int n = b.rank;
        RowAxpy(v, Yk.data() + c * n, v_.data() + st.slot_r[q] * n, n);
        if (r != c)
          RowAxpy(v, Yk.data() + r * n, v_.data() + st.slot_c[q] * n, n);
      }
    }
    double* kv = sparse_ ? k_.valuePtr() : nullptr;
    const int r = b.rank;
    for (size_t u = 0; u + 1 < st.unit_start.size(); ++u) {
      const int c0 = st.unit_start[u], nc = st.unit_start[u + 1] - c0;
      const int a0 = st.unit_row[u], na = st.unit_row[u + 1] - a0;
      if (st.unit_group[u]) {
        // Z: row l = vec(P_b(J_l restricted to Y_I)), P_b(V) = V -
        // sym(V Y_I^T) Y_I / t; the group's part of G is Z Z^T.
        zu_.setZero(nc, na * r);
        for (int a = a0; a < a0 + na; ++a)
          for (int s = st.row_start[a]; s < st.row_start[a + 1]; ++s)
            zu_.row(st.slot_pos[s]).segment((a - a0) * r, r) = v_.row(s);
        const auto YI = Yk.middleRows(a0, na);
        const double inv_t = 1.0 / st.unit_scale[u];
        for (int l = 0; l < nc; ++l) {
          Eigen::Map<RowMatrix> V(zu_.row(l).data(), na, r);
          if (na <= kSmallGroup) {
            ProjectRows<SmallMatrix>(YI, inv_t, V);
          } else {
            ProjectRows<Eigen::MatrixXd>(YI, inv_t, V);
          }
        }
        gu_.noalias() = zu_ * zu_.transpose();
      } else {
        // One row: its slots are the unit's constraints, in order.
        gu_.resize(nc, nc);
        for (int s = 0; s < nc; ++s)
          for (int t = s; t < nc; ++t)
            gu_(s, t) = RowDot(v_.data() + (st.row_start[a0] + s) * r,
                               v_.data() + (st.row_start[a0] + t) * r, r);
      }
      for (int s = 0; s < nc; ++s) {
        const int i = st.unit_cons[c0 + s];
        for (int t = s; t < nc; ++t, ++pair) {
          const double d = gu_(s, t);
          if (sparse_) {
            kv[pair_index_[pair]] += d;  // a unit's constraints are distinct
            continue;
          }
          g_(i, st.unit_cons[c0 + t]) += d;
          if (t != s) g_(st.unit_cons[c0 + t], i) += d;
        }
      }
    }
    // Frobenius sphere: P_b = I - u u^T on the block, u = Y / |Y|, so
    // G = K - (J u)(J u)^T.
    if (TraceGroup(b) == nullptr) continue;
    const double norm = std::max(1e-300, Yk.norm());
    q_.setZero(m);
    for (int a = 0; a < b.n; ++a)
      for (int s = st.row_start[a]; s < st.row_start[a + 1]; ++s)
        q_(st.slot_cons[s]) += v_.row(s).dot(Yk.row(a)) / norm;
    if (sparse_) {
      has_q_ = true;
    } else {
      g_.noalias() -= q_ * q_.transpose();
    }
  }
  pivot_ratio_ = 0.0;
  if (sparse_) {
    ldlt_.factorize(k_);
    if (ldlt_.info() != Eigen::Success) return false;
    // vectorD() returns a copy: once per factorisation, for SolveK.
    const Eigen::VectorXd d = ldlt_.vectorD();
    if (!(d.minCoeff() > 0.0)) return false;
    inv_d_ = d.cwiseInverse();
    pivot_ratio_ = d.minCoeff() / d.maxCoeff();
    if (has_q_) {
      // G = K - q q^T is positive definite iff 1 - q^T K^{-1} q > 0; that
      // fraction also bounds how much of K's curvature G keeps along q.
      SolveK(q_, &kq_);
      smw_ = 1.0 - q_.dot(kq_);
      pivot_ratio_ = std::min(pivot_ratio_, smw_);
    }
  } else {
    llt_.compute(g_);
    if (llt_.info() != Eigen::Success) return false;
    const Eigen::VectorXd piv = llt_.matrixLLT().diagonal().cwiseAbs2();
    pivot_ratio_ = piv.minCoeff() / std::max(1e-300, piv.maxCoeff());
  }
  return std::isfinite(pivot_ratio_) && pivot_ratio_ >= min_ratio;
}

void ConstraintProjector::Solve(const Eigen::VectorXd& rhs,
                                Eigen::VectorXd* z) const {
  if (!sparse_) {
    *z = llt_.solve(rhs);
    return;
  }
  SolveK(rhs, z);
  if (has_q_) *z += kq_ * (q_.dot(*z) / smw_);
}

void ConstraintProjector::SolveK(const Eigen::VectorXd& rhs,
                                 Eigen::VectorXd* z) const {
  // ldlt_.solve(rhs) with the transposed solve of sparse_solve.h.
  const int m = static_cast<int>(rhs.size());
  const auto& perm = ldlt_.permutationP().indices();
  Eigen::VectorXd& u = solve_scratch_;
  u.resize(m);
  for (int a = 0; a < m; ++a) u(perm(a)) = rhs(a);
  const auto& L = ldlt_.matrixL().nestedExpression();
  FactorLowerSolve(L, true, u.data());
  for (int a = 0; a < m; ++a) u(a) = inv_d_(a) * u(a);
  FactorLowerTransposeSolve(L, true, u.data());
  z->resize(m);
  for (int a = 0; a < m; ++a) (*z)(a) = u(perm(a));
}

void ConstraintProjector::Project(const Eigen::VectorXd& x,
                                  Eigen::VectorXd* v) {
  model_.LinearizedA(x, *v, &z_);
  Solve(z_, &w_);
  t_.setZero(model_.num_vars());
  model_.ApplyConstraints(x, w_, &t_);
  model_.Project(x, &t_);
  *v -= t_;
}

void ConstraintProjector::Multipliers(const Eigen::VectorXd& x,
                                      const Eigen::VectorXd& g,
                                      Eigen::VectorXd* y) {
  model_.LinearizedA(x, g, &z_);
  // LinearizedA gives J g = 2 <A_i Y, g>, i.e. <grad h_i, g>.
  Solve(z_, y);
}

double ConstraintProjector::Restore(Eigen::VectorXd* xt, double tol, int steps,
                                    double stall_above) {
  // Member vectors: this runs ~8 chord steps per trial point.
  Eigen::VectorXd& h = h_;
  double res = Residual(*xt, &h);
  for (int s = 0; s < steps && res > tol; ++s) {
    Solve(h, &w_);
    t_.setZero(model_.num_vars());
    model_.ApplyConstraints(*xt, w_, &t_);
    model_.Project(*xt, &t_);
    x_try_ = *xt - t_;
    model_.Retract(&x_try_);
    Eigen::VectorXd& h_try = h_try_;
    const double r = Residual(x_try_, &h_try);
    if (!(r < res)) break;  // round-off floor or divergence: keep the best
    const bool stalled = r > stall_above && r > kChordStall * res;
    xt->swap(x_try_);
    h.swap(h_try);
    res = r;
    if (stalled) break;
  }
  return res;
}

double ConstraintProjector::DampedRestore(Eigen::VectorXd* xt, double res) {
  Eigen::VectorXd h;
  Residual(*xt, &h);
  Solve(h, &w_);
  t_.setZero(model_.num_vars());
  model_.ApplyConstraints(*xt, w_, &t_);
  model_.Project(*xt, &t_);
  for (double step = 0.5; step >= 1.0 / 1024.0; step *= 0.5) {
    x_try_ = *xt - step * t_;
    model_.Retract(&x_try_);
    const double r = Residual(x_try_, &h);
    if (r < res) {
      xt->swap(x_try_);
      return r;
    }
  }
  return res;
}

bool ConstrainedManifoldSolver::Linearize(const Eigen::VectorXd& x,
                                          bool factorize) {
  if (factorize) {
    ++factorizations_;
    if (!base().Factorize(x, kLicqRatio)) return false;
  }
  Eigen::VectorXd h;
  double obj;
  model_.Forward(x, &obj, &h);
  f_ = obj;
  const int m = model_.num_alm();
  egrad_.setZero(model_.num_vars());
  model_.Backward(x, Eigen::VectorXd::Zero(m), &egrad_);  // 2 C Y
  model_.Project(x, &egrad_);
  base().Multipliers(x, egrad_, &y_);
  egrad_.setZero(model_.num_vars());
  model_.Backward(x, y_, &egrad_);  // 2 (C - sum y_i A_i) Y
  grad_ = egrad_;
  model_.Project(x, &grad_);
  base().Project(x, &grad_);
  zero_res_.setZero(m);
  hessian_.Linearize(x, y_, 0.0, zero_res_, egrad_);
  return grad_.allFinite() && std::isfinite(f_);
}

void ConstrainedManifoldSolver::ApplyHessian(const Eigen::VectorXd& x,
                                             const Eigen::VectorXd& u,
                                             Eigen::VectorXd* out) {
  hessian_.Apply(u, out);
  base().Project(x, out);
  ++cg_iterations_;
}

void ConstrainedManifoldSolver::TruncatedCg(const Eigen::VectorXd& x,
                                            Eigen::VectorXd* eta,
                                            Eigen::VectorXd* heta) {
  const int nv = model_.num_vars();
  eta->setZero(nv);
  heta->setZero(nv);
  r_ = grad_;
  d_ = -r_;
  const double g0 = r_.norm();
  const double target = g0 * std::max(kCgFloor, std::min(0.1, g0));
  double rr = r_.squaredNorm();
  const int cap = std::min(kMaxCgSteps, nv);
  cg_dhd_.clear();
  replay_valid_ = true;
  replay_radius_ = radius_;
  const auto to_boundary = [&](const Eigen::VectorXd& d,
                               const Eigen::VectorXd& hd) {
    StepToBoundary(radius_, d, hd, eta, heta);
  };
  for (int j = 0; j < cap; ++j) {
    ApplyHessian(x, d_, &hd_);
    const double dhd = d_.dot(hd_);
    if (j < kMaxReplaySteps) {
      if (static_cast<int>(cg_d_.size()) <= j) {
        cg_d_.emplace_back();
        cg_hd_.emplace_back();
      }
      cg_d_[j] = d_;
      cg_hd_[j] = hd_;
      cg_dhd_.push_back(dhd);
    } else {
      replay_valid_ = false;
    }
    if (!(dhd > 0.0)) {
      to_boundary(d_, hd_);
      return;
    }
    const double alpha = rr / dhd;
    if ((*eta + alpha * d_).norm() >= radius_) {
      to_boundary(d_, hd_);
      return;
    }
    *eta += alpha * d_;
    *heta += alpha * hd_;
    r_ += alpha * hd_;
    const double rr_new = r_.squaredNorm();
    if (std::sqrt(rr_new) <= target) return;
    d_ = -r_ + (rr_new / rr) * d_;
    rr = rr_new;
  }
}

void ConstrainedManifoldSolver::ReplayCg(Eigen::VectorXd* eta,
                                         Eigen::VectorXd* heta) const {
  const int nv = model_.num_vars();
  eta->setZero(nv);
  heta->setZero(nv);
  // The residual r and rr = |r|^2 (alpha = rr / d^T H d) as in TruncatedCg.
  Eigen::VectorXd r = grad_;
  double rr = r.squaredNorm();
  const double g0 = std::sqrt(rr);
  const double target = g0 * std::max(kCgFloor, std::min(0.1, g0));
  const auto to_boundary = [&](const Eigen::VectorXd& d,
                               const Eigen::VectorXd& hd) {
    StepToBoundary(radius_, d, hd, eta, heta);
  };
  for (size_t j = 0; j < cg_dhd_.size(); ++j) {
    const Eigen::VectorXd& d = cg_d_[j];
    const Eigen::VectorXd& hd = cg_hd_[j];
    if (!(cg_dhd_[j] > 0.0)) {
      to_boundary(d, hd);
      return;
    }
    const double alpha = rr / cg_dhd_[j];
    if ((*eta + alpha * d).norm() >= radius_) {
      to_boundary(d, hd);
      return;
    }
    *eta += alpha * d;
    *heta += alpha * hd;
    r += alpha * hd;
    const double rr_new = r.squaredNorm();
    if (std::sqrt(rr_new) <= target) return;
    rr = rr_new;
  }
}

ConstrainedResult ConstrainedManifoldSolver::Minimize(
    Eigen::VectorXd* x, Eigen::VectorXd* y, double tolerance,
    int max_iterations, Clock::time_point deadline) {
  ConstrainedResult res;
  const double feas = kFeasibility * (1.0 + model_.b().norm());
  // A trial point is kept with a residual up to this (its f corrected by
  // -y^T h); the restoration aims at feas.
  const double accept_feas = kAcceptFeasibility * (1.0 + model_.b().norm());
  const double trial_feas = kTrialFeasibility * (1.0 + model_.b().norm());
  const double newton_reach = kNewtonReach * (1.0 + model_.b().norm());
  // Onto M: Newton (Gauss-Newton with a fresh G) steps from the entry point.
  {
    Eigen::VectorXd xt = *x, h;
    double r = base().Residual(xt, &h);
    for (int s = 0; s < kRestorationSteps && r > feas; ++s) {
      ++factorizations_;
      if (!base().Factorize(xt, kLicqRatio)) {
        res.licq_failed = true;
        return res;
      }
      const double prev = r;
      r = base().Restore(&xt, feas, 1);
      // Far from M (IK relaxations from a random start: ||h|| ~ 1) the full
      // step can overshoot; shorter ones before giving up.
      if (!(r < prev) && r > 1e3 * feas) r = base().DampedRestore(&xt, r);
      if (!(r < prev) && r > 1e3 * feas) {
        res.licq_failed = true;
        return res;
      }
    }
    if (r > feas) {
      res.licq_failed = true;
      return res;
    }
    x->swap(xt);
  }
  if (!Linearize(*x)) {
    res.licq_failed = true;
    return res;
  }
  replay_valid_ = false;
  *y = y_;
  const double xnorm = x->norm();
  const double max_radius = 2.0 * xnorm;
  if (!(radius_ > 0.0)) radius_ = 0.2 * xnorm;
  radius_ = std::max(radius_, 1e-8 * xnorm);
  Eigen::VectorXd eta, heta, xt, h;
  double gnorm = grad_.norm();
  // The iterate's G is a trial point's reused factor (below), or x is only
  // within accept_feas of M: exits other than a LICQ failure (after which
  // the augmented Lagrangian takes over from x and y) restore x to feas and
  // linearize it with a fresh factor, so that the certificate sees exact
  // multipliers.
  bool reused = false;
  const auto exact_at_exit = [&]() {
    base().Restore(x, feas, kRetractionSteps);
    if (!Linearize(*x)) {
      res.licq_failed = true;
      return false;
    }
    *y = y_;
    gnorm = grad_.norm();
    reused = false;
    return true;
  };
  while (true) {
    res.gradient_norm = gnorm;
    if (gnorm <= tolerance) {
      if (reused) {
        if (!exact_at_exit()) break;
        if (gnorm > tolerance) continue;
        res.gradient_norm = gnorm;
      } else if (base().Residual(*x, &h) > feas) {
        base().Restore(x, feas, kRetractionSteps);  // x moves by O(h)
      }
      res.converged = true;
      break;
    }
    if (res.iterations >= max_iterations || Clock::now() > deadline) break;
    if (radius_ < 1e-14 * xnorm) break;
    ++res.iterations;
    if (replay_rejected_ && replay_valid_ && radius_ < replay_radius_) {
      ReplayCg(&eta, &heta);
    } else {
      TruncatedCg(*x, &eta, &heta);
    }
    const double mdec = -(grad_.dot(eta) + 0.5 * eta.dot(heta));
    xt = *x + eta;
    model_.Retract(&xt);
    double r = base().Restore(&xt, trial_feas, kRetractionSteps, newton_reach);
    bool trial_factored = false;
    for (int s = 0;
         s < kRetractionNewton && r > accept_feas && r <= newton_reach; ++s) {
      ++factorizations_;
      trial_factored = trial().Factorize(xt, kLicqRatio);
      if (!trial_factored) break;
      r = trial().Restore(&xt, trial_feas, 2);
    }
    double rho = -std::numeric_limits<double>::infinity();
    double ft = 0.0;
    if (r <= accept_feas) {
      // f - y^T h: f at the nearest point of M to second order, so that a
      // residual at the round-off floor of the restoration does not spoil rho.
      model_.Forward(xt, &ft, &h);
      h -= model_.b();
      ft -= y_.dot(h);
      const double delta = kRhoRegularization *
                           std::numeric_limits<double>::epsilon() *
                           std::max(1.0, std::fabs(f_));
      rho = (f_ - ft + delta) / (mdec + delta);
    }
    const bool accept = rho > 0.1;
    if (rho < 0.25) {
      radius_ *= 0.25;
    } else if (rho > 0.75 && eta.norm() >= 0.99 * radius_) {
      radius_ = std::min(2.0 * radius_, max_radius);
    }
    if (!accept) continue;
    replay_valid_ = false;  // a new point
    // Linearize the new point where it stays: the Hessian keeps a reference
    // to its point (AugmentedLagrangianHessian::Linearize), and xt is the
    // next trial point (linearized at xt and then swapped, the base
    // projection in every Hessian-vector product was that of the previous
    // iterate or of a rejected trial point).
    x->swap(xt);
    // With a Newton refactorisation at the trial point, that factor serves
    // the new iterate: G there and at x differ by the 2 Newton steps
    // (|h| <= kNewtonReach before them), i.e. in the order of the residual,
    // and the trust region only needs x on M and the multipliers to about
    // the hand-off gradient (theta1: 16 of 40 factorisations saved,
    // docs/sdp_solver.md Sec. 7.11).
    if (trial_factored) base_ = 1 - base_;
    reused = trial_factored;
    if (!Linearize(*x, !trial_factored)) {
      // LICQ fails at the new point: stop at the last good one.
      x->swap(xt);
      res.licq_failed = true;
      break;
    }
    *y = y_;
    gnorm = grad_.norm();
  }
  if (!res.licq_failed && !res.converged &&
      (reused || base().Residual(*x, &h) > feas)) {
    exact_at_exit();
    res.gradient_norm = gnorm;
  }
  return res;
}

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik
