// Dense single-precision Cholesky factorisation A = L L^T of an m x m
// symmetric positive definite matrix, in place, and the solve with one
// vector: the dense preconditioner factor of theta2 / qap5
// (preconditioner.cc, docs/sdp_solver.md Sec. 3.3 and 7.12).
//
// The project builds for baseline x86-64 (SSE2, 4-wide float packets), so
// the wide kernels are compiled with per-function target attributes and
// picked at run time from the CPU's features: AVX-512 (16 floats), AVX2 +
// FMA (8 floats), and elsewhere (any other CPU, or when asked for) Eigen's
// LLT code on an m x m matrix, so nothing changes where AVX2 is absent.
// The paths round differently (a float factor is only a preconditioner; CG
// runs in double); each reports a matrix that is not positive definite in
// float (a pivot <= 0, and for the wide paths also an infinite or NaN one).
//
// Storage: the default path an m x m column-major matrix (Eigen's layout);
// the wide ones the lower triangle of the matrix padded to a multiple of 16
// in 16 x 16 tiles (dense_cholesky_kernels.inc), so the kernels run on whole
// vectors and tiles without tails. Only the lower triangle is read.
#ifndef CERES_IK_SDP_INTERNAL_DENSE_CHOLESKY_H_
#define CERES_IK_SDP_INTERNAL_DENSE_CHOLESKY_H_

#include <cstddef>
#include <vector>

namespace ceres_ik {
namespace sdp {
namespace internal {

enum class SimdPath { kDefault = 0, kAvx2 = 1, kAvx512 = 2 };

// Whether this CPU (and its OS, which must save the wide registers) runs
// the path; kDefault always.
bool SimdPathSupported(SimdPath path);
// The widest supported path, decided once per process. The environment
// variable CERES_IK_SDP_SIMD = default / avx2 / avx512 caps it (for A/B
// measurements in one binary; a path the CPU lacks is never chosen).
SimdPath BestSimdPath();
const char* SimdPathName(SimdPath path);

class DenseCholeskyF {
 public:
  // `path` must be supported (SimdPathSupported); an unsupported one falls
  // back to kDefault.
  explicit DenseCholeskyF(SimdPath path = BestSimdPath());

  SimdPath path() const { return path_; }
  int size() const { return m_; }
  // Sets the size to m and the lower triangle to zero (the storage is kept
  // while m does not change: no allocation per factorisation).
  void SetZero(int m);
  // Entry (i, j), i >= j, of the lower triangle: before Factorize the
  // matrix, after a successful one L.
  float& operator()(int i, int j) { return data_[Offset(i, j)]; }
  float operator()(int i, int j) const { return data_[Offset(i, j)]; }
  // L L^T = the matrix, in place. False if it is not positive definite in
  // single precision (the contents are then undefined; Solve must not be
  // used until a successful Factorize).
  bool Factorize();
  // x = (L L^T)^{-1} x for x of length size().
  void SolveInPlace(float* x) const;

 private:
  // Zero-initialised floats at a 64-byte boundary (whole cache lines for
  // the 16-float vectors), reallocated only on a new size.
  class Buffer {
   public:
    void Resize(size_t size);
    float* data() const { return data_; }

   private:
    std::vector<float> storage_;
    float* data_ = nullptr;
  };

  size_t Offset(int i, int j) const {
    if (path_ == SimdPath::kDefault) return static_cast<size_t>(j) * m_ + i;
    // 16 x 16 tiles of the lower triangle, panel by panel (the kernels).
    const size_t I = i / 16, J = j / 16;
    return 256 * (J * blocks_ - J * (J - 1) / 2 + I - J) + j % 16 * 16 + i % 16;
  }

  SimdPath path_;
  int m_ = 0;
  // The wide paths' matrix is padded to 16 blocks_ rows and columns
  // (identity in the padding, zero rows below m_ in the other columns).
  int blocks_ = 0;
  Buffer storage_;  // the matrix (m_ x m_ column-major, or the tiles)
  float* data_ = nullptr;
  Buffer inverses_;  // the wide paths' diagonal tile inverses (the kernels)
  Buffer rhs_;       // 16 blocks_, zero beyond m_
};

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_SDP_INTERNAL_DENSE_CHOLESKY_H_
