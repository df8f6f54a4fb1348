// Model's evaluation functions: the augmented Lagrangian (eq. 4), its
// gradient and Hessian pieces, and the manifold operations (manifold.h) over
// the whole factor vector.
#include "sdp/internal/manifold.h"
#include "sdp/internal/model.h"
#include "sdp/internal/row_axpy.h"

namespace ceres_ik {
namespace sdp {
namespace internal {

namespace {

// The q x r product cu^T Y of a low-rank objective. Forward and
// AddLowRankObjective run in every Hessian-vector product, chord step and
// evaluation; a heap temporary each time (two in AddLowRankObjective) was
// most of theta1's ~2000 allocations per solve and ~4% of its wall time in
// malloc / free (perf; docs/sdp_solver.md Sec. 7.11). Per thread, reused.
Eigen::MatrixXd& LowRankScratch() {
  thread_local Eigen::MatrixXd w;
  return w;
}

// Up to this rank of C, cu^T Z and cu w are formed column by column of cu
// (matrix-vector and rank-one products): Eigen's blocked matrix product for
// the 1 x n times n x r of theta* (C = J) cost ~3x the flops' worth in
// packing and blocking (callgrind, docs/sdp_solver.md Sec. 7.11).
constexpr int kLowRankByColumns = 4;

// w = cu^T Z (q x r).
template <typename Rows>
void LowRankProduct(const Block& b, const Rows& Z, Eigen::MatrixXd* w) {
  w->resize(b.cu.cols(), Z.cols());
  if (b.cu.cols() > kLowRankByColumns) {
    w->noalias() = b.cu.transpose() * Z;
    return;
  }
  for (int l = 0; l < b.cu.cols(); ++l)
    w->row(l).noalias() = b.cu.col(l).transpose() * Z;
}

// out += 2 cu diag(cs) cu^T Z (the low-rank objective of a block).
void AddLowRankObjective(const Block& b, const Eigen::Map<const RowMatrix>& Z,
                         Eigen::Map<RowMatrix>* out) {
  Eigen::MatrixXd& w = LowRankScratch();
  LowRankProduct(b, Z, &w);
  for (int l = 0; l < w.rows(); ++l) w.row(l) *= 2.0 * b.cs(l);
  if (b.cu.cols() > kLowRankByColumns) {
    out->noalias() += b.cu * w;
    return;
  }
  for (int l = 0; l < w.rows(); ++l) out->noalias() += b.cu.col(l) * w.row(l);
}

}  // namespace

void Model::Forward(const Eigen::VectorXd& x, double* obj,
                    Eigen::VectorXd* ax) const {
  double f = 0.0;
  ax->setZero(num_alm());
  for (size_t k = 0; k < blocks_.size(); ++k) {
    const Block& b = blocks_[k];
    const auto Yk = Y(x, static_cast<int>(k));
    if (b.low_rank_c()) {
      if (obj != nullptr) {
        Eigen::MatrixXd& w = LowRankScratch();
        LowRankProduct(b, Yk, &w);
        f += w.rowwise().squaredNorm().dot(b.cs);
      }
      for (int p : b.alm_pos) {
        const int r = b.prow[p], c = b.pcol[p], n = b.rank;
        double d = RowDot(Yk.data() + r * n, Yk.data() + c * n, n);
        if (r != c) d *= 2.0;
        for (int q = b.pstart[p]; q < b.pstart[p + 1]; ++q) {
          (*ax)(b.cidx[q]) += b.cval[q] * d;
        }
      }
      continue;
    }
    const int np = static_cast<int>(b.prow.size());
    for (int p = 0; p < np; ++p) {
      const int r = b.prow[p], c = b.pcol[p], n = b.rank;
      double d = RowDot(Yk.data() + r * n, Yk.data() + c * n, n);
      if (r != c) d *= 2.0;
      f += b.pc[p] * d;
      for (int q = b.pstart[p]; q < b.pstart[p + 1]; ++q) {
        (*ax)(b.cidx[q]) += b.cval[q] * d;
      }
    }
  }
  if (obj != nullptr) *obj = f;
}

void Model::DenseConstraintJacobian(const Eigen::VectorXd& x,
                                    Eigen::MatrixXd* jacobian) const {
  Eigen::MatrixXd& J = *jacobian;
  J.setZero(num_alm(), num_vars());
  for (int k = 0; k < num_blocks(); ++k) {
    const Block& b = block(k);
    const auto Yk = Y(x, k);
    const int r = b.rank, o = b.offset;
    for (size_t pos = 0; pos < b.prow.size(); ++pos) {
      const int i = b.prow[pos], j = b.pcol[pos];
      for (int q = b.pstart[pos]; q < b.pstart[pos + 1]; ++q) {
        const double v = (i == j ? 1.0 : 2.0) * b.cval[q];
        for (int c = 0; c < r; ++c) {
          J(b.cidx[q], o + i * r + c) += v * Yk(j, c);
          J(b.cidx[q], o + j * r + c) += v * Yk(i, c);
        }
      }
    }
  }
}

namespace {

// Per-position coefficients of one block for GatherRows (thread_local: no
// allocation per product once grown).
std::vector<double>& PositionScratch(const Block& b) {
  thread_local std::vector<double> c2;
  if (c2.size() < b.prow.size()) c2.resize(b.prow.size());
  return c2;
}

// The scatter over the visited positions as one gather per row.
void GatherBlockRows(const Block& b, const double* c2, const double* z,
                     double* o) {
  GatherRows(b.inc_start, b.inc_pos, b.inc_partner, c2, z, o, b.n, b.rank);
}

}  // namespace

void Model::Backward(const Eigen::VectorXd& x, const Eigen::VectorXd& lambda,
                     Eigen::VectorXd* grad) const {
  for (size_t k = 0; k < blocks_.size(); ++k) {
    const Block& b = blocks_[k];
    const auto Yk = Y(x, static_cast<int>(k));
    Eigen::Map<RowMatrix> Gk(grad->data() + b.offset, b.n, b.rank);
    std::vector<double>& c2 = PositionScratch(b);
    const auto coef = [&](int p, double c) {
      for (int q = b.pstart[p]; q < b.pstart[p + 1]; ++q) {
        c -= lambda(b.cidx[q]) * b.cval[q];
      }
      c2[p] = 2.0 * c;
    };
    if (b.low_rank_c()) {
      AddLowRankObjective(b, Yk, &Gk);
      for (int p : b.alm_pos) coef(p, 0.0);
    } else {
      const int np = static_cast<int>(b.prow.size());
      for (int p = 0; p < np; ++p) coef(p, b.pc[p]);
    }
    GatherBlockRows(b, c2.data(), Yk.data(), Gk.data());
  }
}

void Model::Coefficients(const Eigen::VectorXd& lambda,
                         std::vector<std::vector<double>>* coef,
                         bool without_low_rank) const {
  coef->resize(blocks_.size());
  for (size_t k = 0; k < blocks_.size(); ++k) {
    const Block& b = blocks_[k];
    const int np = static_cast<int>(b.prow.size());
    (*coef)[k].resize(np);
    const bool skip_c = without_low_rank && b.low_rank_c();
    for (int p = 0; p < np; ++p) {
      double c = skip_c ? 0.0 : b.pc[p];
      for (int q = b.pstart[p]; q < b.pstart[p + 1]; ++q) {
        c -= lambda(b.cidx[q]) * b.cval[q];
      }
      (*coef)[k][p] = c;
    }
  }
}

void Model::ApplyCoefficients(const std::vector<std::vector<double>>& coef,
                              const Eigen::VectorXd& z,
                              Eigen::VectorXd* out) const {
  for (size_t k = 0; k < blocks_.size(); ++k) {
    const Block& b = blocks_[k];
    const auto Zk = Y(z, static_cast<int>(k));
    Eigen::Map<RowMatrix> Ok(out->data() + b.offset, b.n, b.rank);
    std::vector<double>& c2 = PositionScratch(b);
    if (b.low_rank_c()) {
      AddLowRankObjective(b, Zk, &Ok);
      for (int p : b.alm_pos) c2[p] = 2.0 * coef[k][p];
    } else {
      const int np = static_cast<int>(b.prow.size());
      for (int p = 0; p < np; ++p) c2[p] = 2.0 * coef[k][p];
    }
    GatherBlockRows(b, c2.data(), Zk.data(), Ok.data());
  }
}

void Model::LinearizedA(const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                        Eigen::VectorXd* delta) const {
  delta->setZero(num_alm());
  if (num_alm() == 0) return;
  for (size_t k = 0; k < blocks_.size(); ++k) {
    const Block& b = blocks_[k];
    if (b.cidx.empty()) continue;
    const auto Yk = Y(x, static_cast<int>(k));
    const auto Uk = Y(u, static_cast<int>(k));
    const auto add = [&](int p) {
      if (b.pstart[p] == b.pstart[p + 1]) return;
      const int r = b.prow[p], c = b.pcol[p], n = b.rank;
      const double* y = Yk.data();
      const double* u = Uk.data();
      const double d = r == c ? 2.0 * RowDot(y + r * n, u + r * n, n)
                              : 2.0 * (RowDot(y + r * n, u + c * n, n) +
                                       RowDot(u + r * n, y + c * n, n));
      for (int q = b.pstart[p]; q < b.pstart[p + 1]; ++q) {
        (*delta)(b.cidx[q]) += b.cval[q] * d;
      }
    };
    // With a low-rank C only the positions in alm_pos carry constraint
    // entries (the same ones in the same order: identical sums).
    if (b.low_rank_c()) {
      for (int p : b.alm_pos) add(p);
      continue;
    }
    const int np = static_cast<int>(b.prow.size());
    for (int p = 0; p < np; ++p) add(p);
  }
}

void Model::ApplyConstraints(const Eigen::VectorXd& x, const Eigen::VectorXd& w,
                             Eigen::VectorXd* out) const {
  if (num_alm() == 0) return;
  for (size_t k = 0; k < blocks_.size(); ++k) {
    const Block& b = blocks_[k];
    if (b.cidx.empty()) continue;
    const auto Yk = Y(x, static_cast<int>(k));
    Eigen::Map<RowMatrix> Ok(out->data() + b.offset, b.n, b.rank);
    std::vector<double>& c2 = PositionScratch(b);
    const auto coef = [&](int p) {
      double c = 0.0;
      for (int q = b.pstart[p]; q < b.pstart[p + 1]; ++q) {
        c += w(b.cidx[q]) * b.cval[q];
      }
      c2[p] = 2.0 * c;
    };
    if (b.low_rank_c()) {
      for (int p : b.alm_pos) coef(p);
    } else {
      const int np = static_cast<int>(b.prow.size());
      for (int p = 0; p < np; ++p) coef(p);
    }
    GatherBlockRows(b, c2.data(), Yk.data(), Ok.data());
  }
}

double Model::Evaluate(const Eigen::VectorXd& x, const Eigen::VectorXd& y,
                       double sigma, Eigen::VectorXd* grad,
                       Eigen::VectorXd* residual) const {
  double obj;
  Forward(x, &obj, residual);
  *residual -= b_;
  const double f =
      obj - y.dot(*residual) + 0.5 * sigma * residual->squaredNorm();
  if (grad != nullptr) {
    const Eigen::VectorXd lambda = y - sigma * (*residual);
    grad->setZero(num_vars_);
    Backward(x, lambda, grad);
  }
  return f;
}

void Model::Weingarten(const Eigen::VectorXd& x, const Eigen::VectorXd& g,
                       std::vector<std::vector<Eigen::MatrixXd>>* m) const {
  m->assign(blocks_.size(), {});
  for (size_t k = 0; k < blocks_.size(); ++k) {
    NormalMultipliers(blocks_[k], Y(x, static_cast<int>(k)),
                      Y(g, static_cast<int>(k)), &(*m)[k]);
  }
}

void Model::ApplyWeingarten(const std::vector<std::vector<Eigen::MatrixXd>>& m,
                            const Eigen::VectorXd& u,
                            Eigen::VectorXd* out) const {
  for (size_t k = 0; k < blocks_.size(); ++k) {
    const Block& b = blocks_[k];
    if (b.groups.empty()) continue;
    ApplyWeingartenBlock(b, m[k], Y(u, static_cast<int>(k)),
                         Y(*out, static_cast<int>(k)));
  }
}

void Model::Project(const Eigen::VectorXd& x, Eigen::VectorXd* v) const {
  for (size_t k = 0; k < blocks_.size(); ++k) {
    const Block& b = blocks_[k];
    if (b.groups.empty() && b.lin.size() == 0) continue;
    ProjectToTangent(b, Y(x, static_cast<int>(k)), Y(*v, static_cast<int>(k)));
  }
}

void Model::Retract(Eigen::VectorXd* x) const {
  for (size_t k = 0; k < blocks_.size(); ++k) {
    const Block& b = blocks_[k];
    if (b.groups.empty() && b.lin.size() == 0) continue;
    RetractBlock(b, Y(*x, static_cast<int>(k)));
  }
}

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik
