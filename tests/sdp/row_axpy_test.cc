#include "sdp/internal/row_axpy.h"

#include <Eigen/Core>
#include <random>

#include "gtest/gtest.h"

namespace ceres_ik {
namespace sdp {
namespace internal {
namespace {

// The fixed-size kernels give Eigen's dynamic-size results bit for bit (the
// solver's paths must not change), on rows of a row-major matrix at every
// offset (alignments) and every length up to past kMaxFixedRow.
TEST(RowKernels, BitForBitEigen) {
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int n = 1; n <= kMaxFixedRow + 8; ++n) {
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> A(
        5, n + 1),
        B(5, n + 1);
    for (int i = 0; i < A.size(); ++i) A.data()[i] = g(rng) * 1e3;
    for (int i = 0; i < B.size(); ++i) B.data()[i] = g(rng);
    for (int r = 0; r < 5; ++r) {
      for (int off = 0; off < 2; ++off) {
        const double* x = A.data() + r * (n + 1) + off;
        const double* y = B.data() + ((r + 2) % 5) * (n + 1) + (1 - off);
        const double eigen = Eigen::Map<const Eigen::VectorXd>(x, n).dot(
            Eigen::Map<const Eigen::VectorXd>(y, n));
        EXPECT_EQ(RowDot(x, y, n), eigen) << "n " << n;
        const double a = g(rng);
        Eigen::VectorXd z = Eigen::Map<const Eigen::VectorXd>(y, n);
        Eigen::VectorXd z_eigen = z;
        z_eigen += a * Eigen::Map<const Eigen::VectorXd>(x, n);
        RowAxpy(a, x, z.data(), n);
        EXPECT_EQ(z, z_eigen) << "n " << n;
      }
    }
  }
}

}  // namespace
}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik
