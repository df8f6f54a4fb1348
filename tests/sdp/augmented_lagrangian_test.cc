// Model's evaluation functions (sdp/internal/augmented_lagrangian.cc)
// against dense computations from the block's position list, with and
// without the low-rank objective path (Block::cu, cs).
#include <Eigen/Dense>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "gtest/gtest.h"
#include "sdp/internal/model.h"
#include "sdp/problem.h"
#include "tests/sdp/theta_problem.h"

namespace ceres_ik {
namespace sdp {
namespace internal {
namespace {

// Sums of O(1) products of n <= 12 terms.
constexpr double kTolerance = 1e-13;

// Lovasz theta of the n-cycle with chords (0, 3), (2, 5): C = J (rank one,
// dense), trace X = 1 on the manifold, X_ij = 0 for the edges in the ALM.
Problem ChordedCycleTheta(int n) {
  std::vector<std::pair<int, int>> edges = {{0, 3}, {2, 5}};
  for (int i = 0; i < n; ++i) edges.emplace_back(i, (i + 1) % n);
  return ThetaProblem(n, edges);
}

// Same constraints, C with random entries (full rank).
Problem RandomObjectiveProblem(int n) {
  Problem p = ChordedCycleTheta(n);
  Problem q;
  q.set_sense(Sense::kMaximize);
  q.AddPsdBlock(n);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < n; ++i)
    for (int j = i; j < n; ++j) q.AddObjectiveEntry(0, i, j, u(rng));
  for (int c = 0; c < p.num_constraints(); ++c) {
    const int k = q.AddConstraint(p.rhs(c));
    for (const Triplet& t : p.constraint_entries(c))
      q.AddConstraintEntry(k, t.block, t.row, t.col, t.value);
  }
  return q;
}

// Dense S = C - sum_i lambda_i A_i of block 0 from its positions.
Eigen::MatrixXd DenseSlack(const Block& b, const Eigen::VectorXd& lambda) {
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(b.n, b.n);
  for (size_t p = 0; p < b.prow.size(); ++p) {
    double c = b.pc[p];
    for (int q = b.pstart[p]; q < b.pstart[p + 1]; ++q)
      c -= lambda(b.cidx[q]) * b.cval[q];
    S(b.prow[p], b.pcol[p]) = c;
    S(b.pcol[p], b.prow[p]) = c;
  }
  return S;
}

void CheckAgainstDense(const Problem& problem, bool expect_low_rank) {
  Model model;
  std::string error;
  ASSERT_TRUE(model.Build(problem, true, &error)) << error;
  const Block& b = model.block(0);
  EXPECT_EQ(b.low_rank_c(), expect_low_rank);
  if (expect_low_rank) EXPECT_EQ(b.cs.size(), 1);
  model.set_rank(0, 3);
  model.Layout();
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::VectorXd x(model.num_vars()), u(model.num_vars()),
      lambda(model.num_alm());
  for (int i = 0; i < x.size(); ++i) x(i) = g(rng);
  for (int i = 0; i < u.size(); ++i) u(i) = g(rng);
  for (int i = 0; i < lambda.size(); ++i) lambda(i) = g(rng);
  const Eigen::MatrixXd Y = model.Y(x, 0);
  const Eigen::MatrixXd U = model.Y(u, 0);
  const Eigen::MatrixXd C = DenseSlack(b, Eigen::VectorXd::Zero(lambda.size()));
  const Eigen::MatrixXd S = DenseSlack(b, lambda);

  double obj;
  Eigen::VectorXd ax;
  model.Forward(x, &obj, &ax);
  EXPECT_NEAR(obj, (C * Y * Y.transpose()).trace(), kTolerance);
  for (int j = 0; j < model.num_alm(); ++j) {
    // <A_j, X> = <C - S_j, X> with S_j the slack of lambda = e_j.
    const Eigen::MatrixXd Aj =
        C - DenseSlack(b, Eigen::VectorXd::Unit(lambda.size(), j));
    EXPECT_NEAR(ax(j), (Aj * Y * Y.transpose()).trace(), kTolerance);
  }

  Eigen::VectorXd grad = Eigen::VectorXd::Zero(model.num_vars());
  model.Backward(x, lambda, &grad);
  EXPECT_LE((model.Y(grad, 0) - 2.0 * S * Y).cwiseAbs().maxCoeff(), kTolerance);

  std::vector<std::vector<double>> coef;
  model.Coefficients(lambda, &coef, true);
  Eigen::VectorXd out = Eigen::VectorXd::Zero(model.num_vars());
  model.ApplyCoefficients(coef, u, &out);
  EXPECT_LE((model.Y(out, 0) - 2.0 * S * U).cwiseAbs().maxCoeff(), kTolerance);
}

TEST(AugmentedLagrangian, LowRankObjectiveMatchesDense) {
  CheckAgainstDense(ChordedCycleTheta(12), true);
}

TEST(AugmentedLagrangian, FullRankObjectiveMatchesDense) {
  CheckAgainstDense(RandomObjectiveProblem(12), false);
}

}  // namespace
}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik
