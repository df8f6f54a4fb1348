// Normalisation that neither overflows nor underflows: v / |v| for any
// finite non-zero v. A plain v.normalized() turns [1e200, 1e200, 0] into the
// zero vector (|v|^2 overflows to inf) and [1e-200, 0, 0] into zero too (|v|^2
// underflows). For a vector of ordinary magnitude the result is bit for bit
// v.normalized().
#ifndef CERES_IK_INTERNAL_SAFE_NORMALIZE_H_
#define CERES_IK_INTERNAL_SAFE_NORMALIZE_H_

#include <cmath>

#include "Eigen/Core"

namespace ceres_ik {
namespace internal {

// True when every coefficient is exactly zero (the only finite vector that
// has no direction).
template <typename Derived>
bool IsZeroVector(const Eigen::MatrixBase<Derived>& v) {
  return (v.array() == 0.0).all();
}

// Normalises a finite, non-zero `v` in place. Returns false (and leaves `v`)
// for a zero or non-finite vector.
template <typename Derived>
bool SafeNormalize(Eigen::MatrixBase<Derived>* v) {
  if (!v->allFinite() || IsZeroVector(*v)) return false;
  // |v|^2 is exact enough and finite for 1e-150 < |v| < 1e150.
  const double norm = v->norm();
  if (!(norm > 1e-150 && norm < 1e150)) {
    *v /= v->cwiseAbs().maxCoeff();
  }
  v->normalize();
  return true;
}

}  // namespace internal
}  // namespace ceres_ik

#endif  // CERES_IK_INTERNAL_SAFE_NORMALIZE_H_
