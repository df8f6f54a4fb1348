#include "sdp/internal/dense_cholesky.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cfloat>
#include <cstdint>
#include <cstdlib>
#include <cstring>

// The wide paths need GCC / Clang target attributes and x86-64 intrinsics;
// elsewhere only the default path exists.
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define CERES_IK_SDP_WIDE_SIMD 1
#include <immintrin.h>
#else
#define CERES_IK_SDP_WIDE_SIMD 0
#endif

namespace ceres_ik {
namespace sdp {
namespace internal {
namespace {

constexpr float kFloatMax = FLT_MAX;

#if CERES_IK_SDP_WIDE_SIMD

// Each region below compiles only the functions defined in it for the wider
// instruction set; nothing is #included inside (see the .inc).
#if defined(__clang__)
#pragma clang attribute push(__attribute__((target("avx2,fma"))), \
                             apply_to = function)
#else
#pragma GCC push_options
#pragma GCC target("avx2,fma")
#endif
namespace avx2 {
using V = __m256;
constexpr int kW = 8;
// 2 x 4 accumulators + 2 loads + a broadcast of the 16 ymm registers.
constexpr int kR = 2, kC = 4;
inline V Load(const float* p) { return _mm256_loadu_ps(p); }
inline void Store(float* p, V v) { _mm256_storeu_ps(p, v); }
inline V Set1(float x) { return _mm256_set1_ps(x); }
inline V Zero() { return _mm256_setzero_ps(); }
inline V Add(V a, V b) { return _mm256_add_ps(a, b); }
inline V Mul(V a, V b) { return _mm256_mul_ps(a, b); }
inline V Fmadd(V a, V b, V c) { return _mm256_fmadd_ps(a, b, c); }
inline V Fnmadd(V a, V b, V c) { return _mm256_fnmadd_ps(a, b, c); }
inline V Sub(V a, V b) { return _mm256_sub_ps(a, b); }
inline V Lane(V v, int c) {
  return _mm256_permutevar8x32_ps(v, _mm256_set1_epi32(c));
}
// Lane c = the sum of a[c]: pairs within 128-bit lanes, then the halves.
inline V TransposeReduce(const V* a) {
  V t[4], u[2];
  for (int k = 0; k < 4; ++k) {
    t[k] = _mm256_add_ps(_mm256_unpacklo_ps(a[2 * k], a[2 * k + 1]),
                         _mm256_unpackhi_ps(a[2 * k], a[2 * k + 1]));
  }
  for (int k = 0; k < 2; ++k) {
    u[k] = _mm256_add_ps(
        _mm256_shuffle_ps(t[2 * k], t[2 * k + 1], _MM_SHUFFLE(1, 0, 1, 0)),
        _mm256_shuffle_ps(t[2 * k], t[2 * k + 1], _MM_SHUFFLE(3, 2, 3, 2)));
  }
  return _mm256_add_ps(_mm256_permute2f128_ps(u[0], u[1], 0x20),
                       _mm256_permute2f128_ps(u[0], u[1], 0x31));
}
inline float Sqrt(float d) { return _mm_cvtss_f32(_mm_sqrt_ss(_mm_set_ss(d))); }
#include "sdp/internal/dense_cholesky_kernels.inc"
}  // namespace avx2
#if defined(__clang__)
#pragma clang attribute pop
#else
#pragma GCC pop_options
#endif

#if defined(__clang__)
#pragma clang attribute push(__attribute__((target("avx512f,avx2,fma"))), \
                             apply_to = function)
#else
#pragma GCC push_options
#pragma GCC target("avx512f,avx2,fma")
// GCC 12's avx512fintrin.h self-initialises the undefined vector of its
// permutes and shuffles (__m512 __Y = __Y): -Wall would warn on each.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
namespace avx512 {
using V = __m512;
constexpr int kW = 16;
// 2 x 8 accumulators (32-row tiles) of the 32 zmm registers.
constexpr int kR = 2, kC = 8;
inline V Load(const float* p) { return _mm512_loadu_ps(p); }
inline void Store(float* p, V v) { _mm512_storeu_ps(p, v); }
inline V Set1(float x) { return _mm512_set1_ps(x); }
inline V Zero() { return _mm512_setzero_ps(); }
inline V Add(V a, V b) { return _mm512_add_ps(a, b); }
inline V Mul(V a, V b) { return _mm512_mul_ps(a, b); }
inline V Fmadd(V a, V b, V c) { return _mm512_fmadd_ps(a, b, c); }
inline V Fnmadd(V a, V b, V c) { return _mm512_fnmadd_ps(a, b, c); }
inline V Sub(V a, V b) { return _mm512_sub_ps(a, b); }
inline V Lane(V v, int c) {
  return _mm512_permutexvar_ps(_mm512_set1_epi32(c), v);
}
// Lane c = the sum of a[c]: pairs within 128-bit lanes, then the lanes.
inline V TransposeReduce(const V* a) {
  V t[8], u[4];
  for (int k = 0; k < 8; ++k) {
    t[k] = _mm512_add_ps(_mm512_unpacklo_ps(a[2 * k], a[2 * k + 1]),
                         _mm512_unpackhi_ps(a[2 * k], a[2 * k + 1]));
  }
  for (int k = 0; k < 4; ++k) {
    u[k] = _mm512_add_ps(
        _mm512_shuffle_ps(t[2 * k], t[2 * k + 1], _MM_SHUFFLE(1, 0, 1, 0)),
        _mm512_shuffle_ps(t[2 * k], t[2 * k + 1], _MM_SHUFFLE(3, 2, 3, 2)));
  }
  const V v0 =
      _mm512_add_ps(_mm512_shuffle_f32x4(u[0], u[1], _MM_SHUFFLE(2, 0, 2, 0)),
                    _mm512_shuffle_f32x4(u[0], u[1], _MM_SHUFFLE(3, 1, 3, 1)));
  const V v1 =
      _mm512_add_ps(_mm512_shuffle_f32x4(u[2], u[3], _MM_SHUFFLE(2, 0, 2, 0)),
                    _mm512_shuffle_f32x4(u[2], u[3], _MM_SHUFFLE(3, 1, 3, 1)));
  return _mm512_add_ps(_mm512_shuffle_f32x4(v0, v1, _MM_SHUFFLE(2, 0, 2, 0)),
                       _mm512_shuffle_f32x4(v0, v1, _MM_SHUFFLE(3, 1, 3, 1)));
}
inline float Sqrt(float d) { return _mm_cvtss_f32(_mm_sqrt_ss(_mm_set_ss(d))); }
#include "sdp/internal/dense_cholesky_kernels.inc"
}  // namespace avx512
#if defined(__clang__)
#pragma clang attribute pop
#else
#pragma GCC diagnostic pop
#pragma GCC pop_options
#endif

#endif  // CERES_IK_SDP_WIDE_SIMD

SimdPath DetectSimdPath() {
  SimdPath best = SimdPath::kDefault;
  if (SimdPathSupported(SimdPath::kAvx512)) {
    best = SimdPath::kAvx512;
  } else if (SimdPathSupported(SimdPath::kAvx2)) {
    best = SimdPath::kAvx2;
  }
  if (const char* cap = std::getenv("CERES_IK_SDP_SIMD")) {
    if (std::strcmp(cap, "default") == 0) {
      best = SimdPath::kDefault;
    } else if (std::strcmp(cap, "avx2") == 0 && best == SimdPath::kAvx512) {
      best = SimdPath::kAvx2;
    }
  }
  return best;
}

}  // namespace

bool SimdPathSupported(SimdPath path) {
#if CERES_IK_SDP_WIDE_SIMD
  // Also false where the OS does not save the registers (libgcc / compiler-rt
  // check XCR0); __builtin_cpu_init is needed if this runs before the
  // library's constructors.
  __builtin_cpu_init();
  const bool avx2 =
      __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  switch (path) {
    case SimdPath::kDefault:
      return true;
    case SimdPath::kAvx2:
      return avx2;
    case SimdPath::kAvx512:
      return avx2 && __builtin_cpu_supports("avx512f");
  }
  return false;
#else
  return path == SimdPath::kDefault;
#endif
}

SimdPath BestSimdPath() {
  static const SimdPath path = DetectSimdPath();
  return path;
}

const char* SimdPathName(SimdPath path) {
  switch (path) {
    case SimdPath::kDefault:
      return "default";
    case SimdPath::kAvx2:
      return "avx2";
    case SimdPath::kAvx512:
      return "avx512";
  }
  return "?";
}

void DenseCholeskyF::Buffer::Resize(size_t size) {
  storage_.assign(size + 16, 0.0f);
  const uintptr_t address = reinterpret_cast<uintptr_t>(storage_.data());
  data_ = storage_.data() + ((64 - address % 64) % 64) / sizeof(float);
}

DenseCholeskyF::DenseCholeskyF(SimdPath path)
    : path_(SimdPathSupported(path) ? path : SimdPath::kDefault) {}

void DenseCholeskyF::SetZero(int m) {
  if (m != m_) {
    m_ = m;
    blocks_ = (m + 15) / 16;
    // The default path runs Eigen's code on exactly the layout of an
    // Eigen::MatrixXf (leading dimension m), so its results are those of
    // LLT<MatrixXf> bit for bit.
    const size_t tiles = static_cast<size_t>(blocks_) * (blocks_ + 1) / 2;
    storage_.Resize(path_ == SimdPath::kDefault ? static_cast<size_t>(m) * m
                                                : 256 * tiles);
    data_ = storage_.data();
    const bool wide = path_ != SimdPath::kDefault;
    inverses_.Resize(wide ? 512 * static_cast<size_t>(blocks_) : 0);
    rhs_.Resize(wide ? 16 * static_cast<size_t>(blocks_) : 0);
    return;
  }
  if (path_ == SimdPath::kDefault) {
    for (int j = 0; j < m_; ++j) {
      float* column = data_ + static_cast<size_t>(j) * m_;
      std::fill(column + j, column + m_, 0.0f);
    }
  } else {
    // Every tile, padding included (a failed factorisation may leave it
    // non-zero).
    const size_t tiles = static_cast<size_t>(blocks_) * (blocks_ + 1) / 2;
    std::fill(data_, data_ + 256 * tiles, 0.0f);
  }
}

bool DenseCholeskyF::Factorize() {
  if (m_ == 0) return true;
#if CERES_IK_SDP_WIDE_SIMD
  if (path_ != SimdPath::kDefault) {
    // Identity in the padding: the factor of diag(A, I) is diag(L, I).
    for (int j = m_; j < 16 * blocks_; ++j) (*this)(j, j) = 1.0f;
    if (path_ == SimdPath::kAvx512) {
      if (!avx512::Factor(data_, blocks_)) return false;
      avx512::InvertDiagonalTiles(data_, blocks_, inverses_.data());
    } else {
      if (!avx2::Factor(data_, blocks_)) return false;
      avx2::InvertDiagonalTiles(data_, blocks_, inverses_.data());
    }
    return true;
  }
#endif
  // What LLT<MatrixXf>::compute runs after copying its argument (so the same
  // factor bit for bit), here in place.
  Eigen::Map<Eigen::MatrixXf> a(data_, m_, m_);
  return Eigen::internal::llt_inplace<float, Eigen::Lower>::blocked(a) == -1;
}

void DenseCholeskyF::SolveInPlace(float* x) const {
  if (m_ == 0) return;
#if CERES_IK_SDP_WIDE_SIMD
  if (path_ != SimdPath::kDefault) {
    float* rhs = rhs_.data();
    std::copy(x, x + m_, rhs);
    std::fill(rhs + m_, rhs + 16 * blocks_, 0.0f);
    if (path_ == SimdPath::kAvx512) {
      avx512::Solve(data_, inverses_.data(), blocks_, rhs);
    } else {
      avx2::Solve(data_, inverses_.data(), blocks_, rhs);
    }
    std::copy(rhs, rhs + m_, x);
    return;
  }
#endif
  // LLT<MatrixXf>::solveInPlace: L, then L^T.
  const Eigen::Map<const Eigen::MatrixXf> a(data_, m_, m_);
  Eigen::Map<Eigen::VectorXf> v(x, m_);
  a.triangularView<Eigen::Lower>().solveInPlace(v);
  a.adjoint().triangularView<Eigen::Upper>().solveInPlace(v);
}

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik
