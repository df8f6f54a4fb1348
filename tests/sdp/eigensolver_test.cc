#include "sdp/eigensolver.h"

#include <Eigen/Eigenvalues>
#include <random>
#include <vector>

#include "gtest/gtest.h"

namespace ceres_ik {
namespace sdp {
namespace {

// Random sparse symmetric matrix with about `per_row` entries per row.
Eigen::SparseMatrix<double> RandomSymmetric(int n, int per_row, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> col(0, n - 1);
  std::normal_distribution<double> val(0.0, 1.0);
  std::vector<Eigen::Triplet<double>> t;
  for (int i = 0; i < n; ++i) {
    t.emplace_back(i, i, val(rng));
    for (int k = 0; k < per_row; ++k) {
      const int j = col(rng);
      const double v = val(rng);
      t.emplace_back(i, j, v);
      t.emplace_back(j, i, v);
    }
  }
  Eigen::SparseMatrix<double> S(n, n);
  S.setFromTriplets(t.begin(), t.end());
  return S;
}

double DenseMin(const Eigen::SparseMatrix<double>& S) {
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(Eigen::MatrixXd(S))
      .eigenvalues()(0);
}

// The dense path only suffers round-off of an O(n^3) symmetric QR.
constexpr double kDenseTolerance = 1e-10;
// The Lanczos path returns a verified value shifted down by at most
// delta = max(1e-9 * rho, residual); rho is O(10) here.
constexpr double kLanczosTolerance = 1e-6;

TEST(MinEigenpair, DenseMatchesEigen) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const Eigen::SparseMatrix<double> S = RandomSymmetric(30, 3, seed);
    MinEigenOptions options;
    const MinEigenResult r = MinEigenpair(S, options);
    EXPECT_TRUE(r.used_dense);
    EXPECT_NEAR(r.value, DenseMin(S), kDenseTolerance);
    EXPECT_NEAR((S * r.vector - r.value * r.vector).norm(), 0.0, 1e-8);
  }
}

// MinEigenOptions::vector_below: the dense solver returns the value alone
// above it (the solver needs the vector only for a saddle escape) and the
// full pair below it.
TEST(MinEigenpair, DenseVectorOnlyBelowThreshold) {
  const Eigen::SparseMatrix<double> S = RandomSymmetric(50, 3, 7);
  const double lmin = DenseMin(S);
  MinEigenOptions opts;
  opts.vector_below = lmin - 1.0;
  const MinEigenResult above = MinEigenpair(S, opts);
  EXPECT_TRUE(above.used_dense);
  EXPECT_NEAR(above.value, lmin, kDenseTolerance);
  EXPECT_EQ(above.vector.size(), 0);
  opts.vector_below = lmin + 1.0;
  const MinEigenResult below = MinEigenpair(S, opts);
  EXPECT_NEAR(below.value, lmin, kDenseTolerance);
  ASSERT_EQ(below.vector.size(), 50);
  EXPECT_NEAR(below.vector.norm(), 1.0, 1e-12);
  EXPECT_LT((S * below.vector - lmin * below.vector).norm(), 1e-9);
}

TEST(MinEigenpair, LanczosMatchesDenseAndIsALowerValue) {
  for (unsigned seed = 1; seed <= 3; ++seed) {
    const Eigen::SparseMatrix<double> S = RandomSymmetric(300, 4, seed);
    MinEigenOptions options;
    options.dense_max_size = 100;
    const MinEigenResult r = MinEigenpair(S, options);
    const double exact = DenseMin(S);
    EXPECT_NEAR(r.value, exact, kLanczosTolerance);
    // Verified: never above the true minimum (up to round-off).
    EXPECT_LE(r.value, exact + kDenseTolerance);
  }
}

TEST(MinEigenpair, PsdMatrixWithZeroEigenvalues) {
  // S = B B^T with B 200 x 5: 195 zero eigenvalues at the bottom, as in a
  // certificate S with S Y = 0.
  std::mt19937 rng(7);
  std::normal_distribution<double> val(0.0, 1.0);
  Eigen::MatrixXd B(200, 5);
  for (int i = 0; i < B.rows(); ++i)
    for (int j = 0; j < B.cols(); ++j) B(i, j) = val(rng);
  const Eigen::MatrixXd dense = B * B.transpose();
  const Eigen::SparseMatrix<double> S = dense.sparseView();
  MinEigenOptions options;
  const MinEigenResult r = MinEigenpair(S, options);
  EXPECT_NEAR(r.value, 0.0, 1e-5);
  EXPECT_LE(r.value, kDenseTolerance);
}

TEST(GershgorinUpperBound, BoundsLargestEigenvalue) {
  const Eigen::SparseMatrix<double> S = RandomSymmetric(40, 3, 11);
  const double lmax =
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(Eigen::MatrixXd(S))
          .eigenvalues()
          .maxCoeff();
  EXPECT_GE(GershgorinUpperBound(S), lmax - kDenseTolerance);
}

}  // namespace
}  // namespace sdp
}  // namespace ceres_ik
