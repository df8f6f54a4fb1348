#include "sdp/internal/row_axpy.h"

#include <Eigen/Core>
#include <cmath>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "gtest/gtest.h"

namespace ceres_ik {
namespace sdp {
namespace internal {
namespace {

// RowDot repeats the summation order of Eigen's dot with 2-wide packets
// (SSE2, the x86-64 baseline the project builds for).
constexpr bool kTwoWidePackets =
    Eigen::internal::packet_traits<double>::size == 2;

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
        if (kTwoWidePackets) {
          EXPECT_EQ(RowDot(x, y, n), eigen) << "n " << n;
          for (const RowKernels* k : {&kBaselineRowKernels, Avx2RowKernels()}) {
            if (k == nullptr || n > kMaxFixedRow) continue;
            EXPECT_EQ(k->dot[n - 1](x, y), eigen) << k->name << " n " << n;
          }
        } else {
          // Wider packets (e.g. an AVX build) sum in another order: the
          // kernels are then exact up to round-off, not bit for bit.
          double scale = 0.0;
          for (int i = 0; i < n; ++i) scale += std::fabs(x[i] * y[i]);
          EXPECT_NEAR(RowDot(x, y, n), eigen, 1e-14 * scale) << "n " << n;
        }
        const double a = g(rng);
        Eigen::VectorXd z = Eigen::Map<const Eigen::VectorXd>(y, n);
        Eigen::VectorXd z_eigen = z;
        z_eigen += a * Eigen::Map<const Eigen::VectorXd>(x, n);
        RowAxpy(a, x, z.data(), n);
        EXPECT_EQ(z, z_eigen) << "n " << n;
        for (const RowKernels* k : {&kBaselineRowKernels, Avx2RowKernels()}) {
          if (k == nullptr || n > kMaxFixedRow) continue;
          Eigen::VectorXd w = Eigen::Map<const Eigen::VectorXd>(y, n);
          k->axpy[n - 1](a, x, w.data());
          EXPECT_EQ(w, z_eigen) << k->name << " n " << n;
        }
      }
    }
  }
}

// The gather of a row (o += sum_k c[pos[k]] z_{partner[k]}, zero
// coefficients skipped) is bit for bit the term-by-term axpys it replaces,
// in both kernel sets, for every row length, with repeated partners and
// zero coefficients.
TEST(RowKernels, GatherIsTheTermByTermAxpys) {
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_int_distribution<int> row(0, 6);
  for (int n = 1; n <= kMaxFixedRow; ++n) {
    Eigen::VectorXd z(7 * n);
    for (int i = 0; i < z.size(); ++i) z(i) = g(rng) * 1e2;
    for (int count : {1, 2, 5, 13}) {
      std::vector<double> c(count + 3);
      for (double& v : c) v = g(rng);
      c[1] = 0.0;  // skipped, as the scatter skipped zero coefficients
      std::vector<int> pos(count), partner(count);
      for (int k = 0; k < count; ++k) {
        pos[k] = (k * 5 + 1) % static_cast<int>(c.size());
        partner[k] = row(rng);
      }
      Eigen::VectorXd o0(n);
      for (int i = 0; i < n; ++i) o0(i) = g(rng);
      Eigen::VectorXd expected = o0;
      for (int k = 0; k < count; ++k) {
        if (c[pos[k]] == 0.0) continue;
        Eigen::Map<Eigen::VectorXd>(expected.data(), n) +=
            c[pos[k]] *
            Eigen::Map<const Eigen::VectorXd>(z.data() + partner[k] * n, n);
      }
      for (const RowKernels* k : {&kBaselineRowKernels, Avx2RowKernels()}) {
        if (k == nullptr) continue;
        Eigen::VectorXd o = o0;
        k->gather[n - 1](c.data(), pos.data(), partner.data(), n, count,
                         z.data(), o.data());
        EXPECT_EQ(o, expected) << k->name << " n " << n << " count " << count;
      }
    }
  }
}

// Where the CPU has AVX2 the solver uses the 4-wide kernels (unless
// CERES_IK_SDP_SIMD=default); the test above compares them too.
TEST(RowKernels, Avx2SelectedWhereAvailable) {
  const RowKernels* avx2 = Avx2RowKernels();
  if (avx2 == nullptr) {
    GTEST_SKIP() << "no AVX2 on this CPU or compiler: only the baseline "
                    "kernels are tested";
  }
  const char* cap = std::getenv("CERES_IK_SDP_SIMD");
  const bool baseline = cap != nullptr && std::string(cap) == "default";
  EXPECT_EQ(active_row_kernels, baseline ? &kBaselineRowKernels : avx2);
}

}  // namespace
}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik
