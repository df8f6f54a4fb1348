#include "sdp/internal/dense_cholesky.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/LU>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include "gtest/gtest.h"

namespace ceres_ik {
namespace sdp {
namespace internal {
// gtest's name for a parameter in failure messages.
void PrintTo(SimdPath path, std::ostream* os) { *os << SimdPathName(path); }

namespace {

// Sizes around the vector widths (8, 16), the column blocks (4, 8), the
// row tiles (16, 32) and Eigen's blocked threshold (32), and theta2's m.
const std::vector<int> kSizes = {1,  2,  3,  7,  8,  9,   15,  16,  17, 31,
                                 32, 33, 47, 64, 65, 100, 136, 257, 497};

// A random SPD matrix with eigenvalues in about [1, 2] (well conditioned in
// float): B B^T / (4 m) + I for a Gaussian m x m B (B B^T / m has its
// spectrum in [0, 4]), so the off-diagonal entries are ~1 / (2 sqrt(m)).
Eigen::MatrixXd RandomSpd(int m, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd b(m, m);
  for (int j = 0; j < m; ++j)
    for (int i = 0; i < m; ++i) b(i, j) = g(rng);
  Eigen::MatrixXd a = b * b.transpose() / (4.0 * m);
  a.diagonal().array() += 1.0;
  return a;
}

// The lower triangle of a, rounded to float; the strict upper triangle of
// the storage is left as it was (it is scratch).
void Fill(const Eigen::MatrixXd& a, DenseCholeskyF* chol) {
  const int m = static_cast<int>(a.rows());
  chol->SetZero(m);
  for (int j = 0; j < m; ++j)
    for (int i = j; i < m; ++i) (*chol)(i, j) = static_cast<float>(a(i, j));
}

class DenseCholeskyTest : public ::testing::TestWithParam<SimdPath> {
 protected:
  void SetUp() override {
    if (!SimdPathSupported(GetParam()))
      GTEST_SKIP() << "this CPU has no " << SimdPathName(GetParam());
  }
};

// L against the double factor of the float-rounded matrix, and the solve
// against the double solve, relative to their norms: the float rounding of
// a factorisation with condition number <= 2 (observed up to 7e-8 for L and
// 4e-7 for the solve, Eigen's and the wide paths alike; a 1e-4 error in one
// kernel's update, or an index error, is far above the tolerances).
TEST_P(DenseCholeskyTest, MatchesEigenOnRandomSpdMatrices) {
  DenseCholeskyF chol(GetParam());
  ASSERT_EQ(chol.path(), GetParam());
  for (int m : kSizes) {
    SCOPED_TRACE("m = " + std::to_string(m));
    const Eigen::MatrixXd a = RandomSpd(m, 100 + m);
    Fill(a, &chol);
    ASSERT_TRUE(chol.Factorize());
    const Eigen::MatrixXd af =
        a.cast<float>().cast<double>().triangularView<Eigen::Lower>();
    const Eigen::LLT<Eigen::MatrixXd> exact(af);
    ASSERT_EQ(exact.info(), Eigen::Success);
    const Eigen::MatrixXd l_exact = exact.matrixL();
    Eigen::MatrixXd l = Eigen::MatrixXd::Zero(m, m);
    for (int j = 0; j < m; ++j)
      for (int i = j; i < m; ++i) l(i, j) = chol(i, j);
    EXPECT_LE((l - l_exact).norm(), 5e-7 * l_exact.norm());

    std::mt19937 rng(m);
    std::normal_distribution<double> g(0.0, 1.0);
    Eigen::VectorXd b(m);
    for (int i = 0; i < m; ++i) b(i) = g(rng);
    Eigen::VectorXf x = b.cast<float>();
    chol.SolveInPlace(x.data());
    const Eigen::VectorXd x_exact = exact.solve(b.cast<float>().cast<double>());
    EXPECT_LE((x.cast<double>() - x_exact).norm(), 3e-6 * x_exact.norm());
    // Solving again with the same factor gives the same result (the solve
    // leaves the factor and its padding as they were).
    Eigen::VectorXf y = b.cast<float>();
    chol.SolveInPlace(y.data());
    EXPECT_EQ(x, y);
  }
}

// A new matrix of the same size in storage that held a factor (the strict
// upper triangle and the padding as the last Factorize left them), and a
// size change.
TEST_P(DenseCholeskyTest, ReusesItsStorage) {
  DenseCholeskyF chol(GetParam());
  for (int m : {100, 100, 33, 100, 1}) {
    for (unsigned seed : {1u, 2u}) {
      SCOPED_TRACE("m = " + std::to_string(m));
      const Eigen::MatrixXd a = RandomSpd(m, seed);
      Fill(a, &chol);
      ASSERT_TRUE(chol.Factorize());
      Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(m, -1.0, 1.0);
      Eigen::VectorXf x = b.cast<float>();
      chol.SolveInPlace(x.data());
      // Residual of the solve with the original matrix.
      EXPECT_LE((a * x.cast<double>() - b).norm(), 1e-5 * b.norm());
    }
  }
}

// The failure FactorizeDense relies on (it then factorises in double): a
// matrix that is not positive definite, with the first non-positive pivot
// at the first, a middle and the last column (the last is in the padded
// wide paths' last column block), a zero matrix, and non-finite entries.
TEST_P(DenseCholeskyTest, DetectsMatricesThatAreNotPositiveDefinite) {
  DenseCholeskyF chol(GetParam());
  for (int m : {1, 7, 16, 17, 100, 497}) {
    SCOPED_TRACE("m = " + std::to_string(m));
    const Eigen::MatrixXd spd = RandomSpd(m, 7);
    for (int k : {0, m / 2, m - 1}) {
      SCOPED_TRACE("k = " + std::to_string(k));
      // The Schur complement at k is spd(k, k) - s with s >= 0; lowering
      // spd(k, k) by that plus 1e-2 makes pivot k -1e-2 (well above float
      // round-off), and the leading k x k block stays positive definite.
      Eigen::MatrixXd a = spd;
      const Eigen::LLT<Eigen::MatrixXd> lead(a.topLeftCorner(k, k));
      const Eigen::VectorXd v = a.block(0, k, k, 1);
      const double schur = k == 0 ? a(0, 0) : a(k, k) - v.dot(lead.solve(v));
      a(k, k) -= schur + 1e-2;
      Fill(a, &chol);
      EXPECT_FALSE(chol.Factorize());
      // Lowered by less than 1 / (A^{-1})_kk (positive definite, pivot k
      // ~1e-2 or larger): factorises.
      a = spd;
      a(k, k) -= 1.0 / spd.inverse()(k, k) - 1e-2;
      Fill(a, &chol);
      EXPECT_TRUE(chol.Factorize());
    }
    Fill(Eigen::MatrixXd::Zero(m, m), &chol);
    EXPECT_FALSE(chol.Factorize());
    // Eigen's pivot test (x <= 0) lets a NaN through; the default path is
    // Eigen's code, so only the wide paths are held to it.
    if (GetParam() != SimdPath::kDefault) {
      for (double bad : {std::numeric_limits<double>::quiet_NaN(),
                         std::numeric_limits<double>::infinity(), 1e39}) {
        Eigen::MatrixXd a = spd;
        a(m - 1, m / 3) = bad;
        Fill(a, &chol);
        EXPECT_FALSE(chol.Factorize()) << bad;
        a = spd;
        a(m / 2, m / 2) = bad;
        Fill(a, &chol);
        EXPECT_FALSE(chol.Factorize()) << bad;
      }
    }
    // Usable again after a failure.
    Fill(spd, &chol);
    EXPECT_TRUE(chol.Factorize());
    Eigen::VectorXf x = Eigen::VectorXf::Ones(m);
    chol.SolveInPlace(x.data());
    EXPECT_LE((spd * x.cast<double>() - Eigen::VectorXd::Ones(m)).norm(),
              1e-5 * std::sqrt(m));
  }
}

INSTANTIATE_TEST_SUITE_P(Paths, DenseCholeskyTest,
                         ::testing::Values(SimdPath::kDefault, SimdPath::kAvx2,
                                           SimdPath::kAvx512),
                         [](const ::testing::TestParamInfo<SimdPath>& info) {
                           return std::string(SimdPathName(info.param));
                         });

// The default path is Eigen's LLT<MatrixXf> on the same floats, bit for bit
// (FactorizeDense and Apply then give what they gave before the wide paths
// existed, on a CPU without AVX2).
TEST(DenseCholesky, DefaultPathIsEigensLltBitForBit) {
  DenseCholeskyF chol(SimdPath::kDefault);
  for (int m : kSizes) {
    SCOPED_TRACE("m = " + std::to_string(m));
    const Eigen::MatrixXd a = RandomSpd(m, 3 * m);
    Fill(a, &chol);
    ASSERT_TRUE(chol.Factorize());
    const Eigen::LLT<Eigen::MatrixXf> eigen(a.cast<float>());
    const Eigen::MatrixXf l = eigen.matrixL();
    int differ = 0;
    for (int j = 0; j < m; ++j)
      for (int i = j; i < m; ++i) differ += chol(i, j) != l(i, j);
    EXPECT_EQ(differ, 0);
    Eigen::VectorXf x = Eigen::VectorXf::LinSpaced(m, -2.0f, 3.0f);
    Eigen::VectorXf y = x;
    chol.SolveInPlace(x.data());
    eigen.solveInPlace(y);
    EXPECT_EQ(x, y);
  }
}

// The wide paths are what runs where the CPU has them (not silently the
// default), and they round differently from Eigen's 4-wide code on a
// theta2-sized matrix (so the tests above exercised another code path).
TEST(DenseCholesky, BestPathIsTheWidestSupported) {
  const SimdPath best = BestSimdPath();
  EXPECT_TRUE(SimdPathSupported(best));
  if (std::getenv("CERES_IK_SDP_SIMD") == nullptr) {
    if (SimdPathSupported(SimdPath::kAvx512)) {
      EXPECT_EQ(best, SimdPath::kAvx512);
    } else if (SimdPathSupported(SimdPath::kAvx2)) {
      EXPECT_EQ(best, SimdPath::kAvx2);
    }
  }
  const Eigen::MatrixXd a = RandomSpd(497, 5);
  const Eigen::LLT<Eigen::MatrixXf> eigen(a.cast<float>());
  const Eigen::MatrixXf l = eigen.matrixL();
  for (SimdPath path : {SimdPath::kAvx2, SimdPath::kAvx512}) {
    if (!SimdPathSupported(path)) continue;
    DenseCholeskyF chol(path);
    Fill(a, &chol);
    ASSERT_TRUE(chol.Factorize());
    int differ = 0;
    for (int j = 0; j < 497; ++j)
      for (int i = j; i < 497; ++i) differ += chol(i, j) != l(i, j);
    EXPECT_GT(differ, 0) << SimdPathName(path);
  }
}

}  // namespace
}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik
