// y += a x for the short rows of the factors (length r, the rank) and the
// segments of the preconditioner's J_t. Eigen's dynamic-size axpy peels for
// alignment and runs a generic loop, which at r ~ 5-30 costs about as much
// as the arithmetic; a fixed-size axpy for each r up to kMaxFixedRow (picked
// from a table) is straight-line packet code. Each element is a*x + y as
// in Eigen's expression (no reassociation), so the results are bit for bit
// those of `y_row += a * x_row` and no solver path changes
// (docs/sdp_solver.md Sec. 7.11).
#ifndef CERES_IK_SDP_INTERNAL_ROW_AXPY_H_
#define CERES_IK_SDP_INTERNAL_ROW_AXPY_H_

#include <Eigen/Core>
#include <array>
#include <utility>
#include <vector>

namespace ceres_ik {
namespace sdp {
namespace internal {

constexpr int kMaxFixedRow = 32;

template <int N>
void FixedAxpy(double a, const double* x, double* y) {
  Eigen::Map<Eigen::Matrix<double, N, 1>>(y) +=
      a * Eigen::Map<const Eigen::Matrix<double, N, 1>>(x);
}

using AxpyFunction = void (*)(double, const double*, double*);

template <int... I>
constexpr std::array<AxpyFunction, sizeof...(I)> FixedAxpyTable(
    std::integer_sequence<int, I...>) {
  return {&FixedAxpy<I + 1>...};
}

inline constexpr std::array<AxpyFunction, kMaxFixedRow> kFixedAxpy =
    FixedAxpyTable(std::make_integer_sequence<int, kMaxFixedRow>{});

// sum_i x[i] y[i] in the order of Eigen's dynamic-size dot on contiguous
// rows (Redux.h, LinearVectorizedTraversal: the expression has no direct
// access, so packets start at 0; two 2-wide accumulators over blocks of 4,
// summed, one more packet, the two lanes, then the odd tail), so the result
// is bit for bit `x_row.dot(y_row)` with SSE2's 2-wide packets (the x86-64
// baseline this project builds for). Tested against Eigen for n = 1..40.
template <int N>
double FixedDot(const double* x, const double* y) {
  using P = Eigen::Matrix<double, 2, 1>;
  const auto pk = [&](int i) {
    return Eigen::Map<const P>(x + i).cwiseProduct(Eigen::Map<const P>(y + i));
  };
  constexpr int kSize = N / 2 * 2, kSize2 = N / 4 * 4;
  if constexpr (kSize == 0) {
    return x[0] * y[0];
  } else {
    P acc0 = pk(0);
    if constexpr (kSize > 2) {
      P acc1 = pk(2);
      for (int i = 4; i < kSize2; i += 4) {
        acc0 += pk(i);
        acc1 += pk(i + 2);
      }
      acc0 += acc1;
      if constexpr (kSize > kSize2) acc0 += pk(kSize2);
    }
    double res = acc0(0) + acc0(1);
    if constexpr (N > kSize) res += x[N - 1] * y[N - 1];
    return res;
  }
}

using DotFunction = double (*)(const double*, const double*);

template <int... I>
constexpr std::array<DotFunction, sizeof...(I)> FixedDotTable(
    std::integer_sequence<int, I...>) {
  return {&FixedDot<I + 1>...};
}

inline constexpr std::array<DotFunction, kMaxFixedRow> kFixedDot =
    FixedDotTable(std::make_integer_sequence<int, kMaxFixedRow>{});

// o += sum_k c[pos[k]] z[partner[k] * stride ..] over rows of length N
// (stride N: the rows of a row-major n x N matrix; 1: element offsets), the
// terms in k order, each a c z + o as FixedAxpy does and
// zero coefficients skipped: the gather form of a scatter over positions
// (Block::inc_*), bit for bit the same as calling FixedAxpy term by term.
template <int N>
void FixedGather(const double* c, const int* pos, const int* partner,
                 int stride, int count, const double* z, double* o) {
  for (int k = 0; k < count; ++k) {
    const double ck = c[pos[k]];
    if (ck != 0.0) FixedAxpy<N>(ck, z + partner[k] * stride, o);
  }
}

using GatherFunction = void (*)(const double*, const int*, const int*, int, int,
                                const double*, double*);

template <int... I>
constexpr std::array<GatherFunction, sizeof...(I)> FixedGatherTable(
    std::integer_sequence<int, I...>) {
  return {&FixedGather<I + 1>...};
}

inline constexpr std::array<GatherFunction, kMaxFixedRow> kFixedGather =
    FixedGatherTable(std::make_integer_sequence<int, kMaxFixedRow>{});

// The kernel tables in use: the ones above, or on a CPU with AVX2 the same
// arithmetic in 4-wide registers (row_axpy_avx2.cc). Both give the same
// bits: an axpy is elementwise (a x + y, no fused multiply-add), and the
// 4-wide dot's lanes are exactly the two 2-wide accumulators above, summed
// in the same order. Chosen once at start-up (SelectRowKernels); the
// environment variable CERES_IK_SDP_SIMD=default keeps the 2-wide ones, as
// it keeps the dense kernels' default path (dense_cholesky.h; for A/B
// measurements in one binary).
struct RowKernels {
  const char* name;
  std::array<AxpyFunction, kMaxFixedRow> axpy;
  std::array<DotFunction, kMaxFixedRow> dot;
  std::array<GatherFunction, kMaxFixedRow> gather;
};

inline constexpr RowKernels kBaselineRowKernels = {"baseline", kFixedAxpy,
                                                   kFixedDot, kFixedGather};

// nullptr where the CPU (or the compiler) has no AVX2.
const RowKernels* Avx2RowKernels();

// Constant-initialised to the baseline, switched before main() when AVX2
// is there (a solve during static initialisation still gets valid kernels).
extern const RowKernels* active_row_kernels;

// x . y over n entries (n >= 1), bit for bit as Eigen's dot (above).
inline double RowDot(const double* x, const double* y, int n) {
  if (n >= 1 && n <= kMaxFixedRow) return active_row_kernels->dot[n - 1](x, y);
  return Eigen::Map<const Eigen::VectorXd>(x, n).dot(
      Eigen::Map<const Eigen::VectorXd>(y, n));
}

// y[i] += a x[i], i < n (x and y do not overlap).
inline void RowAxpy(double a, const double* x, double* y, int n) {
  if (n >= 1 && n <= kMaxFixedRow) {
    active_row_kernels->axpy[n - 1](a, x, y);
    return;
  }
  Eigen::Map<Eigen::VectorXd>(y, n) +=
      a * Eigen::Map<const Eigen::VectorXd>(x, n);
}

// One gather, o[0, n) += sum_k c[pos[k]] z[off[k] ..] (element offsets),
// bit for bit the term-by-term RowAxpy calls.
inline void GatherRow(const double* c, const int* pos, const int* off,
                      int count, const double* z, double* o, int n) {
  if (n >= 1 && n <= kMaxFixedRow) {
    active_row_kernels->gather[n - 1](c, pos, off, 1, count, z, o);
    return;
  }
  for (int k = 0; k < count; ++k) {
    if (c[pos[k]] != 0.0) RowAxpy(c[pos[k]], z + off[k], o, n);
  }
}

// For every row i of a block's factor-shaped matrices (n x r, row-major):
// o_i += sum over the row's incidence (Block::inc_*) of c_p z_j, i.e. the
// scatter "for each visited position p = (r, c): o_r += c_p z_c, o_c +=
// c_p z_r" with the same bits. c is indexed by position.
inline void GatherRows(const std::vector<int>& inc_start,
                       const std::vector<int>& inc_pos,
                       const std::vector<int>& inc_partner, const double* c,
                       const double* z, double* o, int n_rows, int r) {
  const int* pos = inc_pos.data();
  const int* partner = inc_partner.data();
  if (r >= 1 && r <= kMaxFixedRow) {
    const GatherFunction g = active_row_kernels->gather[r - 1];
    for (int i = 0; i < n_rows; ++i) {
      const int b = inc_start[i], e = inc_start[i + 1];
      if (b < e) g(c, pos + b, partner + b, r, e - b, z, o + i * r);
    }
    return;
  }
  for (int i = 0; i < n_rows; ++i) {
    for (int k = inc_start[i]; k < inc_start[i + 1]; ++k) {
      const double ck = c[pos[k]];
      if (ck != 0.0) RowAxpy(ck, z + partner[k] * r, o + i * r, r);
    }
  }
}

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_SDP_INTERNAL_ROW_AXPY_H_
