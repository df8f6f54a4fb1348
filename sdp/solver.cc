#include "sdp/solver.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <deque>
#include <iomanip>
#include <limits>
#include <map>
#include <random>
#include <sstream>
#include <utility>

#include "sdp/eigensolver.h"
#include "sdp/internal/logging.h"

namespace ceres_ik {
namespace sdp {

const char* TerminationTypeToString(TerminationType type) {
  switch (type) {
    case TerminationType::kConvergence:
      return "CONVERGENCE";
    case TerminationType::kNoConvergence:
      return "NO_CONVERGENCE";
    case TerminationType::kNumericalFailure:
      return "NUMERICAL_FAILURE";
    case TerminationType::kInvalidProblem:
      return "INVALID_PROBLEM";
  }
  return "UNKNOWN";
}

const char* InnerSolverTypeToString(InnerSolverType type) {
  switch (type) {
    case InnerSolverType::kAutomatic:
      return "AUTOMATIC";
    case InnerSolverType::kTrustRegion:
      return "TRUST_REGION";
    case InnerSolverType::kLbfgs:
      return "LBFGS";
  }
  return "UNKNOWN";
}

bool StringToTerminationType(const std::string& s, TerminationType* type) {
  for (TerminationType t :
       {TerminationType::kConvergence, TerminationType::kNoConvergence,
        TerminationType::kNumericalFailure, TerminationType::kInvalidProblem}) {
    if (s == TerminationTypeToString(t)) {
      *type = t;
      return true;
    }
  }
  return false;
}

bool Solver::Options::IsValid(std::string* error) const {
  CHECK(error != nullptr);
  auto fail = [error](const std::string& what) {
    *error = "Solver::Options: " + what;
    return false;
  };
  if (!(feasibility_tolerance > 0.0))
    return fail("feasibility_tolerance must be > 0");
  if (!(gap_tolerance > 0.0)) return fail("gap_tolerance must be > 0");
  if (!(certificate_tolerance > 0.0))
    return fail("certificate_tolerance must be > 0");
  if (!(gradient_tolerance > 0.0))
    return fail("gradient_tolerance must be > 0");
  if (max_inner_iterations < 1)
    return fail("max_inner_iterations must be >= 1");
  if (lbfgs_memory < 1 || lbfgs_memory > 100)
    return fail("lbfgs_memory must be in [1, 100]");
  if (max_outer_iterations < 1)
    return fail("max_outer_iterations must be >= 1");
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (!(max_time_seconds > 0.0)) return fail("max_time_seconds must be > 0");
  if (initial_rank < 0)
    return fail("initial_rank must be >= 0 (0 = automatic)");
  if (rank_increment < 1) return fail("rank_increment must be >= 1");
  if (max_rank < 0) return fail("max_rank must be >= 0 (0 = block size)");
  if (max_rank > 0 && initial_rank > max_rank)
    return fail("initial_rank must be <= max_rank");
  if (initial_penalty < 0.0)
    return fail("initial_penalty must be >= 0 (0 = automatic)");
  if (!(penalty_growth > 1.0)) return fail("penalty_growth must be > 1");
  if (!(max_penalty > 0.0)) return fail("max_penalty must be > 0");
  if (!(boundary_multiplier >= 0.0) || !std::isfinite(boundary_multiplier))
    return fail("boundary_multiplier must be finite and >= 0");
  if (!(kkt_newton_infeasibility >= 0.0))
    return fail("kkt_newton_infeasibility must be >= 0");
  if (max_kkt_iterations < 1) return fail("max_kkt_iterations must be >= 1");
  if (dense_eigen_max_size < 0)
    return fail("dense_eigen_max_size must be >= 0");
  if (verbosity < 0) return fail("verbosity must be >= 0");
  return true;
}

Eigen::MatrixXd Solution::DenseBlock(const Problem& problem, int k) const {
  CHECK_GE(k, 0);
  CHECK_LT(k, static_cast<int>(factors.size()));
  const Eigen::MatrixXd& Y = factors[k];
  if (problem.block_type(k) == BlockType::kDiagonal) {
    return Y.col(0).array().square().matrix().asDiagonal();
  }
  return Y * Y.transpose();
}

namespace {

using RowMatrix =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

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
};

// Row groups up to this size use stack-allocated scratch matrices.
constexpr int kSmallGroup = 8;
using SmallMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0,
                                  kSmallGroup, kSmallGroup>;

// Only for moderate sizes: a dense m x m Gram system and dense blocks.
constexpr int kMaxLeastSquaresConstraints = 1000;
constexpr int kMaxLeastSquaresBlock = 400;

class Model {
 public:
  bool Build(const Problem& problem, bool boundary, std::string* error);

  int num_alm() const { return static_cast<int>(b_.size()); }
  int num_vars() const { return num_vars_; }
  void Layout() {
    num_vars_ = 0;
    for (Block& blk : blocks_) {
      blk.offset = num_vars_;
      num_vars_ += blk.n * blk.rank;
    }
  }
  Eigen::Map<RowMatrix> Y(Eigen::VectorXd& x, int k) const {
    const Block& b = blocks_[k];
    return Eigen::Map<RowMatrix>(x.data() + b.offset, b.n, b.rank);
  }
  Eigen::Map<const RowMatrix> Y(const Eigen::VectorXd& x, int k) const {
    const Block& b = blocks_[k];
    return Eigen::Map<const RowMatrix>(x.data() + b.offset, b.n, b.rank);
  }

  // Objective <C, X> and A(X) (scaled).
  void Forward(const Eigen::VectorXd& x, double* obj,
               Eigen::VectorXd* ax) const {
    *obj = 0.0;
    ax->setZero(num_alm());
    for (size_t k = 0; k < blocks_.size(); ++k) {
      const Block& b = blocks_[k];
      const auto Yk = Y(x, static_cast<int>(k));
      const int np = static_cast<int>(b.prow.size());
      for (int p = 0; p < np; ++p) {
        const int r = b.prow[p], c = b.pcol[p];
        double d = Yk.row(r).dot(Yk.row(c));
        if (r != c) d *= 2.0;
        *obj += b.pc[p] * d;
        for (int q = b.pstart[p]; q < b.pstart[p + 1]; ++q) {
          (*ax)(b.cidx[q]) += b.cval[q] * d;
        }
      }
    }
  }

  // grad += 2 (C - sum lambda_i A_i) Y.
  void Backward(const Eigen::VectorXd& x, const Eigen::VectorXd& lambda,
                Eigen::VectorXd* grad) const {
    for (size_t k = 0; k < blocks_.size(); ++k) {
      const Block& b = blocks_[k];
      const auto Yk = Y(x, static_cast<int>(k));
      Eigen::Map<RowMatrix> Gk(grad->data() + b.offset, b.n, b.rank);
      const int np = static_cast<int>(b.prow.size());
      for (int p = 0; p < np; ++p) {
        double coef = b.pc[p];
        for (int q = b.pstart[p]; q < b.pstart[p + 1]; ++q) {
          coef -= lambda(b.cidx[q]) * b.cval[q];
        }
        if (coef == 0.0) continue;
        const int r = b.prow[p], c = b.pcol[p];
        Gk.row(r) += (2.0 * coef) * Yk.row(c);
        if (r != c) Gk.row(c) += (2.0 * coef) * Yk.row(r);
      }
    }
  }

  // coef_p = C_p - sum_i lambda_i (A_i)_p per block position.
  void Coefficients(const Eigen::VectorXd& lambda,
                    std::vector<std::vector<double>>* coef) const {
    coef->resize(blocks_.size());
    for (size_t k = 0; k < blocks_.size(); ++k) {
      const Block& b = blocks_[k];
      const int np = static_cast<int>(b.prow.size());
      (*coef)[k].resize(np);
      for (int p = 0; p < np; ++p) {
        double c = b.pc[p];
        for (int q = b.pstart[p]; q < b.pstart[p + 1]; ++q) {
          c -= lambda(b.cidx[q]) * b.cval[q];
        }
        (*coef)[k][p] = c;
      }
    }
  }

  // out += 2 S Z with S given by its position coefficients.
  void ApplyCoefficients(const std::vector<std::vector<double>>& coef,
                         const Eigen::VectorXd& z, Eigen::VectorXd* out) const {
    for (size_t k = 0; k < blocks_.size(); ++k) {
      const Block& b = blocks_[k];
      const auto Zk = Y(z, static_cast<int>(k));
      Eigen::Map<RowMatrix> Ok(out->data() + b.offset, b.n, b.rank);
      const int np = static_cast<int>(b.prow.size());
      for (int p = 0; p < np; ++p) {
        const double c = 2.0 * coef[k][p];
        if (c == 0.0) continue;
        const int r = b.prow[p], cc = b.pcol[p];
        Ok.row(r) += c * Zk.row(cc);
        if (r != cc) Ok.row(cc) += c * Zk.row(r);
      }
    }
  }

  // delta = A(Y U^T + U Y^T), the derivative of A(X) along U.
  void LinearizedA(const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                   Eigen::VectorXd* delta) const {
    delta->setZero(num_alm());
    if (num_alm() == 0) return;
    for (size_t k = 0; k < blocks_.size(); ++k) {
      const Block& b = blocks_[k];
      if (b.cidx.empty()) continue;
      const auto Yk = Y(x, static_cast<int>(k));
      const auto Uk = Y(u, static_cast<int>(k));
      const int np = static_cast<int>(b.prow.size());
      for (int p = 0; p < np; ++p) {
        if (b.pstart[p] == b.pstart[p + 1]) continue;
        const int r = b.prow[p], c = b.pcol[p];
        const double d =
            r == c
                ? 2.0 * Yk.row(r).dot(Uk.row(r))
                : 2.0 * (Yk.row(r).dot(Uk.row(c)) + Uk.row(r).dot(Yk.row(c)));
        for (int q = b.pstart[p]; q < b.pstart[p + 1]; ++q) {
          (*delta)(b.cidx[q]) += b.cval[q] * d;
        }
      }
    }
  }

  // out += 2 sum_i w_i A_i Y.
  void ApplyConstraints(const Eigen::VectorXd& x, const Eigen::VectorXd& w,
                        Eigen::VectorXd* out) const {
    if (num_alm() == 0) return;
    for (size_t k = 0; k < blocks_.size(); ++k) {
      const Block& b = blocks_[k];
      if (b.cidx.empty()) continue;
      const auto Yk = Y(x, static_cast<int>(k));
      Eigen::Map<RowMatrix> Ok(out->data() + b.offset, b.n, b.rank);
      const int np = static_cast<int>(b.prow.size());
      for (int p = 0; p < np; ++p) {
        double c = 0.0;
        for (int q = b.pstart[p]; q < b.pstart[p + 1]; ++q) {
          c += w(b.cidx[q]) * b.cval[q];
        }
        if (c == 0.0) continue;
        c *= 2.0;
        const int r = b.prow[p], cc = b.pcol[p];
        Ok.row(r) += c * Yk.row(cc);
        if (r != cc) Ok.row(cc) += c * Yk.row(r);
      }
    }
  }

  // Weingarten term: out -= M_g U_I with M_g = sym(G_I Y_I^T) / t from the
  // Euclidean gradient G (the curvature part of the Riemannian Hessian).
  void Weingarten(const Eigen::VectorXd& x, const Eigen::VectorXd& g,
                  std::vector<std::vector<Eigen::MatrixXd>>* m) const {
    m->assign(blocks_.size(), {});
    for (size_t k = 0; k < blocks_.size(); ++k) {
      const Block& b = blocks_[k];
      const auto Yk = Y(x, static_cast<int>(k));
      const auto Gk = Y(g, static_cast<int>(k));
      if (b.lin.size() > 0) {
        Eigen::VectorXd alpha, beta;
        LinearNormal(b, Yk, Gk, &alpha, &beta);
        for (const Group& gr : b.groups)
          (*m)[k].push_back(Eigen::MatrixXd::Constant(1, 1, alpha(gr.start)));
        continue;
      }
      for (const Group& gr : b.groups) {
        if (gr.trace) {
          (*m)[k].push_back(Eigen::MatrixXd::Constant(
              1, 1, Gk.cwiseProduct(Yk).sum() / gr.scale));
        } else {
          const Eigen::MatrixXd M =
              Gk.middleRows(gr.start, gr.size) *
              Yk.middleRows(gr.start, gr.size).transpose();
          (*m)[k].push_back(0.5 * (M + M.transpose()) / gr.scale);
        }
      }
    }
  }
  void ApplyWeingarten(const std::vector<std::vector<Eigen::MatrixXd>>& m,
                       const Eigen::VectorXd& u, Eigen::VectorXd* out) const {
    for (size_t k = 0; k < blocks_.size(); ++k) {
      const Block& b = blocks_[k];
      if (b.groups.empty()) continue;
      const auto Uk = Y(u, static_cast<int>(k));
      Eigen::Map<RowMatrix> Ok(out->data() + b.offset, b.n, b.rank);
      for (size_t gi = 0; gi < b.groups.size(); ++gi) {
        const Group& gr = b.groups[gi];
        if (gr.trace) {
          Ok -= m[k][gi](0, 0) * Uk;
        } else if (gr.size == 1) {
          Ok.row(gr.start) -= m[k][gi](0, 0) * Uk.row(gr.start);
        } else {
          Ok.middleRows(gr.start, gr.size).noalias() -=
              m[k][gi] * Uk.middleRows(gr.start, gr.size);
        }
      }
    }
  }

  // Augmented Lagrangian (eq. 4); grad is Euclidean. Returns f.
  double Evaluate(const Eigen::VectorXd& x, const Eigen::VectorXd& y,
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

  // Projection onto the tangent space of the manifold at x.
  void Project(const Eigen::VectorXd& x, Eigen::VectorXd* v) const {
    for (size_t k = 0; k < blocks_.size(); ++k) {
      const Block& b = blocks_[k];
      if (b.groups.empty() && b.lin.size() == 0) continue;
      const auto Yk = Y(x, static_cast<int>(k));
      Eigen::Map<RowMatrix> Vk(v->data() + b.offset, b.n, b.rank);
      if (b.lin.size() > 0) {
        Eigen::VectorXd alpha, beta;
        LinearNormal(b, Yk, Vk, &alpha, &beta);
        Vk -= alpha.asDiagonal() * Yk;
        Vk -= b.lin * beta.transpose();
        continue;
      }
      for (const Group& g : b.groups) {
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
    }
  }

  // Normal-space coefficients of V at Y for a block with b.lin = a and
  // single-row sphere groups (rows i in R, ||Y_i||^2 = t_i): V = P(V) +
  // diag(alpha) Y + a beta^T with alpha_i = 0 off R. From the tangency
  // conditions <P(V)_i, Y_i> = 0 and a^T P(V) = 0:
  //   (I - sum_R a_i^2 Y_i^T Y_i / t_i) beta = (a^T V - sum_R c_i a_i Y_i)^T,
  //   alpha_i = c_i - a_i <beta, Y_i> / t_i,  c_i = <V_i, Y_i> / t_i
  // (|a| = 1).
  // An r x r system per call. alpha_i is also the sphere row's multiplier
  // (Weingarten term, eq. 5, and Lambda of eq. 6).
  template <typename YMat, typename VMat>
  void LinearNormal(const Block& b, const YMat& Yk, const VMat& Vk,
                    Eigen::VectorXd* alpha, Eigen::VectorXd* beta) const {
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

  // Maps a point of the ambient space back onto the manifold.
  void Retract(Eigen::VectorXd* x) const {
    for (size_t k = 0; k < blocks_.size(); ++k) {
      const Block& b = blocks_[k];
      if (b.lin.size() > 0) {
        // Alternating projections onto a^T Y = 0 and the spheres (a few
        // sweeps near the manifold; the sphere rows are exact at exit).
        auto Yk = Y(*x, static_cast<int>(k));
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
        continue;
      }
      if (b.groups.empty()) continue;
      auto Yk = Y(*x, static_cast<int>(k));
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
        } else {
          auto YI = Yk.middleRows(g.start, g.size);
          // Polar factor: sqrt(t) (Y Y^T)^{-1/2} Y.
          const Eigen::MatrixXd G = YI * YI.transpose();
          Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(G);
          Eigen::VectorXd ev = es.eigenvalues();
          const double floor = 1e-14 * std::max(1.0, ev.maxCoeff());
          for (int i = 0; i < ev.size(); ++i)
            ev(i) = 1.0 / std::sqrt(std::max(ev(i), floor));
          const Eigen::MatrixXd W = es.eigenvectors() * ev.asDiagonal() *
                                    es.eigenvectors().transpose();
          const Eigen::MatrixXd Z = std::sqrt(g.scale) * W * YI;
          YI = Z;
        }
      }
    }
  }

  std::vector<Block> blocks_;
  Eigen::VectorXd b_;              // scaled rhs of the ALM constraints
  std::vector<int> alm_user_;      // ALM constraint -> user constraint
  std::vector<double> alm_scale_;  // row scale a_i (A_s = A / a_i)
  std::vector<int> user_group_block_,
      user_group_index_;  // user constraint -> group (block, idx) or -1
  double c_scale_ = 1.0;
  double sense_ = 1.0;   // +1 minimise, -1 maximise (C_int = sense * C)
  double c_max_ = 0.0;   // max |C_int| entry (unscaled)
  double b_norm_ = 0.0;  // ||b|| over all constraints (user), for infeasibility
  // Trace-bound direction (eq. 8): ALM constraints with all-positive
  // diagonal entries and their weights.
  std::vector<int> trace_cons_;
  std::vector<double> trace_weight_;
  std::vector<int> block_m_;  // constraints touching each block
  // Fallback directions (eq. 9): (d, alpha) minimising
  // ||sum_i d_i A_i + alpha C - I||_F (alpha = 0 for the first, free for the
  // second, eq. 9c), with mu_k = lambda_min(D_k) per block and b^T d.
  struct LsDirection {
    Eigen::VectorXd d;
    double alpha = 0.0;
    std::vector<double> mu;
    double rhs = 0.0;
  };
  std::vector<LsDirection> ls_dirs_;
  void BuildLeastSquaresDirection(bool with_objective);
  void DetectIdentityRuns(const Problem& problem);
  bool IsBoundaryConstraint(
      const std::map<std::tuple<int, int, int>, double>& merged,
      double rhs) const;
  // Per ALM constraint: a boundary constraint (IsBoundaryConstraint, or
  // semidefinite_: rhs 0 and A semidefinite, SemidefiniteSign).
  std::vector<char> boundary_;
  std::vector<char> semidefinite_;
  void ScaleLpColumns(Block* blk);
  void SetLinearConstraint(
      const std::map<std::tuple<int, int, int>, double>& merged);
  int num_boundary_ = 0;
  // Upper bound on trace(X_k) per block (+inf: none): the caller's
  // Problem::SetTraceBound, the trace fixed by row groups covering the whole
  // block, or (lazily, TraceBound()) one implied by the constraints.
  std::vector<double> trace_bound_;
  mutable std::vector<char> trace_bound_inferred_;
  double TraceBound(int k) const;
  double InferTraceBound(int k) const;
  int num_vars_ = 0;
  int num_groups_ = 0;
  int num_manifold_constraints_ = 0;
};

// Identity sub-blocks written out as single-entry constraints (an SDPA
// file of a problem with identity sub-blocks, docs/sdp_solver.md Sec. 1):
// a maximal run of consecutive rows s..s+p-1 of a PSD block, each with a
// constraint a X_ii = b (the same t = b / a > 0) and, for every pair, a
// constraint v X_ij = 0, is the group X_I = t I_p (a scaled Stiefel
// manifold). Runs of one row are left to the sphere detection below.
// A constraint <A, X> = b with A supported on one off-diagonal block
// X_PQ between two identity groups of the same scale t is a boundary
// constraint when b equals the largest value <A, X> can take on the
// manifold, 2 t ||M||_* (M the P x Q part of A; ||Y_P Y_Q^T||_2 <= t). Then
// h = <A, X> - b <= 0 holds for every factor, h = 0 means Y_P^T u = Y_Q^T v
// (linear in Y, e.g. a hinge axis), and grad h = 0 on the feasible set: the
// quadratic penalty alone restores feasibility only like |h|^(3/2), while
// the multiplier term -y h with y > 0 is a quadratic well around it. Any
// y >= max(0, y*) is optimal for such a constraint (adding delta > 0 to y
// adds delta * w w^T >= 0 to S after the group multipliers absorb the
// diagonal part), so the solver may start its multiplier high.
bool Model::IsBoundaryConstraint(
    const std::map<std::tuple<int, int, int>, double>& merged,
    double rhs) const {
  if (merged.empty() || !(rhs > 0.0)) return false;
  const int k = std::get<0>(merged.begin()->first);
  const Block& blk = blocks_[k];
  if (blk.diagonal) return false;
  int gp = -1, gq = -1;
  for (const auto& kv : merged) {
    const int r = std::get<1>(kv.first), c = std::get<2>(kv.first);
    if (std::get<0>(kv.first) != k || r == c) return false;
    int a = blk.row_group[r], b = blk.row_group[c];
    if (a < 0 || b < 0 || a == b) return false;
    if (gp < 0) {
      gp = a;
      gq = b;
    }
    if (!((a == gp && b == gq) || (a == gq && b == gp))) return false;
  }
  const Group& P = blk.groups[gp];
  const Group& Q = blk.groups[gq];
  if (P.trace || Q.trace || P.scale != Q.scale) return false;
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(P.size, Q.size);
  for (const auto& kv : merged) {
    const int r = std::get<1>(kv.first), c = std::get<2>(kv.first);
    if (blk.row_group[r] == gp) {
      M(r - P.start, c - Q.start) += kv.second;
    } else {
      M(c - P.start, r - Q.start) += kv.second;
    }
  }
  const double nuclear =
      Eigen::JacobiSVD<Eigen::MatrixXd>(M).singularValues().sum();
  return rhs >= 2.0 * P.scale * nuclear * (1.0 - 1e-9);
}

// +1 if A (merged triplets, all blocks) is PSD, -1 if NSD, 0 otherwise or
// when too large to check densely. A constraint <A, X> = 0 with a
// semidefinite A (gpp*: <J, X> = 0, i.e. Y^T e = 0) forces A X = 0: like a
// hinge axis its gradient vanishes on the feasible set, and any multiplier
// beyond the optimal one in the direction that adds a PSD term to S is dual
// optimal (docs/sdp_solver.md Sec. 3.1).
int SemidefiniteSign(
    const std::map<std::tuple<int, int, int>, double>& merged) {
  if (merged.empty()) return 0;
  // Rows touched per block, and the sign of the diagonal.
  std::map<int, std::map<int, int>> rows;  // block -> row -> local index
  std::map<std::pair<int, int>, double> diag;
  int sign = 0;
  for (const auto& kv : merged) {
    const int k = std::get<0>(kv.first), r = std::get<1>(kv.first),
              c = std::get<2>(kv.first);
    if (r == c && kv.second != 0.0) {
      const int s = kv.second > 0.0 ? 1 : -1;
      if (sign != 0 && s != sign) return 0;
      sign = s;
      diag[{k, r}] = kv.second;
    }
    rows[k].emplace(r, 0);
    rows[k].emplace(c, 0);
  }
  if (sign == 0) return 0;
  for (const auto& kv : merged) {
    const int k = std::get<0>(kv.first), r = std::get<1>(kv.first),
              c = std::get<2>(kv.first);
    // An off-diagonal entry next to a zero diagonal: indefinite.
    if (r != c && kv.second != 0.0 &&
        (!diag.count({k, r}) || !diag.count({k, c})))
      return 0;
  }
  for (auto& kr : rows) {
    const int nk = static_cast<int>(kr.second.size());
    if (nk > kMaxLeastSquaresBlock) return 0;
    int idx = 0;
    for (auto& rv : kr.second) rv.second = idx++;
    if (nk == 1) continue;
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(nk, nk);
    for (const auto& kv : merged) {
      if (std::get<0>(kv.first) != kr.first) continue;
      const int a = kr.second.at(std::get<1>(kv.first));
      const int b = kr.second.at(std::get<2>(kv.first));
      A(a, b) = A(b, a) = sign * kv.second;
    }
    const Eigen::VectorXd ev = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(
                                   A, Eigen::EigenvaluesOnly)
                                   .eigenvalues();
    if (ev(0) < -1e-12 * std::max(1.0, ev(nk - 1)) * nk) return 0;
  }
  return sign;
}

// A semidefinite <A, X> = 0 on one PSD block with rank-one A = s a a^T
// means a^T Y = 0: linear in Y, so the manifold keeps it exactly (Block::lin)
// when the block's other manifold rows are single-row spheres (gpp*:
// diag(X) = 1, <J, X> = 0). The constraint stays in the augmented
// Lagrangian for its multiplier (its residual is then ~1e-16).
void Model::SetLinearConstraint(
    const std::map<std::tuple<int, int, int>, double>& merged) {
  const int k = std::get<0>(merged.begin()->first);
  Block& blk = blocks_[k];
  if (blk.diagonal || blk.lin.size() > 0 || blk.n > kMaxLeastSquaresBlock)
    return;
  for (const Group& g : blk.groups)
    if (g.trace || g.size != 1) return;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(blk.n, blk.n);
  for (const auto& kv : merged) {
    if (std::get<0>(kv.first) != k) return;
    const int r = std::get<1>(kv.first), c = std::get<2>(kv.first);
    A(r, c) = A(c, r) = kv.second;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(A);
  const Eigen::VectorXd& ev = es.eigenvalues();
  // The eigenvalue of largest magnitude, the others ~0.
  const int top = std::fabs(ev(0)) > std::fabs(ev(blk.n - 1)) ? 0 : blk.n - 1;
  const double big = std::fabs(ev(top));
  if (!(big > 0.0)) return;
  for (int i = 0; i < blk.n; ++i)
    if (i != top && std::fabs(ev(i)) > 1e-12 * big * blk.n) return;
  blk.lin = es.eigenvectors().col(top).normalized();
}

// LP variables whose constraint column is far from unit norm after the row
// scaling (arch0: a slack with coefficient 1 in a row whose PSD entries
// reach 4900, i.e. 2e-4 scaled) are rescaled, x_j = s_j x'_j with s_j =
// 1 / ||column j||, so that the squared-slack factor v'_j = sqrt(x'_j) is
// O(1) like the PSD factors. Columns with norms in [0.1, 10] are left alone.
void Model::ScaleLpColumns(Block* blk) {
  if (!blk->diagonal) return;
  const int np = static_cast<int>(blk->prow.size());
  std::vector<double> s(blk->n, 1.0);
  bool any = false;
  for (int p = 0; p < np; ++p) {
    double n2 = 0.0;
    for (int q = blk->pstart[p]; q < blk->pstart[p + 1]; ++q)
      n2 += blk->cval[q] * blk->cval[q];
    if (!(n2 > 0.0)) continue;
    const double nrm = std::sqrt(n2);
    if (nrm >= 0.1 && nrm <= 10.0) continue;
    const double sj = 1.0 / nrm;
    s[blk->prow[p]] = sj;
    blk->pc[p] *= sj;
    for (int q = blk->pstart[p]; q < blk->pstart[p + 1]; ++q)
      blk->cval[q] *= sj;
    any = true;
  }
  if (any) blk->var_scale = s;
}

void Model::DetectIdentityRuns(const Problem& problem) {
  const int m = problem.num_constraints();
  std::map<std::tuple<int, int, int>, int> zero;  // (block, i, j) -> constraint
  std::map<std::pair<int, int>, int> diag;        // (block, i) -> constraint
  for (int i = 0; i < m; ++i) {
    const auto& e = problem.constraint_entries(i);
    if (e.size() != 1 || e[0].value == 0.0) continue;
    const Triplet& t = e[0];
    if (blocks_[t.block].diagonal) continue;
    if (t.row == t.col) {
      if (problem.rhs(i) / t.value > 0.0)
        diag.emplace(std::make_pair(t.block, t.row), i);
    } else if (problem.rhs(i) == 0.0) {
      zero.emplace(std::make_tuple(t.block, t.row, t.col), i);
    }
  }
  if (zero.empty()) return;
  auto scale_of = [&](int c) {
    const Triplet& t = problem.constraint_entries(c)[0];
    return problem.rhs(c) / t.value;
  };
  for (size_t k = 0; k < blocks_.size(); ++k) {
    Block& blk = blocks_[k];
    const int kk = static_cast<int>(k);
    int s = 0;
    while (s < blk.n) {
      const auto ds = diag.find({kk, s});
      if (blk.row_group[s] != -1 || ds == diag.end()) {
        ++s;
        continue;
      }
      const double t = scale_of(ds->second);
      int end = s + 1;
      while (end < blk.n && blk.row_group[end] == -1) {
        const auto de = diag.find({kk, end});
        if (de == diag.end() || scale_of(de->second) != t) break;
        bool all = true;
        for (int i = s; i < end && all; ++i)
          all = zero.count(std::make_tuple(kk, i, end)) > 0;
        if (!all) break;
        ++end;
      }
      if (end - s < 2) {
        ++s;
        continue;
      }
      Group g;
      g.start = s;
      g.size = end - s;
      g.scale = t;
      const int gi = static_cast<int>(blk.groups.size());
      for (int i = s; i < end; ++i) {
        blk.row_group[i] = gi;
        for (int j = i; j < end; ++j) {
          const int c = i == j ? diag.at({kk, i}) : zero.at({kk, i, j});
          Group::Entry en;
          en.constraint = c;
          en.u = i - s;
          en.v = j - s;
          en.coefficient = problem.constraint_entries(c)[0].value;
          g.entries.push_back(en);
          user_group_block_[c] = kk;
          user_group_index_[c] = gi;
        }
      }
      blk.groups.push_back(g);
      num_manifold_constraints_ += g.size * (g.size + 1) / 2;
      s = end;
    }
  }
}

bool Model::Build(const Problem& problem, bool boundary, std::string* error) {
  if (!problem.Validate(error)) return false;
  sense_ = problem.sense() == Sense::kMinimize ? 1.0 : -1.0;
  const int K = problem.num_blocks();
  const int m = problem.num_constraints();
  blocks_.assign(K, Block());
  for (int k = 0; k < K; ++k) {
    blocks_[k].n = problem.block_size(k);
    blocks_[k].diagonal = problem.block_type(k) == BlockType::kDiagonal;
    blocks_[k].row_group.assign(blocks_[k].n, -1);
  }
  // Identity sub-blocks given by the user.
  const auto& subs = problem.identity_subblocks();
  for (size_t s = 0; s < subs.size(); ++s) {
    Group g;
    g.start = subs[s].start;
    g.size = subs[s].size;
    g.scale = subs[s].scale;
    g.subblock = static_cast<int>(s);
    Block& blk = blocks_[subs[s].block];
    for (int r = g.start; r < g.start + g.size; ++r) {
      blk.row_group[r] = static_cast<int>(blk.groups.size());
    }
    blk.groups.push_back(g);
    num_manifold_constraints_ += g.size * (g.size + 1) / 2;
  }
  user_group_block_.assign(m, -1);
  user_group_index_.assign(m, -1);
  DetectIdentityRuns(problem);
  // Fixed diagonal entries a * X_jj = b (b / a > 0) become sphere rows.
  for (int i = 0; i < m; ++i) {
    const auto& e = problem.constraint_entries(i);
    if (e.size() != 1 || e[0].row != e[0].col || e[0].value == 0.0) continue;
    const double t = problem.rhs(i) / e[0].value;
    if (!(t > 0.0)) continue;
    Block& blk = blocks_[e[0].block];
    if (blk.row_group[e[0].row] != -1) continue;
    Group g;
    g.start = e[0].row;
    g.size = 1;
    g.scale = t;
    g.user_constraint = i;
    g.coefficient = e[0].value;
    blk.row_group[g.start] = static_cast<int>(blk.groups.size());
    user_group_block_[i] = e[0].block;
    user_group_index_[i] = static_cast<int>(blk.groups.size());
    blk.groups.push_back(g);
    ++num_manifold_constraints_;
  }
  // Trace constraints a * trace(X_k) = b (b / a > 0) on a PSD block
  // without other manifold rows become the Frobenius sphere.
  for (int i = 0; i < m; ++i) {
    if (user_group_block_[i] != -1) continue;
    const auto& e = problem.constraint_entries(i);
    if (e.empty()) continue;
    const int k = e[0].block;
    Block& blk = blocks_[k];
    if (blk.diagonal || !blk.groups.empty() ||
        static_cast<int>(e.size()) != blk.n || blk.n < 2) {
      continue;
    }
    std::vector<char> seen(blk.n, 0);
    bool ok = true;
    for (const Triplet& t : e) {
      if (t.block != k || t.row != t.col || t.value != e[0].value ||
          seen[t.row]) {
        ok = false;
        break;
      }
      seen[t.row] = 1;
    }
    const double t = problem.rhs(i) / e[0].value;
    if (!ok || !(t > 0.0)) continue;
    Group g;
    g.start = 0;
    g.size = blk.n;
    g.scale = t;
    g.trace = true;
    g.user_constraint = i;
    g.coefficient = e[0].value;
    for (int r = 0; r < blk.n; ++r) blk.row_group[r] = 0;
    user_group_block_[i] = k;
    user_group_index_[i] = 0;
    blk.groups.push_back(g);
    ++num_manifold_constraints_;
  }
  // ALM constraints and scaling.
  double bn2 = 0.0;
  for (int i = 0; i < m; ++i) bn2 += problem.rhs(i) * problem.rhs(i);
  for (const auto& s : subs) bn2 += s.size * s.scale * s.scale;
  b_norm_ = std::sqrt(bn2);
  std::vector<double> bvals;
  std::vector<int> user_to_alm(m, -1);
  for (int i = 0; i < m; ++i) {
    if (user_group_block_[i] != -1) continue;
    // Frobenius norm of A_i (off-diagonal triplets count twice).
    std::map<std::tuple<int, int, int>, double> merged;
    for (const Triplet& t : problem.constraint_entries(i))
      merged[{t.block, t.row, t.col}] += t.value;
    double nrm2 = 0.0;
    for (const auto& kv : merged) {
      const bool offd = std::get<1>(kv.first) != std::get<2>(kv.first);
      nrm2 += (offd ? 2.0 : 1.0) * kv.second * kv.second;
    }
    double a = nrm2 > 0.0 ? std::sqrt(nrm2) : 1.0;
    // <A, X> = 0 with A semidefinite (SemidefiniteSign): a boundary
    // constraint; stored with A NSD (a < 0 flips a PSD A) so that, as for
    // IsBoundaryConstraint, h = <A, X> <= 0 on every factor.
    const int sd_sign =
        boundary && problem.rhs(i) == 0.0 ? SemidefiniteSign(merged) : 0;
    if (sd_sign > 0) a = -a;
    semidefinite_.push_back(sd_sign != 0);
    if (sd_sign != 0) SetLinearConstraint(merged);
    user_to_alm[i] = static_cast<int>(alm_user_.size());
    alm_user_.push_back(i);
    alm_scale_.push_back(a);
    bvals.push_back(problem.rhs(i) / a);
  }
  b_ = Eigen::Map<Eigen::VectorXd>(bvals.data(), bvals.size());
  // Objective scale.
  std::map<std::tuple<int, int, int>, double> cmerged;
  for (const Triplet& t : problem.objective_entries())
    cmerged[{t.block, t.row, t.col}] += t.value;
  double c2 = 0.0;
  c_max_ = 0.0;
  for (const auto& kv : cmerged) {
    const bool offd = std::get<1>(kv.first) != std::get<2>(kv.first);
    c2 += (offd ? 2.0 : 1.0) * kv.second * kv.second;
    c_max_ = std::max(c_max_, std::fabs(kv.second));
  }
  c_scale_ = c2 > 0.0 ? std::sqrt(c2) : 1.0;
  // Positions per block.
  struct Pos {
    double c = 0.0;
    std::vector<std::pair<int, double>> cons;
  };
  std::vector<std::map<std::pair<int, int>, Pos>> pos(K);
  for (const auto& kv : cmerged) {
    pos[std::get<0>(kv.first)][{std::get<1>(kv.first), std::get<2>(kv.first)}]
        .c += sense_ * kv.second / c_scale_;
  }
  block_m_.assign(K, 0);
  for (int j = 0; j < num_alm(); ++j) {
    const int i = alm_user_[j];
    std::map<std::tuple<int, int, int>, double> merged;
    for (const Triplet& t : problem.constraint_entries(i))
      merged[{t.block, t.row, t.col}] += t.value;
    std::vector<char> touched(K, 0);
    bool diag_positive = !merged.empty();
    double vmax = 0.0;
    for (const auto& kv : merged) {
      const int k = std::get<0>(kv.first);
      const double v = kv.second / alm_scale_[j];
      pos[k][{std::get<1>(kv.first), std::get<2>(kv.first)}].cons.emplace_back(
          j, v);
      touched[k] = 1;
      if (std::get<1>(kv.first) != std::get<2>(kv.first) || !(v > 0.0))
        diag_positive = false;
      vmax = std::max(vmax, v);
    }
    for (int k = 0; k < K; ++k) block_m_[k] += touched[k];
    boundary_.push_back(
        boundary &&
        (semidefinite_[j] || IsBoundaryConstraint(merged, problem.rhs(i))));
    if (diag_positive) {
      trace_cons_.push_back(j);
      trace_weight_.push_back(1.0 / vmax);
    }
  }
  for (int k = 0; k < K; ++k) {
    Block& blk = blocks_[k];
    blk.pstart.push_back(0);
    for (const auto& kv : pos[k]) {
      blk.prow.push_back(kv.first.first);
      blk.pcol.push_back(kv.first.second);
      blk.pc.push_back(kv.second.c);
      for (const auto& cv : kv.second.cons) {
        blk.cidx.push_back(cv.first);
        blk.cval.push_back(cv.second);
      }
      blk.pstart.push_back(static_cast<int>(blk.cidx.size()));
    }
    block_m_[k] += static_cast<int>(blk.groups.size());
    num_groups_ += static_cast<int>(blk.groups.size());
    ScaleLpColumns(&blk);
  }
  for (char c : boundary_) num_boundary_ += c;
  trace_bound_.assign(K, std::numeric_limits<double>::infinity());
  trace_bound_inferred_.assign(K, 0);
  for (int k = 0; k < K; ++k) {
    const Block& blk = blocks_[k];
    double fixed = 0.0;
    int covered = 0;
    for (const Group& g : blk.groups) {
      if (g.trace) {
        fixed = g.scale;
        covered = blk.n;
        break;
      }
      fixed += g.scale * g.size;
      covered += g.size;
    }
    if (covered == blk.n) trace_bound_[k] = fixed;
    double tb = problem.trace_bound(k);
    if (!blk.var_scale.empty() && std::isfinite(tb)) {
      // trace(X') = sum_j x_j / s_j <= T / min_j s_j.
      tb /= *std::min_element(blk.var_scale.begin(), blk.var_scale.end());
    }
    trace_bound_[k] = std::min(trace_bound_[k], tb);
  }
  BuildLeastSquaresDirection(false);
  BuildLeastSquaresDirection(true);
  return true;
}

double Model::TraceBound(int k) const {
  if (std::isfinite(trace_bound_[k]) || trace_bound_inferred_[k])
    return trace_bound_[k];
  trace_bound_inferred_[k] = 1;
  const double t = InferTraceBound(k);
  const_cast<Model*>(this)->trace_bound_[k] = t;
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
  LsDirection dir;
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

// Riemannian L-BFGS (Armijo backtracking, transport by projection).
struct InnerResult {
  int iterations = 0;
  double gradient_norm = 0.0;
  double value = 0.0;
  bool numerical_failure = false;
};

class InnerSolver {
 public:
  InnerSolver(const Model& model, int memory)
      : model_(model), memory_(memory) {}

  InnerResult Minimize(Eigen::VectorXd* x, const Eigen::VectorXd& y,
                       double sigma, double tolerance, int max_iterations,
                       Clock::time_point deadline) {
    InnerResult res;
    Eigen::VectorXd g(model_.num_vars()), residual;
    double f = model_.Evaluate(*x, y, sigma, &g, &residual);
    model_.Project(*x, &g);
    std::deque<Eigen::VectorXd> S, Yv;
    std::deque<double> rho;
    Eigen::VectorXd d, x_new, g_new(model_.num_vars());
    int stall = 0;
    for (int it = 0; it < max_iterations; ++it) {
      res.gradient_norm = g.norm();
      res.value = f;
      if (!std::isfinite(f) || !std::isfinite(res.gradient_norm)) {
        res.numerical_failure = true;
        return res;
      }
      if (res.gradient_norm <= tolerance) return res;
      if ((it & 63) == 63 && Clock::now() > deadline) return res;
      // Two-loop recursion.
      d = g;
      const int mem = static_cast<int>(S.size());
      std::vector<double> alpha(mem);
      for (int i = mem - 1; i >= 0; --i) {
        alpha[i] = rho[i] * S[i].dot(d);
        d -= alpha[i] * Yv[i];
      }
      if (mem > 0) d *= S.back().dot(Yv.back()) / Yv.back().squaredNorm();
      for (int i = 0; i < mem; ++i) {
        const double beta = rho[i] * Yv[i].dot(d);
        d += (alpha[i] - beta) * S[i];
      }
      d = -d;
      model_.Project(*x, &d);
      double slope = g.dot(d);
      if (!(slope < 0.0)) {
        S.clear();
        Yv.clear();
        rho.clear();
        d = -g;
        slope = -g.squaredNorm();
      }
      double t = 1.0;
      if (S.empty())
        t = std::min(1.0, 1.0 / std::max(res.gradient_norm, 1e-300));
      double f_new = 0.0;
      bool accepted = false;
      for (int ls = 0; ls < 40; ++ls) {
        x_new = *x + t * d;
        model_.Retract(&x_new);
        f_new = model_.Evaluate(x_new, y, sigma, nullptr, &residual);
        if (f_new <= f + 1e-4 * t * slope) {
          accepted = true;
          break;
        }
        t *= 0.5;
      }
      ++res.iterations;
      if (!accepted) {
        if (!S.empty()) {
          S.clear();
          Yv.clear();
          rho.clear();
          continue;
        }
        return res;  // no progress possible at this accuracy
      }
      f_new = model_.Evaluate(x_new, y, sigma, &g_new, &residual);
      model_.Project(x_new, &g_new);
      Eigen::VectorXd s = x_new - *x;
      model_.Project(x_new, &s);
      Eigen::VectorXd gt = g;
      model_.Project(x_new, &gt);
      Eigen::VectorXd yv = g_new - gt;
      const double sy = s.dot(yv);
      if (sy > 1e-12 * s.norm() * yv.norm()) {
        S.push_back(std::move(s));
        Yv.push_back(std::move(yv));
        rho.push_back(1.0 / sy);
        if (static_cast<int>(S.size()) > memory_) {
          S.pop_front();
          Yv.pop_front();
          rho.pop_front();
        }
      }
      const double decrease = f - f_new;
      stall = decrease <= 1e-16 * std::max(1.0, std::fabs(f)) ? stall + 1 : 0;
      x->swap(x_new);
      g.swap(g_new);
      f = f_new;
      if (stall >= 10) {
        res.gradient_norm = g.norm();
        res.value = f;
        return res;
      }
    }
    res.gradient_norm = g.norm();
    res.value = f;
    return res;
  }

 private:
  const Model& model_;
  int memory_;
};

// Riemannian trust region with truncated CG (Steihaug-Toint), exact
// Hessian of the augmented Lagrangian:
//   Hess L[U] = Proj(2 S_lambda U + 2 sigma sum_i <A_i, YU^T + UY^T> A_i Y
//                    - W(U)),
// W the Weingarten term of the row groups (eq. 5).
class TrustRegionSolver {
 public:
  explicit TrustRegionSolver(const Model& model) : model_(model) {}

  InnerResult Minimize(Eigen::VectorXd* x, const Eigen::VectorXd& y,
                       double sigma, double tolerance, int max_iterations,
                       Clock::time_point deadline) {
    InnerResult res;
    const int nv = model_.num_vars();
    Eigen::VectorXd g(nv), residual, grad_e(nv);
    double f = model_.Evaluate(*x, y, sigma, &grad_e, &residual);
    double delta_bar = 0.0;
    for (const Block& b : model_.blocks_) delta_bar += b.n;
    delta_bar = std::sqrt(delta_bar);
    if (radius_ <= 0.0) radius_ = delta_bar / 8.0;
    std::vector<std::vector<double>> coef;
    std::vector<std::vector<Eigen::MatrixXd>> wein;
    Eigen::VectorXd eta(nv), eta_try(nv), heta(nv), r(nv), dlt(nv), hd(nv),
        x_new(nv), lin, w, grad_new(nv), res_new;
    for (int it = 0; it < max_iterations; ++it) {
      g = grad_e;
      model_.Project(*x, &g);
      res.gradient_norm = g.norm();
      res.value = f;
      if (!std::isfinite(f) || !std::isfinite(res.gradient_norm)) {
        res.numerical_failure = true;
        return res;
      }
      if (res.gradient_norm <= tolerance) return res;
      if (Clock::now() > deadline) return res;
      const Eigen::VectorXd lambda = y - sigma * residual;
      model_.Coefficients(lambda, &coef);
      model_.Weingarten(*x, grad_e, &wein);
      auto hess = [&](const Eigen::VectorXd& u, Eigen::VectorXd* out) {
        out->setZero(nv);
        model_.ApplyCoefficients(coef, u, out);
        if (model_.num_alm() > 0 && sigma > 0.0) {
          model_.LinearizedA(*x, u, &lin);
          w = sigma * lin;
          model_.ApplyConstraints(*x, w, out);
        }
        model_.ApplyWeingarten(wein, u, out);
        model_.Project(*x, out);
      };
      // tCG.
      eta.setZero();
      heta.setZero();
      r = g;
      double rr = r.squaredNorm();
      const double r0 = std::sqrt(rr);
      dlt = -r;
      const int max_cg = std::min(nv, 500);
      int cg = 0;
      for (; cg < max_cg; ++cg) {
        hess(dlt, &hd);
        ++cg_iterations_;
        const double kappa = dlt.dot(hd);
        const double alpha = rr / kappa;
        const double ee = eta.squaredNorm();
        eta_try = eta + alpha * dlt;
        if (kappa <= 0.0 || eta_try.squaredNorm() >= radius_ * radius_) {
          const double dd = dlt.squaredNorm(), ed = eta.dot(dlt);
          const double tau =
              (-ed + std::sqrt(ed * ed + dd * (radius_ * radius_ - ee))) / dd;
          eta += tau * dlt;
          heta += tau * hd;
          break;
        }
        eta.swap(eta_try);
        heta += alpha * hd;
        // hess() returns tangent vectors, so r and dlt stay tangent without
        // the two projections per step the previous version made.
        r += alpha * hd;
        const double rr_new = r.squaredNorm();
        if (std::sqrt(rr_new) <= r0 * std::min(r0, 0.1)) break;
        dlt = -r + (rr_new / rr) * dlt;
        rr = rr_new;
      }
      const double model_decrease = -(g.dot(eta) + 0.5 * eta.dot(heta));
      x_new = *x + eta;
      model_.Retract(&x_new);
      const double f_new =
          model_.Evaluate(x_new, y, sigma, &grad_new, &res_new);
      const double reg = 1e3 * std::numeric_limits<double>::epsilon() *
                         std::max(1.0, std::fabs(f));
      const double rho = (f - f_new + reg) / (model_decrease + reg);
      ++res.iterations;
      if (!(rho >= 0.25) || !std::isfinite(f_new)) {
        radius_ *= 0.25;
      } else if (rho > 0.75 && eta.norm() >= 0.99 * radius_) {
        radius_ = std::min(2.0 * radius_, delta_bar);
      }
      if (rho > 0.1 && std::isfinite(f_new) && model_decrease > 0.0) {
        x->swap(x_new);
        grad_e.swap(grad_new);
        residual.swap(res_new);
        f = f_new;
      } else if (radius_ < 1e-14 * delta_bar) {
        res.gradient_norm = g.norm();
        return res;  // cannot make progress at this accuracy
      }
    }
    g = grad_e;
    model_.Project(*x, &g);
    res.gradient_norm = g.norm();
    res.value = f;
    return res;
  }
  long cg_iterations() const { return cg_iterations_; }
  void ResetRadius() { radius_ = 0.0; }

 private:
  const Model& model_;
  double radius_ = 0.0;
  long cg_iterations_ = 0;
};

// Newton's method on the KKT system of the factored problem at a fixed rank
// (docs/sdp_solver.md Sec. 3.2):
//   min <C, YY^T>  s.t.  A(YY^T) = b,  Y on the manifold,
//   grad_M l(Y; y) = 0,  h(Y) = A(YY^T) - b = 0,  l = <C, YY^T> - y^T h,
// one step solving, in an orthonormal basis B of the tangent space,
//   [B^T (H - W) B + delta I,  B^T J^T] [u ]   [-g]
//   [J B,                     -delta I ] [-dy] = [-h]
// (dense LDL^T) with H = 2 S_y (x) I_r the Euclidean Hessian of l, W the
// Weingarten term (eq. 5), J the constraint Jacobian, then
// Y <- R(Y + B u), y <- y + dy. delta = clamp(|F|, 1e-12, 1e-4) (F the KKT
// residual) regularises the O(r) gauge directions Y Omega (null vectors of
// both H and J) and the near-singular directions of a degenerate SDP
// (not strictly complementary, non-unique optimum), vanishing at a solution.
// A full step whose residual |F|^2 does not fall gets a second-order
// correction (the O(|u|^2) error of the quadratic constraints, the Maratos
// effect), then halvings. The iterate is adopted only when it converges, and
// any KKT point it reaches is checked by the certificate: a saddle of the
// rank-r problem shows as lambda_min(S) < 0 and the staircase climbs.
struct KktResult {
  int iterations = 0;
  double gradient_norm = 0.0;
  double residual_norm = 0.0;
  bool converged = false;
};

class KktNewtonSolver {
 public:
  KktNewtonSolver(const Model& model, int verbosity)
      : model_(model), verbosity_(verbosity) {}

  // Largest problem (factor variables + ALM constraints) it is used for.
  // (theta1, 803: 6.8 s with the polish, 1.9 s without, same machine.)
  static constexpr int kMaxDimension = 800;

  bool Applicable() const {
    return model_.num_alm() > 0 &&
           model_.num_vars() + model_.num_alm() <= kMaxDimension;
  }

  // Iterates from (x, y) while the KKT residual falls; returns the result
  // and leaves (x, y) at the last accepted iterate. converged: ||g|| <=
  // gradient_tolerance and ||h|| <= feasibility_tolerance (scaled units).
  KktResult Solve(Eigen::VectorXd* x, Eigen::VectorXd* y,
                  double gradient_tolerance, double feasibility_tolerance,
                  int max_iterations, Clock::time_point deadline) {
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
        if (gn <= 1e-3 * gradient_tolerance &&
            hn <= 1e-3 * feasibility_tolerance)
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
          h_new -= model_.b_;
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

  // Multipliers at a KKT point x: y = y_anchor + z with z minimising
  // |grad_M l(x; y_anchor + z)|^2 + mu |z|^2 (linear least squares in z).
  // Newton's dy is arbitrary (up to 1 / eps) along dependent constraints,
  // which leaves grad l unchanged but spoils S_y and the bound (truss1);
  // anchored at the augmented-Lagrangian multipliers those components are
  // kept as the ALM left them.
  void LeastSquaresMultipliers(const Eigen::VectorXd& x,
                               const Eigen::VectorXd& y_anchor,
                               Eigen::VectorXd* y) {
    const int nv = model_.num_vars(), m = model_.num_alm();
    TangentBasis(x);
    const int d = tangent_dim_;
    J_.setZero(m, nv);
    for (size_t k = 0; k < model_.blocks_.size(); ++k) {
      const Block& b = model_.blocks_[k];
      const auto Yk = model_.Y(x, static_cast<int>(k));
      const int r = b.rank, o = b.offset;
      for (size_t p = 0; p < b.prow.size(); ++p) {
        const int i = b.prow[p], j = b.pcol[p];
        for (int q = b.pstart[p]; q < b.pstart[p + 1]; ++q) {
          const double v = (i == j ? 1.0 : 2.0) * b.cval[q];
          for (int c = 0; c < r; ++c) {
            J_(b.cidx[q], o + i * r + c) += v * Yk(j, c);
            J_(b.cidx[q], o + j * r + c) += v * Yk(i, c);
          }
        }
      }
    }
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

 private:
  // ||P grad l(Y; y)|| and ||h(Y)|| (scaled).
  void Residual(const Eigen::VectorXd& x, const Eigen::VectorXd& y, double* gn,
                double* hn) const {
    Eigen::VectorXd g, h;
    model_.Evaluate(x, y, 0.0, &g, &h);
    model_.Project(x, &g);
    *gn = g.norm();
    *hn = h.norm();
  }

  struct Segment {
    int var_offset = 0, var_count = 0, tan_offset = 0;
    Eigen::MatrixXd Q;  // var_count x tangent dimension, orthonormal
  };

  // Orthonormal tangent basis, block diagonal by row groups.
  void TangentBasis(const Eigen::VectorXd& x) {
    segments_.clear();
    int tan = 0;
    for (size_t k = 0; k < model_.blocks_.size(); ++k) {
      const Block& b = model_.blocks_[k];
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

  // Computes the Newton step; false when the factorisation fails.
  bool Step(const Eigen::VectorXd& x, const Eigen::VectorXd& y,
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
    h -= model_.b_;
    model_.Backward(x, y, &grad);
    std::vector<std::vector<Eigen::MatrixXd>> wein;
    model_.Weingarten(x, grad, &wein);
    H_.setZero(nv, nv);
    J_.setZero(m, nv);
    for (size_t k = 0; k < model_.blocks_.size(); ++k) {
      const Block& b = model_.blocks_[k];
      const auto Yk = model_.Y(x, static_cast<int>(k));
      const int r = b.rank, o = b.offset;
      for (size_t p = 0; p < b.prow.size(); ++p) {
        const int i = b.prow[p], j = b.pcol[p];
        const double s = 2.0 * coef[k][p];
        for (int c = 0; c < r; ++c) {
          H_(o + i * r + c, o + j * r + c) += s;
          if (i != j) H_(o + j * r + c, o + i * r + c) += s;
        }
        for (int q = b.pstart[p]; q < b.pstart[p + 1]; ++q) {
          const int a = b.cidx[q];
          const double v = (i == j ? 1.0 : 2.0) * b.cval[q];
          for (int c = 0; c < r; ++c) {
            J_(a, o + i * r + c) += v * Yk(j, c);
            J_(a, o + j * r + c) += v * Yk(i, c);
          }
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
              H_(o + (g.start + a) * r + q, o + (g.start + c) * r + q) -=
                  M(a, c);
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

  // Solves K [uc; w] = [0; -h] with the last factorisation (ambient uc).
  void Correction(const Eigen::VectorXd& h, Eigen::VectorXd* uc) const {
    const int d = tangent_dim_, m = model_.num_alm();
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(d + m);
    rhs.tail(m) = -h;
    const Eigen::VectorXd sol = ldlt_.solve(rhs);
    uc->setZero(model_.num_vars());
    for (const Segment& s : segments_)
      uc->segment(s.var_offset, s.var_count).noalias() =
          s.Q * sol.segment(s.tan_offset, s.Q.cols());
  }

  const Model& model_;
  std::vector<Segment> segments_;
  int tangent_dim_ = 0;
  Eigen::MatrixXd H_, J_, HB_, JB_, K_;
  Eigen::LDLT<Eigen::MatrixXd> ldlt_;
  int verbosity_ = 0;
  double reg_ = 1e-10;
};
// Riemannian Newton steps on the augmented Lagrangian judged by the gradient
// norm alone, for when the inner solver stops at the round-off floor of f:
// a trust region or line search compares values of f, and with a dense C
// (gpp100: ~5000 terms, f noise ~1e-12 scaled) a decrease g^2 / L is below
// that noise once |grad| ~ 1e-6, far from the 1e-9 the certificate needs.
// The gradient itself is accurate to ~1e-15, so: eta from CG on
// Hess eta = -grad (stopped at negative curvature or a relative residual of
// 1e-2), x <- R(x + t eta) with t halved until the gradient norm falls.
// Returns the final gradient norm (tangent).
double PolishByGradient(const Model& model, Eigen::VectorXd* x,
                        const Eigen::VectorXd& y, double sigma,
                        double tolerance, int max_steps,
                        Clock::time_point deadline) {
  const int nv = model.num_vars();
  Eigen::VectorXd ge(nv), g(nv), residual, lin, w, eta(nv), r(nv), p(nv),
      hp(nv), xt(nv), ge_t(nv), g_t(nv), res_t;
  double f = model.Evaluate(*x, y, sigma, &ge, &residual);
  g = ge;
  model.Project(*x, &g);
  double gn = g.norm();
  std::vector<std::vector<double>> coef;
  std::vector<std::vector<Eigen::MatrixXd>> wein;
  for (int step = 0; step < max_steps && gn > tolerance; ++step) {
    if (Clock::now() > deadline) break;
    const Eigen::VectorXd lambda = y - sigma * residual;
    model.Coefficients(lambda, &coef);
    model.Weingarten(*x, ge, &wein);
    auto hess = [&](const Eigen::VectorXd& u, Eigen::VectorXd* out) {
      out->setZero(nv);
      model.ApplyCoefficients(coef, u, out);
      if (model.num_alm() > 0 && sigma > 0.0) {
        model.LinearizedA(*x, u, &lin);
        w = sigma * lin;
        model.ApplyConstraints(*x, w, out);
      }
      model.ApplyWeingarten(wein, u, out);
      model.Project(*x, out);
    };
    eta.setZero();
    r = g;
    p = -r;
    double rr = r.squaredNorm();
    const int max_cg = std::min(nv, 1000);
    for (int cg = 0; cg < max_cg; ++cg) {
      hess(p, &hp);
      const double kappa = p.dot(hp);
      if (!(kappa > 0.0)) {
        if (cg == 0) eta = -g;
        break;
      }
      const double a = rr / kappa;
      eta += a * p;
      r += a * hp;
      const double rr_new = r.squaredNorm();
      if (std::sqrt(rr_new) <= 1e-2 * gn) break;
      p = -r + (rr_new / rr) * p;
      rr = rr_new;
    }
    bool accepted = false;
    for (double t = 1.0; t > 1e-3; t *= 0.5) {
      xt = *x + t * eta;
      model.Retract(&xt);
      const double f_t = model.Evaluate(xt, y, sigma, &ge_t, &res_t);
      g_t = ge_t;
      model.Project(xt, &g_t);
      const double gn_t = g_t.norm();
      // f must not rise beyond its noise: a smaller gradient alone could
      // lead to another (non-minimal) stationary point.
      if (std::isfinite(gn_t) && gn_t < (1.0 - 0.1 * t) * gn &&
          f_t <= f + 1e-10 * (1.0 + std::fabs(f))) {
        f = f_t;
        x->swap(xt);
        ge.swap(ge_t);
        g.swap(g_t);
        residual.swap(res_t);
        gn = gn_t;
        accepted = true;
        break;
      }
    }
    if (!accepted) break;
  }
  return gn;
}

struct Certificate {
  std::vector<double> lambda_min;  // per block, scaled units
  std::vector<Eigen::VectorXd> vectors;
  std::vector<Eigen::MatrixXd> group_multipliers;  // per block, per group
  double dual_value = 0.0;  // b^T y + sum t tr(Lambda), scaled
  double dual_bound = 0.0;  // corrected, scaled; -inf if none
  double trace_bound = 0.0;
};

// Multipliers Lambda_g = sym((S_eff Y)_I Y_I^T) / t from the half-gradient
// H = (C - sum y_i A_i) Y (eq. 6).
std::vector<std::vector<Eigen::MatrixXd>> GroupMultipliers(
    const Model& model, const Eigen::VectorXd& x, const Eigen::VectorXd& y) {
  Eigen::VectorXd h = Eigen::VectorXd::Zero(model.num_vars());
  model.Backward(x, y, &h);
  h *= 0.5;
  std::vector<std::vector<Eigen::MatrixXd>> out(model.blocks_.size());
  for (size_t k = 0; k < model.blocks_.size(); ++k) {
    const Block& b = model.blocks_[k];
    const auto Yk = model.Y(x, static_cast<int>(k));
    Eigen::Map<const RowMatrix> Hk(h.data() + b.offset, b.n, b.rank);
    if (b.lin.size() > 0) {
      // Sphere rows with a^T Y = 0: the joint normal coefficients.
      Eigen::VectorXd alpha, beta;
      model.LinearNormal(b, Yk, Hk, &alpha, &beta);
      for (const Group& g : b.groups)
        out[k].push_back(Eigen::MatrixXd::Constant(1, 1, alpha(g.start)));
      continue;
    }
    for (const Group& g : b.groups) {
      if (g.trace) {
        out[k].push_back(Eigen::MatrixXd::Constant(
            1, 1, Hk.cwiseProduct(Yk).sum() / g.scale));
        continue;
      }
      const Eigen::MatrixXd M = Hk.middleRows(g.start, g.size) *
                                Yk.middleRows(g.start, g.size).transpose();
      out[k].push_back(0.5 * (M + M.transpose()) / g.scale);
    }
  }
  return out;
}

Eigen::SparseMatrix<double> SlackMatrix(
    const Model& model, int k, const Eigen::VectorXd& y,
    const std::vector<Eigen::MatrixXd>& lambdas) {
  const Block& b = model.blocks_[k];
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

// zero_group_multipliers: Lambda_g = 0 instead of eq. (6) (any Lambda gives
// a valid bound; with y = 0 this is the trivial bound 0 of a PSD C).
Certificate ComputeCertificate(const Model& model, const Eigen::VectorXd& x,
                               const Eigen::VectorXd& y,
                               const MinEigenOptions& eig_options,
                               bool zero_group_multipliers = false) {
  Certificate cert;
  const int K = static_cast<int>(model.blocks_.size());
  auto lambdas = GroupMultipliers(model, x, y);
  if (zero_group_multipliers) {
    for (auto& per_block : lambdas)
      for (Eigen::MatrixXd& L : per_block) L.setZero();
  }
  cert.group_multipliers.clear();
  cert.dual_value = model.b_.dot(y);
  double trace_rhs = 0.0;  // b^T d for the trace direction d
  std::vector<Eigen::VectorXd> dvec(K);
  for (int k = 0; k < K; ++k)
    dvec[k] = Eigen::VectorXd::Zero(model.blocks_[k].n);
  for (int k = 0; k < K; ++k) {
    const Block& b = model.blocks_[k];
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
  for (size_t t = 0; t < model.trace_cons_.size(); ++t) {
    const int j = model.trace_cons_[t];
    trace_rhs += model.trace_weight_[t] * model.b_(j);
  }
  for (int k = 0; k < K; ++k) {
    const Block& b = model.blocks_[k];
    for (int p = 0; p < static_cast<int>(b.prow.size()); ++p) {
      if (b.prow[p] != b.pcol[p]) continue;
      for (int q = b.pstart[p]; q < b.pstart[p + 1]; ++q) {
        for (size_t t = 0; t < model.trace_cons_.size(); ++t) {
          if (model.trace_cons_[t] == b.cidx[q]) {
            dvec[k](b.prow[p]) += model.trace_weight_[t] * b.cval[q];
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
    const Block& b = model.blocks_[k];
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
    for (const Model::LsDirection& dir : model.ls_dirs_) {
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

constexpr int kMaxBoundaryRaises = 6;
// Early saddle detection (Solve): relative infeasibility below which the
// certificate is formed after every outer iteration, and the multiple of the
// certificate tolerance that lambda_min must fall below.
constexpr double kEarlyEscapeInfeasibility = 1e-5;
constexpr double kEarlyEscapeFactor = 1e3;
// |<C, X>| (user units) below which a problem with C >= 0 is left to the
// trivial dual instead of the Newton-KKT polish.
constexpr double kTrivialObjective = 1e-6;
// Cost of one Hessian-vector product per factor variable (flops; ~6 us for
// the 266 variables of the IK hand, i.e. 25-45 flops per variable here).
constexpr double kHessianFlopsPerVariable = 30.0;
constexpr int kEarlyEscapeHits = 1;
// ... and only after this many multiplier updates at the level: at outer
// iteration 0 the multipliers are still far off (body_end_noisy_3:
// lambda_min -4.7e-4 at infeasibility 4e-6 at a point that was optimal at
// rank 6, and the staircase went up to rank 48).
constexpr int kEarlyEscapeMinOuter = 2;
// At most this many columns per staircase level from the count of negative
// eigenvalues (Solve).
constexpr int kMaxRankStep = 4;
// Saddle escapes inside a block already at its maximal rank, per solve.
constexpr int kMaxInPlaceEscapes = 10;

// Initial rank of a block whose rows are all in identity groups of size
// >= 2 (a Stiefel product, e.g. rotation synchronisation, SE-Sync): p + 2
// for the largest group size p; 0 for other blocks. St(p, p) = O(p) has
// two components, p + 1 connects them, p + 2 leaves room for the staircase
// not to be needed in the common (tight) case.
int StiefelProductRank(const Block& b) {
  if (b.diagonal || b.groups.empty()) return 0;
  int covered = 0, p = 0;
  for (const Group& g : b.groups) {
    if (g.trace || g.size < 2) return 0;
    covered += g.size;
    p = std::max(p, g.size);
  }
  if (covered != b.n) return 0;
  return std::min(b.n, p + 2);
}

std::string FormatRanks(const std::vector<int>& r) {
  std::ostringstream os;
  for (size_t i = 0; i < r.size(); ++i) os << (i ? "," : "") << r[i];
  return os.str();
}

}  // namespace

Eigen::SparseMatrix<double> DualSlackBlock(const Problem& problem,
                                           const Solution& solution, int k) {
  CHECK_GE(k, 0);
  CHECK_LT(k, problem.num_blocks());
  const int n = problem.block_size(k);
  const double s = problem.sense() == Sense::kMinimize ? 1.0 : -1.0;
  // S = s * (C - sum y A - sum E Lambda E^T) with y, Lambda in user sense;
  // for kMaximize that is sum y A - C + sum E Lambda E^T.
  std::vector<Eigen::Triplet<double>> trip;
  auto add = [&trip, k](const Triplet& t, double scale) {
    if (t.block != k) return;
    trip.emplace_back(t.row, t.col, scale * t.value);
    if (t.row != t.col) trip.emplace_back(t.col, t.row, scale * t.value);
  };
  for (const Triplet& t : problem.objective_entries()) add(t, s);
  for (int i = 0; i < problem.num_constraints(); ++i) {
    if (i >= solution.y.size()) break;
    for (const Triplet& t : problem.constraint_entries(i))
      add(t, -s * solution.y(i));
  }
  const auto& subs = problem.identity_subblocks();
  for (size_t g = 0;
       g < subs.size() && g < solution.subblock_multipliers.size(); ++g) {
    if (subs[g].block != k) continue;
    const Eigen::MatrixXd& L = solution.subblock_multipliers[g];
    for (int u = 0; u < subs[g].size; ++u)
      for (int v = 0; v < subs[g].size; ++v)
        trip.emplace_back(subs[g].start + u, subs[g].start + v, -s * L(u, v));
  }
  Eigen::SparseMatrix<double> S(n, n);
  S.setFromTriplets(trip.begin(), trip.end());
  return S;
}

void Solver::Solve(const Options& options, const Problem& problem,
                   Solution* solution, Summary* summary) {
  CHECK(solution != nullptr);
  CHECK(summary != nullptr);
  const Clock::time_point t0 = Clock::now();
  *summary = Summary();
  summary->sense = problem.sense();
  summary->num_blocks = problem.num_blocks();
  summary->num_constraints = problem.num_constraints();
  std::string error;
  if (!options.IsValid(&error)) {
    summary->termination_type = TerminationType::kInvalidProblem;
    summary->message = error;
    return;
  }
  Model model;
  if (!model.Build(problem, options.boundary_multiplier > 0.0, &error)) {
    summary->termination_type = TerminationType::kInvalidProblem;
    summary->message = "invalid problem: " + error;
    return;
  }
  summary->num_manifold_constraints = model.num_manifold_constraints_;
  const int K = problem.num_blocks();
  const int m = problem.num_constraints();
  const Clock::time_point deadline =
      t0 + std::chrono::duration_cast<Clock::duration>(
               std::chrono::duration<double>(options.max_time_seconds));

  // Ranks.
  auto max_rank_of = [&](int k) {
    const Block& b = model.blocks_[k];
    if (b.diagonal) return 1;
    return options.max_rank > 0 ? std::min(options.max_rank, b.n) : b.n;
  };
  // Warm start?
  const bool warm = options.warm_start &&
                    static_cast<int>(solution->factors.size()) == K &&
                    solution->y.size() == m;
  bool warm_ok = warm;
  if (warm) {
    for (int k = 0; k < K; ++k) {
      const auto& F = solution->factors[k];
      if (F.rows() != model.blocks_[k].n || F.cols() < 1 ||
          (model.blocks_[k].diagonal && F.cols() != 1) || !F.allFinite()) {
        warm_ok = false;
      }
    }
  }
  for (int k = 0; k < K; ++k) {
    Block& b = model.blocks_[k];
    if (b.diagonal) {
      b.rank = 1;
    } else if (warm_ok) {
      b.rank = std::min(static_cast<int>(solution->factors[k].cols()),
                        max_rank_of(k));
    } else if (options.initial_rank > 0) {
      b.rank = std::min(options.initial_rank, max_rank_of(k));
    } else if (StiefelProductRank(b) > 0) {
      b.rank = std::min(StiefelProductRank(b), max_rank_of(k));
    } else {
      int r = 1;
      while (r * (r + 1) / 2 <= model.block_m_[k] && r < b.n) ++r;
      const int cap =
          static_cast<int>(2.0 * std::sqrt(static_cast<double>(b.n))) + 2;
      b.rank = std::max(1, std::min({r, cap, max_rank_of(k)}));
    }
  }
  model.Layout();
  Eigen::VectorXd x(model.num_vars());
  std::mt19937_64 rng(options.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  if (warm_ok) {
    for (int k = 0; k < K; ++k) {
      model.Y(x, k) = solution->factors[k].leftCols(model.blocks_[k].rank);
      const std::vector<double>& vs = model.blocks_[k].var_scale;
      for (size_t j = 0; j < vs.size(); ++j)
        model.Y(x, k).row(j) /= std::sqrt(vs[j]);
    }
  } else {
    for (int k = 0; k < K; ++k) {
      auto Yk = model.Y(x, k);
      const double s =
          1.0 / std::sqrt(static_cast<double>(model.blocks_[k].rank));
      for (int i = 0; i < Yk.rows(); ++i)
        for (int j = 0; j < Yk.cols(); ++j) Yk(i, j) = s * normal(rng);
    }
  }
  model.Retract(&x);
  summary->warm_started = warm_ok;

  // Multipliers (scaled ALM units).
  Eigen::VectorXd y = Eigen::VectorXd::Zero(model.num_alm());
  double sigma =
      options.initial_penalty > 0.0
          ? options.initial_penalty
          : std::max(1.0, std::sqrt(static_cast<double>(model.num_alm())));
  const double initial_sigma = sigma;
  if (warm_ok) {
    const double s = model.sense_;
    for (int j = 0; j < model.num_alm(); ++j) {
      y(j) = s * solution->y(model.alm_user_[j]) * model.alm_scale_[j] /
             model.c_scale_;
    }
    if (solution->penalty > 0.0) sigma = solution->penalty;
  }
  if (options.boundary_multiplier > 0.0) {
    for (int j = 0; j < model.num_alm(); ++j)
      if (model.boundary_[j])
        y(j) = std::max(y(j), options.boundary_multiplier);
  }
  if (options.verbosity >= 1) {
    int nb = 0;
    for (char c : model.boundary_) nb += c;
    LOG(INFO) << "sdp: " << model.num_alm() << " ALM constraints (" << nb
              << " boundary), " << model.num_manifold_constraints_
              << " on the manifold, " << model.num_vars() << " variables";
  }
  MinEigenOptions eig_options;
  eig_options.dense_max_size = options.dense_eigen_max_size;
  InnerSolver lbfgs(model, options.lbfgs_memory);
  TrustRegionSolver trust_region(model);
  KktNewtonSolver kkt(model, options.verbosity);
  // ALM infeasibility below which the Newton-KKT polish is tried; lowered
  // 10x after each refused attempt, reset per staircase level.
  double kkt_next_try = options.kkt_newton_infeasibility;
  int in_place_escapes = 0;
  int early_hits = 0;
  bool kkt_off = false;
  double kkt_flops = 0.0;                // work of the Newton-KKT polish so far
  Eigen::VectorXd x_pre_kkt, y_pre_kkt;  // the ALM iterate before a polish
  double max_alm_scale = 0.0;
  for (double a : model.alm_scale_) max_alm_scale = std::max(max_alm_scale, a);
  // ||h|| (scaled) that guarantees the user infeasibility <= 0.1 tol.
  const double kkt_feas_tol = 0.1 * options.feasibility_tolerance *
                              (1.0 + model.b_norm_) /
                              std::max(1e-300, max_alm_scale);
  const bool use_trust_region =
      options.inner_solver == InnerSolverType::kTrustRegion ||
      (options.inner_solver == InnerSolverType::kAutomatic &&
       model.num_alm() > 0);
  const double cert_tol = options.certificate_tolerance * (1.0 + model.c_max_);
  // C >= 0 on every block: the trivial dual (0, 0) bounds the optimum by 0.
  bool c_is_psd = model.num_alm() > 0;
  if (c_is_psd) {
    const Certificate c0 = ComputeCertificate(
        model, x, Eigen::VectorXd::Zero(model.num_alm()), eig_options, true);
    for (double l : c0.lambda_min)
      c_is_psd = c_is_psd && l >= -cert_tol / model.c_scale_;
  }
  auto user_infeasibility = [&](const Eigen::VectorXd& residual) {
    double s2 = 0.0;
    for (int j = 0; j < model.num_alm(); ++j) {
      const double r = residual(j) * model.alm_scale_[j];
      s2 += r * r;
    }
    return std::sqrt(s2) / (1.0 + model.b_norm_);
  };

  Certificate cert;
  Eigen::VectorXd residual;
  double primal = 0.0;
  double infeas = std::numeric_limits<double>::infinity();
  TerminationType termination = TerminationType::kNoConvergence;
  std::string message;
  bool done = false;
  double certificate_time = 0.0;
  double grad_tol_level = options.gradient_tolerance;
  // Set when the trivial dual (y, Lambda) = (0, 0) certified (above).
  bool zero_group_multipliers = false;
  // Inner tolerance follows the infeasibility (loose early, tight late) and
  // carries over staircase levels.
  double inner_tol = 1e-3;
  while (!done) {
    LevelSummary level;
    const Clock::time_point level_start = Clock::now();
    double prev_infeas = std::numeric_limits<double>::infinity();
    bool level_end = false;
    for (int outer = 0; outer < options.max_outer_iterations && !level_end;
         ++outer) {
      const int budget =
          std::min(options.max_inner_iterations,
                   options.max_iterations - summary->inner_iterations);
      if (budget <= 0 || Clock::now() > deadline) {
        message =
            budget <= 0 ? "iteration limit reached" : "time limit reached";
        done = true;
        break;
      }
      const double tol = model.num_alm() == 0
                             ? grad_tol_level
                             : std::max(grad_tol_level, inner_tol);
      const InnerResult ir =
          use_trust_region
              ? trust_region.Minimize(&x, y, sigma, tol, budget, deadline)
              : lbfgs.Minimize(&x, y, sigma, tol, budget, deadline);
      summary->inner_iterations += ir.iterations;
      level.inner_iterations += ir.iterations;
      ++summary->outer_iterations;
      ++level.outer_iterations;
      if (ir.numerical_failure) {
        termination = TerminationType::kNumericalFailure;
        message = "non-finite augmented Lagrangian";
        done = true;
        break;
      }
      double obj;
      model.Forward(x, &obj, &residual);
      residual -= model.b_;
      primal = obj;
      infeas = user_infeasibility(residual);
      // Not while the objective is ~0 and C >= 0: the trivial dual
      // certifies there without accurate multipliers, and the polished point
      // (elsewhere on the large optimal face of an exact IK fit) rounded
      // worse in the CMU sequence test (0.09 mm instead of an exact fit).
      const bool trivially_certified =
          c_is_psd && std::fabs(obj) * model.c_scale_ <= kTrivialObjective;
      // The inner solver stopped short of tol without using its budget
      // (at the round-off floor of f) at a nearly feasible point: polish
      // by the gradient (PolishByGradient; same exception as above).
      double grad_norm = ir.gradient_norm;
      if (grad_norm > tol && ir.iterations < budget &&
          infeas <= options.feasibility_tolerance && !trivially_certified) {
        grad_norm = PolishByGradient(model, &x, y, sigma, tol, 20, deadline);
        model.Forward(x, &obj, &residual);
        residual -= model.b_;
        primal = obj;
        infeas = user_infeasibility(residual);
      }
      y -= sigma * residual;
      // Newton-KKT polish (Sec. 3.2) once the augmented Lagrangian is close.
      bool kkt_converged = false;
      // Second multiplier candidate for the certificate after a converged
      // Newton-KKT polish (KktNewtonSolver::LeastSquaresMultipliers).
      Eigen::VectorXd y_alt;
      bool have_alt = false;
      // Work balance (deterministic, unlike a clock): the polish's dense
      // factorisations (dim^3 / 3 flops each) may cost at most as much as
      // the CG steps so far (kHessianFlopsPerVariable flops per variable
      // each). theta1 (dimension 803) spent 9 s in 13 polishes of 10-20
      // dense steps instead of ~1 s in the ALM.
      if (options.kkt_newton && !kkt_off && !trivially_certified &&
          kkt.Applicable() && infeas <= kkt_next_try &&
          kkt_flops <=
              kHessianFlopsPerVariable * static_cast<double>(model.num_vars()) *
                  static_cast<double>(trust_region.cg_iterations() + 1000)) {
        Eigen::VectorXd xk = x, yk = y;
        x_pre_kkt = x;
        y_pre_kkt = y;
        const KktResult kr =
            kkt.Solve(&xk, &yk, options.gradient_tolerance, kkt_feas_tol,
                      options.max_kkt_iterations, deadline);
        summary->kkt_iterations += kr.iterations;
        {
          const double dim = model.num_vars() + model.num_alm();
          kkt_flops += (kr.iterations + 1) * dim * dim * dim / 3.0;
        }
        if (options.verbosity >= 2) {
          LOG(INFO) << "  kkt newton: " << kr.iterations << " steps, |g| "
                    << kr.gradient_norm << " |h| " << kr.residual_norm
                    << (kr.converged ? " converged" : " refused");
        }
        if (kr.converged) {
          kkt.LeastSquaresMultipliers(xk, y, &y_alt);
          have_alt = true;
          x.swap(xk);
          y.swap(yk);
          model.Forward(x, &obj, &residual);
          residual -= model.b_;
          primal = obj;
          infeas = user_infeasibility(residual);
          kkt_converged = true;
        } else {
          kkt_next_try = 0.1 * infeas;
        }
      }
      if (options.verbosity >= 2) {
        LOG(INFO) << "  outer " << outer << ": obj "
                  << obj * model.c_scale_ * model.sense_ << " infeas " << infeas
                  << " sigma " << sigma << " |grad| " << ir.gradient_norm
                  << " polished " << grad_norm << " inner " << ir.iterations
                  << " cg " << trust_region.cg_iterations();
      }
      // Early saddle detection: a rank too small for the SDP optimum shows
      // as a clearly negative lambda_min(S) (1e3 times the tolerance) long
      // before the augmented Lagrangian converges at that rank (which can
      // take seconds on a noisy IK fit: body_all_noisy_1 sat at rank 5 with
      // lambda_min -1.7e-3 while the infeasibility fell from 1e-7 to 2e-8).
      // kEarlyEscapeHits such outer iterations in a row end the level.
      if (!kkt_converged && !trivially_certified && model.num_alm() > 0 &&
          outer >= kEarlyEscapeMinOuter &&
          infeas <= kEarlyEscapeInfeasibility) {
        const Clock::time_point tc = Clock::now();
        Certificate ce = ComputeCertificate(model, x, y, eig_options);
        certificate_time += Seconds(tc, Clock::now());
        double le = std::numeric_limits<double>::infinity();
        for (double l : ce.lambda_min) le = std::min(le, l);
        early_hits = le < -kEarlyEscapeFactor * cert_tol / model.c_scale_
                         ? early_hits + 1
                         : 0;
        if (options.verbosity >= 2)
          LOG(INFO) << "  early certificate: lambda_min "
                    << le * model.c_scale_;
        if (early_hits >= kEarlyEscapeHits) {
          cert = ce;
          level_end = true;
          if (options.verbosity >= 2)
            LOG(INFO) << "  outer " << outer << ": saddle, climbing early";
          break;
        }
      }
      const bool inner_converged =
          kkt_converged || grad_norm <= tol * 1.0001 || ir.iterations < budget;
      if (infeas <= options.feasibility_tolerance &&
          (model.num_alm() == 0 || tol <= grad_tol_level * 1.0001 ||
           infeas <= 0.1 * options.feasibility_tolerance || kkt_converged)) {
        // Certificate.
        const Clock::time_point tc = Clock::now();
        cert = ComputeCertificate(model, x, y, eig_options);
        double lmin = std::numeric_limits<double>::infinity();
        for (double l : cert.lambda_min) lmin = std::min(lmin, l);
        // Boundary multipliers only need y_j >= y_j* (IsBoundaryConstraint):
        // at c_j = 0 raising them keeps the point stationary and adds a PSD
        // term to S, so try larger ones before declaring a saddle.
        for (int tries = 0;
             tries < kMaxBoundaryRaises && lmin < -cert_tol / model.c_scale_ &&
             model.num_boundary_ > 0;
             ++tries) {
          Eigen::VectorXd y2 = y;
          for (int j = 0; j < model.num_alm(); ++j)
            if (model.boundary_[j]) y2(j) = std::max(4.0 * y2(j), 1.0);
          Certificate c2 = ComputeCertificate(model, x, y2, eig_options);
          double l2 = std::numeric_limits<double>::infinity();
          for (double l : c2.lambda_min) l2 = std::min(l2, l);
          if (!(l2 > lmin)) break;
          lmin = l2;
          cert = c2;
          y = y2;
        }
        // Every y gives a valid bound (eq. 8a); when the multipliers of a
        // degenerate problem (non-unique dual, e.g. an exact IK fit with
        // C >= 0 and optimum 0, where y = 0 is dual optimal) have not
        // converged to a certifying one, y = 0 may still certify. Adopted
        // only when it certifies, so the ALM state is kept otherwise.
        auto gap_of = [&](double d) {
          return std::fabs(primal - d) /
                 (1.0 / model.c_scale_ + std::fabs(primal) + std::fabs(d));
        };
        if (have_alt && (lmin < -cert_tol / model.c_scale_ ||
                         gap_of(cert.dual_bound) > options.gap_tolerance)) {
          Certificate ca = ComputeCertificate(model, x, y_alt, eig_options);
          double la = std::numeric_limits<double>::infinity();
          for (double l : ca.lambda_min) la = std::min(la, l);
          if (la >= -cert_tol / model.c_scale_ &&
              gap_of(ca.dual_bound) <= options.gap_tolerance) {
            lmin = la;
            cert = ca;
            y = y_alt;
          }
        }
        for (int zero_lambda = 0;
             zero_lambda < 2 && model.num_alm() > 0 &&
             (lmin < -cert_tol / model.c_scale_ ||
              gap_of(cert.dual_bound) > options.gap_tolerance);
             ++zero_lambda) {
          const Eigen::VectorXd y0 = Eigen::VectorXd::Zero(model.num_alm());
          Certificate c0 =
              ComputeCertificate(model, x, y0, eig_options, zero_lambda == 1);
          double l0 = std::numeric_limits<double>::infinity();
          for (double l : c0.lambda_min) l0 = std::min(l0, l);
          if (options.verbosity >= 2)
            LOG(INFO) << "  certificate at y = 0"
                      << (zero_lambda ? ", Lambda = 0" : "") << ": lambda_min "
                      << l0 * model.c_scale_ << " dual "
                      << c0.dual_bound * model.c_scale_ * model.sense_;
          if (l0 >= -cert_tol / model.c_scale_ &&
              gap_of(c0.dual_bound) <= options.gap_tolerance) {
            lmin = l0;
            cert = c0;
            y = y0;
            zero_group_multipliers = zero_lambda == 1;
          }
        }
        certificate_time += Seconds(tc, Clock::now());
        const double d = cert.dual_bound;
        const double gap =
            std::fabs(primal - d) /
            (1.0 / model.c_scale_ + std::fabs(primal) + std::fabs(d));
        if (options.verbosity >= 2) {
          LOG(INFO) << "  certificate: lambda_min " << lmin * model.c_scale_
                    << " dual " << d * model.c_scale_ * model.sense_ << " gap "
                    << gap;
        }
        if (lmin >= -cert_tol / model.c_scale_ || std::isfinite(d)) {
          if (gap <= options.gap_tolerance &&
              lmin >= -cert_tol / model.c_scale_) {
            termination = TerminationType::kConvergence;
            message =
                "certificate holds: lambda_min(S) >= -tol and gap within "
                "tolerance";
            done = true;
            level_end = true;
            break;
          }
        }
        // A point solved only to the loose tolerance (the certificate is
        // tried early when infeas <= 0.1 feasibility_tolerance, e.g. when
        // the manifold keeps every constraint exactly: gpp*) is not taken
        // for a saddle: solve it to the level's tolerance first (a converged
        // Newton-KKT polish counts as solved).
        const bool tight = tol <= grad_tol_level * 1.0001 || kkt_converged;
        if (lmin < -cert_tol / model.c_scale_ && inner_converged && tight) {
          level_end = true;  // saddle: climb the staircase
          break;
        }
        if (kkt_converged && !std::isfinite(d)) {
          // The polished point certifies lambda_min >= -tol but no finite
          // bound (a block without trace bound, lambda_min at -1e-16:
          // truss1): go back to the augmented-Lagrangian iterate and leave
          // the rest of the solve to it.
          x.swap(x_pre_kkt);
          y.swap(y_pre_kkt);
          kkt_off = true;
          model.Forward(x, &obj, &residual);
          residual -= model.b_;
          primal = obj;
          infeas = user_infeasibility(residual);
        }
        // Certificate nearly holds: solve more accurately.
        if (tight) grad_tol_level = std::max(1e-14, grad_tol_level * 0.1);
        inner_tol = grad_tol_level;
      }
      if (infeas > 0.25 * prev_infeas)
        sigma = std::min(options.max_penalty, sigma * options.penalty_growth);
      prev_infeas = infeas;
      inner_tol = std::max(grad_tol_level, std::min(inner_tol, 0.1 * infeas));
    }
    // Level summary.
    level.ranks.clear();
    for (const Block& b : model.blocks_) level.ranks.push_back(b.rank);
    level.primal_objective = primal * model.c_scale_ * model.sense_;
    level.dual_bound =
        cert.lambda_min.empty()
            ? -std::numeric_limits<double>::infinity() * model.sense_
            : cert.dual_bound * model.c_scale_ * model.sense_;
    level.infeasibility = infeas;
    level.min_eigenvalue = std::numeric_limits<double>::infinity();
    for (double l : cert.lambda_min)
      level.min_eigenvalue = std::min(level.min_eigenvalue, l * model.c_scale_);
    level.time_seconds = Seconds(level_start, Clock::now());
    summary->levels.push_back(level);
    if (options.verbosity >= 1) {
      LOG(INFO) << "level ranks " << FormatRanks(level.ranks) << ": primal "
                << level.primal_objective << " dual " << level.dual_bound
                << " infeas " << level.infeasibility << " lambda_min "
                << level.min_eigenvalue << " inner " << level.inner_iterations;
    }
    if (done) break;
    if (!level_end) {
      message = "outer iteration limit reached at a staircase level";
      break;
    }
    // Escape (eq. 7): raise the rank of every block whose certificate fails
    // and step along its most negative eigenvector.
    bool raised = false;
    Eigen::VectorXd x_old = x;
    std::vector<int> old_rank(K);
    for (int k = 0; k < K; ++k) old_rank[k] = model.blocks_[k].rank;
    std::vector<char> escape(K, 0);
    for (int k = 0; k < K; ++k) {
      Block& b = model.blocks_[k];
      if (cert.lambda_min[k] >= -cert_tol / model.c_scale_) continue;
      escape[k] = 1;
      if (!b.diagonal && b.rank < max_rank_of(k)) {
        int inc = options.rank_increment;
        if (b.n <= options.dense_eigen_max_size) {
          // As many new columns as S_k has clearly negative eigenvalues
          // (below -max(tol, 0.1 |lambda_min|)): one level per missing
          // direction instead of one per column (hand_all_noisy_1: rank 5
          // -> 7 in one level).
          const Eigen::MatrixXd Sd = Eigen::MatrixXd(
              SlackMatrix(model, k, y, GroupMultipliers(model, x_old, y)[k]));
          const Eigen::VectorXd ev =
              Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(
                  Sd, Eigen::EigenvaluesOnly)
                  .eigenvalues();
          int neg = 0;
          for (int i = 0; i < ev.size(); ++i)
            neg += ev(i) <
                   -std::max(cert_tol / model.c_scale_, 0.1 * std::fabs(ev(0)));
          if (options.verbosity >= 2)
            LOG(INFO) << "  block " << k << ": " << neg
                      << " negative eigenvalues, lowest "
                      << ev.head(std::min<int>(10, ev.size())).transpose();
          inc = std::max(inc, std::min(neg, kMaxRankStep));
        }
        b.rank = std::min(max_rank_of(k), b.rank + inc);
        raised = true;
      } else if (b.diagonal) {
        raised = true;
      } else if (in_place_escapes < kMaxInPlaceEscapes) {
        // At full rank (e.g. a 4 x 4 conv(SO(3)) cut block) a negative
        // eigenvalue means a rank-deficient Y_k at a saddle: escape inside
        // the block, along v z^T with z Y_k's weakest column direction.
        raised = true;
        ++in_place_escapes;
      }
    }
    if (!raised) {
      message = "rank limit reached with lambda_min(S) < -tol";
      break;
    }
    model.Layout();
    x.setZero(model.num_vars());
    {
      int off = 0;
      for (int k = 0; k < K; ++k) {
        const Block& b = model.blocks_[k];
        Eigen::Map<const RowMatrix> Yold(x_old.data() + off, b.n, old_rank[k]);
        model.Y(x, k).leftCols(old_rank[k]) = Yold;
        off += b.n * old_rank[k];
      }
    }
    Eigen::VectorXd dir = Eigen::VectorXd::Zero(model.num_vars());
    for (int k = 0; k < K; ++k) {
      if (!escape[k]) continue;
      const Block& b = model.blocks_[k];
      Eigen::Map<RowMatrix> D(dir.data() + b.offset, b.n, b.rank);
      if (b.diagonal) {
        D.col(0) = cert.vectors[k];
      } else if (b.rank == old_rank[k]) {
        Eigen::JacobiSVD<Eigen::MatrixXd> svd(Eigen::MatrixXd(model.Y(x, k)),
                                              Eigen::ComputeFullV);
        D = cert.vectors[k] * svd.matrixV().col(b.rank - 1).transpose();
      } else {
        D.col(b.rank - 1) = cert.vectors[k];
      }
    }
    Eigen::VectorXd g, res2;
    // A large penalty makes the escape step tiny (the penalty grows like
    // sigma alpha^4 against the alpha^2 lambda_min decrease): restart the
    // level with the initial penalty; the multipliers carry over.
    sigma = std::min(sigma, initial_sigma);
    const double f0 = model.Evaluate(x, y, sigma, nullptr, &res2);
    double alpha = 1.0;
    Eigen::VectorXd xt;
    for (int ls = 0; ls < 40; ++ls, alpha *= 0.5) {
      xt = x + alpha * dir;
      model.Retract(&xt);
      if (model.Evaluate(xt, y, sigma, nullptr, &res2) < f0) break;
    }
    if (options.verbosity >= 2)
      LOG(INFO) << "  escape: alpha " << alpha << " L " << f0 << " -> "
                << model.Evaluate(xt, y, sigma, nullptr, &res2);
    x = xt;
    grad_tol_level = options.gradient_tolerance;
    trust_region.ResetRadius();
    kkt_next_try = options.kkt_newton_infeasibility;
    early_hits = 0;
  }

  // Results in user units.
  const double cs = model.c_scale_, sn = model.sense_;
  if (cert.lambda_min.empty()) {
    const Clock::time_point tc = Clock::now();
    cert = ComputeCertificate(model, x, y, eig_options);
    certificate_time += Seconds(tc, Clock::now());
    double obj;
    model.Forward(x, &obj, &residual);
    residual -= model.b_;
    primal = obj;
    infeas = user_infeasibility(residual);
  }
  summary->termination_type = termination;
  summary->message = message;
  summary->primal_objective = primal * cs * sn;
  summary->dual_bound = cert.dual_bound * cs * sn;
  summary->relative_gap =
      std::isfinite(cert.dual_bound)
          ? std::fabs(summary->primal_objective - summary->dual_bound) /
                (1.0 + std::fabs(summary->primal_objective) +
                 std::fabs(summary->dual_bound))
          : std::numeric_limits<double>::infinity();
  summary->primal_infeasibility = infeas;
  summary->min_eigenvalues.clear();
  for (double l : cert.lambda_min) summary->min_eigenvalues.push_back(l * cs);
  summary->trace_bound = cert.trace_bound;
  summary->final_ranks.clear();
  for (const Block& b : model.blocks_) summary->final_ranks.push_back(b.rank);
  summary->certificate_time_seconds = certificate_time;

  // Solution in user units.
  solution->factors.resize(K);
  for (int k = 0; k < K; ++k) {
    solution->factors[k] = model.Y(x, k);
    const std::vector<double>& vs = model.blocks_[k].var_scale;
    for (size_t j = 0; j < vs.size(); ++j)
      solution->factors[k].row(j) *= std::sqrt(vs[j]);
  }
  solution->y = Eigen::VectorXd::Zero(m);
  for (int j = 0; j < model.num_alm(); ++j) {
    solution->y(model.alm_user_[j]) = sn * y(j) * cs / model.alm_scale_[j];
  }
  auto lambdas = GroupMultipliers(model, x, y);
  if (zero_group_multipliers) {
    for (auto& per_block : lambdas)
      for (Eigen::MatrixXd& L : per_block) L.setZero();
  }
  solution->subblock_multipliers.assign(problem.identity_subblocks().size(),
                                        Eigen::MatrixXd());
  for (int k = 0; k < K; ++k) {
    const Block& b = model.blocks_[k];
    for (size_t gi = 0; gi < b.groups.size(); ++gi) {
      const Group& g = b.groups[gi];
      const Eigen::MatrixXd L = sn * cs * lambdas[k][gi];
      if (g.subblock >= 0) {
        solution->subblock_multipliers[g.subblock] = L;
      } else if (!g.entries.empty()) {
        for (const Group::Entry& en : g.entries)
          solution->y(en.constraint) = L(en.u, en.v) / en.coefficient;
      } else {
        solution->y(g.user_constraint) = L(0, 0) / g.coefficient;
      }
    }
  }
  solution->penalty = sigma;
  summary->total_time_seconds = Seconds(t0, Clock::now());
}

std::string Solver::Summary::BriefReport() const {
  std::ostringstream os;
  os << std::setprecision(10)
     << "sdp::Solver: " << TerminationTypeToString(termination_type)
     << ", objective " << primal_objective << ", bound " << dual_bound
     << ", gap " << std::setprecision(3) << relative_gap << ", infeasibility "
     << primal_infeasibility << ", ranks " << FormatRanks(final_ranks) << ", "
     << inner_iterations << " iterations, " << std::setprecision(4)
     << total_time_seconds * 1e3 << " ms";
  return os.str();
}

std::string Solver::Summary::FullReport() const {
  std::ostringstream os;
  os << std::setprecision(12);
  os << "sdp::Solver report\n";
  os << "  sense                 " << SenseToString(sense) << "\n";
  os << "  blocks                " << num_blocks << "\n";
  os << "  constraints           " << num_constraints << " ("
     << num_manifold_constraints << " on the manifold)\n";
  os << "  warm started          " << (warm_started ? "yes" : "no") << "\n";
  os << "  primal objective      " << primal_objective << "\n";
  os << "  dual bound            " << dual_bound << "\n";
  os << "  relative gap          " << relative_gap << "\n";
  os << "  primal infeasibility  " << primal_infeasibility << "\n";
  os << "  trace bound           " << trace_bound << "\n";
  os << "  lambda_min(S_k)      ";
  for (double l : min_eigenvalues) os << " " << l;
  os << "\n  final ranks           " << FormatRanks(final_ranks) << "\n";
  os << "  outer iterations      " << outer_iterations << "\n";
  os << "  inner iterations      " << inner_iterations << "\n";
  os << "  time (ms)             " << total_time_seconds * 1e3
     << " (certificate " << certificate_time_seconds * 1e3 << ")\n";
  os << "  staircase levels      " << levels.size() << "\n";
  for (size_t i = 0; i < levels.size(); ++i) {
    const LevelSummary& l = levels[i];
    os << "    level " << i << ": ranks " << FormatRanks(l.ranks) << ", primal "
       << l.primal_objective << ", dual " << l.dual_bound << ", infeas "
       << l.infeasibility << ", lambda_min " << l.min_eigenvalue << ", outer "
       << l.outer_iterations << ", inner " << l.inner_iterations << ", "
       << l.time_seconds * 1e3 << " ms\n";
  }
  os << "  termination           " << TerminationTypeToString(termination_type)
     << " (" << message << ")\n";
  return os.str();
}

bool Solver::Summary::IsSolutionUsable() const {
  return termination_type == TerminationType::kConvergence ||
         termination_type == TerminationType::kNoConvergence;
}

}  // namespace sdp
}  // namespace ceres_ik
