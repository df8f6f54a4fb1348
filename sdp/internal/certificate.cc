#include "sdp/internal/certificate.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "sdp/internal/manifold.h"

namespace ceres_ik {
namespace sdp {
namespace internal {

double Certificate::MinEigenvalue() const {
  double l = std::numeric_limits<double>::infinity();
  for (double v : lambda_min) l = std::min(l, v);
  return l;
}

std::vector<std::vector<Eigen::MatrixXd>> GroupMultipliers(
    const Model& model, const Eigen::VectorXd& x, const Eigen::VectorXd& y) {
  Eigen::VectorXd h = Eigen::VectorXd::Zero(model.num_vars());
  model.Backward(x, y, &h);
  h *= 0.5;
  std::vector<std::vector<Eigen::MatrixXd>> out(model.num_blocks());
  for (int k = 0; k < model.num_blocks(); ++k) {
    const Block& b = model.block(k);
    NormalMultipliers(b, model.Y(x, k),
                      ConstFactor(h.data() + b.offset, b.n, b.rank), &out[k]);
  }
  return out;
}

Eigen::SparseMatrix<double> SlackMatrix(
    const Model& model, int k, const Eigen::VectorXd& y,
    const std::vector<Eigen::MatrixXd>& lambdas) {
  const Block& b = model.blocks()[k];
  std::vector<Eigen::Triplet<double>> trip;
  const int np = static_cast<int>(b.prow.size());
  trip.reserve(2 * np + b.n);
  for (int p = 0; p < np; ++p) {
    double coef = b.pc[p];
    for (int q = b.pstart[p]; q < b.pstart[p + 1]; ++q)
      coef -= y(b.cidx[q]) * b.cval[q];
    trip.emplace_back(b.prow[p], b.pcol[p], coef);
    if (b.prow[p] != b.pcol[p]) trip.emplace_back(b.pcol[p], b.prow[p], coef);
  }
  for (size_t gi = 0; gi < b.groups.size(); ++gi) {
    const Group& g = b.groups[gi];
    if (g.trace) {
      for (int u = 0; u < b.n; ++u) trip.emplace_back(u, u, -lambdas[gi](0, 0));
      continue;
    }
    for (int u = 0; u < g.size; ++u)
      for (int v = 0; v < g.size; ++v)
        trip.emplace_back(g.start + u, g.start + v, -lambdas[gi](u, v));
  }
  Eigen::SparseMatrix<double> S(b.n, b.n);
  S.setFromTriplets(trip.begin(), trip.end());
  return S;
}

Certificate ComputeCertificate(const Model& model, const Eigen::VectorXd& x,
                               const Eigen::VectorXd& y,
                               const MinEigenOptions& eig_options,
                               bool zero_group_multipliers) {
  Certificate cert;
  const int K = static_cast<int>(model.blocks().size());
  auto lambdas = GroupMultipliers(model, x, y);
  if (zero_group_multipliers) {
    for (auto& per_block : lambdas)
      for (Eigen::MatrixXd& L : per_block) L.setZero();
  }
  cert.group_multipliers.clear();
  cert.dual_value = model.b().dot(y);
  double trace_rhs = 0.0;  // b^T d for the trace direction d
  std::vector<Eigen::VectorXd> dvec(K);
  for (int k = 0; k < K; ++k)
    dvec[k] = Eigen::VectorXd::Zero(model.blocks()[k].n);
  for (int k = 0; k < K; ++k) {
    const Block& b = model.blocks()[k];
    for (size_t gi = 0; gi < b.groups.size(); ++gi) {
      const Group& g = b.groups[gi];
      if (g.trace) {
        cert.dual_value += g.scale * lambdas[k][gi](0, 0);
        trace_rhs += g.scale;
        dvec[k].array() += 1.0;
        continue;
      }
      cert.dual_value += g.scale * lambdas[k][gi].trace();
      trace_rhs += g.scale * g.size;
      dvec[k].segment(g.start, g.size).array() += 1.0;
    }
  }
  for (size_t t = 0; t < model.trace_constraints().size(); ++t) {
    const int j = model.trace_constraints()[t];
    trace_rhs += model.trace_weights()[t] * model.b()(j);
  }
  for (int k = 0; k < K; ++k) {
    const Block& b = model.blocks()[k];
    for (int p = 0; p < static_cast<int>(b.prow.size()); ++p) {
      if (b.prow[p] != b.pcol[p]) continue;
      for (int q = b.pstart[p]; q < b.pstart[p + 1]; ++q) {
        for (size_t t = 0; t < model.trace_constraints().size(); ++t) {
          if (model.trace_constraints()[t] == b.cidx[q]) {
            dvec[k](b.prow[p]) += model.trace_weights()[t] * b.cval[q];
          }
        }
      }
    }
  }
  cert.lambda_min.resize(K);
  cert.vectors.resize(K);
  double t_needed = 0.0;
  bool bounded = true;
  for (int k = 0; k < K; ++k) {
    const Block& b = model.blocks()[k];
    const Eigen::SparseMatrix<double> S = SlackMatrix(model, k, y, lambdas[k]);
    if (b.diagonal) {
      Eigen::VectorXd diag = S.diagonal();
      int imin = 0;
      cert.lambda_min[k] = diag.minCoeff(&imin);
      cert.vectors[k] = Eigen::VectorXd::Unit(b.n, imin);
    } else {
      MinEigenResult r = MinEigenpair(S, eig_options);
      cert.lambda_min[k] = r.value;
      cert.vectors[k] = r.vector;
    }
    if (cert.lambda_min[k] < 0.0) {
      const double mu = dvec[k].minCoeff();
      if (mu > 0.0) {
        t_needed = std::max(t_needed, -cert.lambda_min[k] / mu);
      } else {
        bounded = false;
      }
    }
  }
  cert.trace_bound = trace_rhs;
  cert.dual_bound = bounded ? cert.dual_value - t_needed * trace_rhs
                            : -std::numeric_limits<double>::infinity();
  // Per-block correction (eq. 8a): <S, X> >= sum_k min(0, lambda_k) T_k.
  {
    double corr = 0.0, tsum = 0.0;
    for (int k = 0; k < K && std::isfinite(corr); ++k) {
      if (cert.lambda_min[k] >= 0.0) continue;
      const double T = model.TraceBound(k);
      corr += cert.lambda_min[k] * T;
      tsum += T;
    }
    if (std::isfinite(corr) && cert.dual_value + corr > cert.dual_bound) {
      cert.dual_bound = cert.dual_value + corr;
      cert.trace_bound = tsum;
    }
  }
  if (!bounded) {
    // y' = (y - t d) / (1 + t alpha) is dual feasible when
    // lambda_min(S_k) + t mu_k >= 0 for all k (eq. 9, 9c).
    for (const LeastSquaresDirection& dir : model.least_squares_directions()) {
      double t_lo = 0.0, t_hi = std::numeric_limits<double>::infinity();
      bool ok = true;
      for (int k = 0; k < K; ++k) {
        const double l = cert.lambda_min[k], mu = dir.mu[k];
        if (mu > 0.0) {
          t_lo = std::max(t_lo, -l / mu);
        } else if (mu < 0.0) {
          t_hi = std::min(t_hi, l / -mu);
        } else if (l < 0.0) {
          ok = false;
        }
      }
      const double scale = 1.0 + t_lo * dir.alpha;
      if (!ok || t_lo > t_hi || !(scale > 0.0)) continue;
      const double bound = (cert.dual_value - t_lo * dir.rhs) / scale;
      if (!std::isfinite(cert.dual_bound) || bound > cert.dual_bound) {
        cert.dual_bound = bound;
        cert.trace_bound = dir.rhs;
      }
    }
  }
  return cert;
}

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik
