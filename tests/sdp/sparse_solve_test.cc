#include "sdp/internal/sparse_solve.h"

#include <Eigen/Dense>
#include <Eigen/SparseCholesky>
#include <random>
#include <vector>

#include "gtest/gtest.h"

namespace ceres_ik {
namespace sdp {
namespace internal {
namespace {

// A random sparse symmetric positive definite n x n matrix (lower triangle),
// diagonally dominant, with about `density` of its off-diagonal entries.
Eigen::SparseMatrix<double> RandomSpd(int n, double density, int seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), coin(0.0, 1.0);
  std::vector<Eigen::Triplet<double>> trip;
  Eigen::VectorXd row_sum = Eigen::VectorXd::Zero(n);
  for (int j = 0; j < n; ++j) {
    for (int i = j + 1; i < n; ++i) {
      if (coin(rng) >= density) continue;
      const double v = u(rng);
      trip.emplace_back(i, j, v);
      row_sum(i) += std::abs(v);
      row_sum(j) += std::abs(v);
    }
  }
  for (int i = 0; i < n; ++i) trip.emplace_back(i, i, 1.0 + row_sum(i));
  Eigen::SparseMatrix<double> a(n, n);
  a.setFromTriplets(trip.begin(), trip.end());
  return a;
}

// The solves of sparse_solve.h against Eigen's on the same factors: the
// forward solve does Eigen's operations (bit for bit), the transposed one
// sums in another order (round-off).
TEST(SparseSolve, LltFactorMatchesEigen) {
  for (int seed = 1; seed <= 4; ++seed) {
    const int n = 30 + 20 * seed;
    const Eigen::SparseMatrix<double> a = RandomSpd(n, 0.1, seed);
    Eigen::SimplicialLLT<Eigen::SparseMatrix<double>> llt(a);
    ASSERT_EQ(llt.info(), Eigen::Success);
    const auto& L = llt.matrixL().nestedExpression();
    const Eigen::VectorXd b = Eigen::VectorXd::Random(n);
    Eigen::VectorXd forward = b, eigen_forward = b;
    FactorLowerSolve(L, false, forward.data());
    llt.matrixL().solveInPlace(eigen_forward);
    EXPECT_EQ(forward, eigen_forward);
    Eigen::VectorXd back = b, eigen_back = b, in_order = b;
    FactorLowerTransposeSolve(L, false, back.data());
    llt.matrixU().solveInPlace(eigen_back);
    EXPECT_LE((back - eigen_back).norm(), 1e-12 * eigen_back.norm());
    FactorLowerTransposeSolve(L, false, in_order.data(), false);
    EXPECT_EQ(in_order, eigen_back);
    // The whole solve, permutation included, against a dense solve of A.
    const auto& perm = llt.permutationP().indices();
    Eigen::VectorXd u(n), x(n);
    for (int i = 0; i < n; ++i) u(perm(i)) = b(i);
    FactorLowerSolve(L, false, u.data());
    FactorLowerTransposeSolve(L, false, u.data());
    for (int i = 0; i < n; ++i) x(i) = u(perm(i));
    const Eigen::MatrixXd dense =
        Eigen::MatrixXd(a).selfadjointView<Eigen::Lower>();
    EXPECT_LE((dense * x - b).norm(), 1e-12 * b.norm());
  }
}

TEST(SparseSolve, LdltFactorMatchesEigen) {
  for (int seed = 1; seed <= 4; ++seed) {
    const int n = 25 + 25 * seed;
    const Eigen::SparseMatrix<double> a = RandomSpd(n, 0.15, 10 + seed);
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(a);
    ASSERT_EQ(ldlt.info(), Eigen::Success);
    const auto& L = ldlt.matrixL().nestedExpression();
    const Eigen::VectorXd b = Eigen::VectorXd::Random(n);
    Eigen::VectorXd forward = b, eigen_forward = b;
    FactorLowerSolve(L, true, forward.data());
    ldlt.matrixL().solveInPlace(eigen_forward);
    EXPECT_EQ(forward, eigen_forward);
    Eigen::VectorXd back = b, eigen_back = b, in_order = b;
    FactorLowerTransposeSolve(L, true, back.data());
    ldlt.matrixU().solveInPlace(eigen_back);
    EXPECT_LE((back - eigen_back).norm(), 1e-12 * eigen_back.norm());
    FactorLowerTransposeSolve(L, true, in_order.data(), false);
    EXPECT_EQ(in_order, eigen_back);
    // Zero entries of the right side (the forward solve skips them).
    Eigen::VectorXd sparse_b = Eigen::VectorXd::Zero(n);
    sparse_b(n / 2) = 1.0;
    Eigen::VectorXd s = sparse_b, eigen_s = sparse_b;
    FactorLowerSolve(L, true, s.data());
    ldlt.matrixL().solveInPlace(eigen_s);
    EXPECT_EQ(s, eigen_s);
  }
}

}  // namespace
}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik
