#include "sdp/internal/manifold.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace ceres_ik {
namespace sdp {
namespace internal {

void ProjectToTangent(const Block& b, const ConstFactor& Yk, Factor Vk) {
  if (b.lin.size() > 0) {
    Eigen::VectorXd alpha, beta;
    LinearNormal(b, Yk, ConstFactor(Vk.data(), Vk.rows(), Vk.cols()), &alpha,
                 &beta);
    Vk -= alpha.asDiagonal() * Yk;
    Vk -= b.lin * beta.transpose();
    return;
  }
  for (const Group& g : b.groups) ProjectGroup(g, Yk, Vk);
}

void ProjectGroup(const Group& g, const ConstFactor& Yk, Factor Vk) {
  if (g.trace) {
    Vk -= (Vk.cwiseProduct(Yk).sum() / g.scale) * Yk;
  } else if (g.size == 1) {
    const double a = Vk.row(g.start).dot(Yk.row(g.start)) / g.scale;
    Vk.row(g.start) -= a * Yk.row(g.start);
  } else {
    const auto YI = Yk.middleRows(g.start, g.size);
    auto VI = Vk.middleRows(g.start, g.size);
    if (g.size <= kSmallGroup) {
      // Stack storage: this runs 1-3 times per Hessian-vector product.
      SmallMatrix M(g.size, g.size);
      M.noalias() = VI * YI.transpose();
      SmallMatrix sym = (0.5 / g.scale) * (M + M.transpose());
      VI.noalias() -= sym * YI;
    } else {
      Eigen::MatrixXd M = VI * YI.transpose();
      const Eigen::MatrixXd sym = 0.5 * (M + M.transpose()) / g.scale;
      VI -= sym * YI;
    }
  }
}

// From the tangency conditions <P(V)_i, Y_i> = 0 and a^T P(V) = 0:
//   (I - sum_R a_i^2 Y_i^T Y_i / t_i) beta = (a^T V - sum_R c_i a_i Y_i)^T,
//   alpha_i = c_i - a_i <beta, Y_i> / t_i,  c_i = <V_i, Y_i> / t_i
// (|a| = 1). alpha_i is also the sphere row's multiplier (Weingarten term,
// eq. 5, and Lambda of eq. 6).
void LinearNormal(const Block& b, const ConstFactor& Yk, const ConstFactor& Vk,
                  Eigen::VectorXd* alpha, Eigen::VectorXd* beta) {
  const int r = b.rank;
  alpha->setZero(b.n);
  Eigen::MatrixXd M = Eigen::MatrixXd::Identity(r, r);
  Eigen::VectorXd rhs = (b.lin.transpose() * Vk).transpose();
  for (const Group& g : b.groups) {
    const int i = g.start;
    const double ai = b.lin(i);
    const double ci = Vk.row(i).dot(Yk.row(i)) / g.scale;
    (*alpha)(i) = ci;
    if (ai == 0.0) continue;
    rhs -= (ci * ai) * Yk.row(i).transpose();
    M.noalias() -= (ai * ai / g.scale) * Yk.row(i).transpose() * Yk.row(i);
  }
  *beta = M.ldlt().solve(rhs);
  if (!beta->allFinite()) beta->setZero(r);
  for (const Group& g : b.groups) {
    const int i = g.start;
    (*alpha)(i) -= b.lin(i) * Yk.row(i).dot(*beta) / g.scale;
  }
}

namespace {

// Polar factor of an identity group's rows: sqrt(t) (Y Y^T)^{-1/2} Y.
// Fixed-size for the IK's 2- and 3-row groups (rotations, hinge columns):
// the heap-allocated eigensolver was 5% of a noise-free SDP-IK hand solve.
template <int N, typename Rows>
void PolarRows(const Group& g, Rows YI) {
  using Square = Eigen::Matrix<double, N, N>;
  const Square G = YI * YI.transpose();
  const Eigen::SelfAdjointEigenSolver<Square> es(G);
  Eigen::Matrix<double, N, 1> ev = es.eigenvalues();
  const double floor = 1e-14 * std::max(1.0, ev.maxCoeff());
  for (int i = 0; i < ev.size(); ++i)
    ev(i) = 1.0 / std::sqrt(std::max(ev(i), floor));
  const Square W = std::sqrt(g.scale) * es.eigenvectors() * ev.asDiagonal() *
                   es.eigenvectors().transpose();
  const Eigen::MatrixXd Z = W * YI;
  YI = Z;
}

}  // namespace

void RetractBlock(const Block& b, Factor Yk) {
  if (b.lin.size() > 0) {
    // Alternating projections onto a^T Y = 0 and the spheres (a few
    // sweeps near the manifold; the sphere rows are exact at exit).
    for (int sweep = 0; sweep < 100; ++sweep) {
      const Eigen::RowVectorXd c = b.lin.transpose() * Yk;
      if (sweep > 0 && c.norm() <= 1e-15 * std::sqrt(double(b.n))) break;
      Yk -= b.lin * c;
      for (const Group& g : b.groups) {
        const double nrm = Yk.row(g.start).norm();
        if (nrm > 0.0) {
          Yk.row(g.start) *= std::sqrt(g.scale) / nrm;
        } else {
          Yk.row(g.start).setZero();
          Yk(g.start, 0) = std::sqrt(g.scale);
        }
      }
    }
    return;
  }
  for (const Group& g : b.groups) {
    if (g.trace) {
      const double nrm = Yk.norm();
      if (nrm > 0.0) Yk *= std::sqrt(g.scale) / nrm;
    } else if (g.size == 1) {
      const double nrm = Yk.row(g.start).norm();
      if (nrm > 0.0) {
        Yk.row(g.start) *= std::sqrt(g.scale) / nrm;
      } else {
        Yk.row(g.start).setZero();
        Yk(g.start, 0) = std::sqrt(g.scale);
      }
    } else if (g.size == 2) {
      PolarRows<2>(g, Yk.middleRows(g.start, 2));
    } else if (g.size == 3) {
      PolarRows<3>(g, Yk.middleRows(g.start, 3));
    } else {
      PolarRows<Eigen::Dynamic>(g, Yk.middleRows(g.start, g.size));
    }
  }
}

void NormalMultipliers(const Block& b, const ConstFactor& Yk,
                       const ConstFactor& Gk, std::vector<Eigen::MatrixXd>* m) {
  m->clear();
  if (b.lin.size() > 0) {
    // Sphere rows with a^T Y = 0: the joint normal coefficients.
    Eigen::VectorXd alpha, beta;
    LinearNormal(b, Yk, Gk, &alpha, &beta);
    for (const Group& g : b.groups)
      m->push_back(Eigen::MatrixXd::Constant(1, 1, alpha(g.start)));
    return;
  }
  for (const Group& g : b.groups) {
    if (g.trace) {
      m->push_back(
          Eigen::MatrixXd::Constant(1, 1, Gk.cwiseProduct(Yk).sum() / g.scale));
    } else {
      const Eigen::MatrixXd M = Gk.middleRows(g.start, g.size) *
                                Yk.middleRows(g.start, g.size).transpose();
      m->push_back(0.5 * (M + M.transpose()) / g.scale);
    }
  }
}

void ApplyWeingartenBlock(const Block& b, const std::vector<Eigen::MatrixXd>& m,
                          const ConstFactor& Uk, Factor Ok) {
  for (size_t gi = 0; gi < b.groups.size(); ++gi) {
    const Group& gr = b.groups[gi];
    if (gr.trace) {
      Ok -= m[gi](0, 0) * Uk;
    } else if (gr.size == 1) {
      Ok.row(gr.start) -= m[gi](0, 0) * Uk.row(gr.start);
    } else {
      Ok.middleRows(gr.start, gr.size).noalias() -=
          m[gi] * Uk.middleRows(gr.start, gr.size);
    }
  }
}

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik
