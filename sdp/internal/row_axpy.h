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

// y[i] += a x[i], i < n (x and y do not overlap).
inline void RowAxpy(double a, const double* x, double* y, int n) {
  if (n >= 1 && n <= kMaxFixedRow) {
    kFixedAxpy[n - 1](a, x, y);
    return;
  }
  Eigen::Map<Eigen::VectorXd>(y, n) +=
      a * Eigen::Map<const Eigen::VectorXd>(x, n);
}

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_SDP_INTERNAL_ROW_AXPY_H_
