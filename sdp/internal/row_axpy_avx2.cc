// The row kernels of row_axpy.h in 4-wide AVX2 registers, selected at run
// time, so the library still runs on any x86-64 (and elsewhere) while the
// factors' short rows (r = 14 on theta1, 22 on theta2, 5-9 on the IK
// relaxations) take half the vector instructions where AVX2 exists. No
// fused multiply-add (the target is "avx2" without "fma"), and the dot
// keeps the baseline's summation order, so every result is bit for bit the
// baseline's (tested in row_axpy_test.cc) and no solver path depends on
// the CPU.
#include <cstdlib>
#include <cstring>

#include "sdp/internal/row_axpy.h"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#define CERES_IK_SDP_HAVE_AVX2_KERNELS 1
#endif

namespace ceres_ik {
namespace sdp {
namespace internal {

#ifdef CERES_IK_SDP_HAVE_AVX2_KERNELS
namespace {

template <int N>
__attribute__((target("avx2"))) void Avx2Axpy(double a, const double* x,
                                              double* y) {
  const __m256d va = _mm256_set1_pd(a);
  int i = 0;
  for (; i + 4 <= N; i += 4) {
    const __m256d p = _mm256_mul_pd(va, _mm256_loadu_pd(x + i));
    _mm256_storeu_pd(y + i, _mm256_add_pd(_mm256_loadu_pd(y + i), p));
  }
  if constexpr (N % 4 >= 2) {
    const __m128d p =
        _mm_mul_pd(_mm256_castpd256_pd128(va), _mm_loadu_pd(x + i));
    _mm_storeu_pd(y + i, _mm_add_pd(_mm_loadu_pd(y + i), p));
    i += 2;
  }
  if constexpr (N % 2 == 1) y[N - 1] += a * x[N - 1];
}

// The baseline's order (row_axpy.h, FixedDot): lanes 0-1 of `acc` are its
// acc0, lanes 2-3 its acc1; acc0 + acc1, the 2-wide tail, the two lanes,
// the odd tail.
template <int N>
__attribute__((target("avx2"))) double Avx2Dot(const double* x,
                                               const double* y) {
  static_assert(N >= 4, "shorter rows use the baseline");
  constexpr int kSize = N / 2 * 2, kSize2 = N / 4 * 4;
  __m256d acc = _mm256_mul_pd(_mm256_loadu_pd(x), _mm256_loadu_pd(y));
  for (int i = 4; i < kSize2; i += 4) {
    acc = _mm256_add_pd(
        acc, _mm256_mul_pd(_mm256_loadu_pd(x + i), _mm256_loadu_pd(y + i)));
  }
  __m128d lo =
      _mm_add_pd(_mm256_castpd256_pd128(acc), _mm256_extractf128_pd(acc, 1));
  if constexpr (kSize > kSize2) {
    lo = _mm_add_pd(
        lo, _mm_mul_pd(_mm_loadu_pd(x + kSize2), _mm_loadu_pd(y + kSize2)));
  }
  double res = _mm_cvtsd_f64(lo) + _mm_cvtsd_f64(_mm_unpackhi_pd(lo, lo));
  if constexpr (N > kSize) res += x[N - 1] * y[N - 1];
  return res;
}

// FixedGather with o kept in registers: per element the same sequence of
// o + c z (multiply, then add) as the term-by-term axpys.
template <int N>
__attribute__((target("avx2"))) void Avx2Gather(const double* c, const int* pos,
                                                const int* partner, int stride,
                                                int count, const double* z,
                                                double* o) {
  constexpr int kWide = N / 4, kHalf = (N % 4) / 2, kOdd = N % 2;
  __m256d acc[kWide > 0 ? kWide : 1];
  __m128d half = _mm_setzero_pd();
  double odd = 0.0;
  for (int w = 0; w < kWide; ++w) acc[w] = _mm256_loadu_pd(o + 4 * w);
  if constexpr (kHalf) half = _mm_loadu_pd(o + 4 * kWide);
  if constexpr (kOdd) odd = o[N - 1];
  for (int k = 0; k < count; ++k) {
    const double ck = c[pos[k]];
    if (ck == 0.0) continue;
    const double* zr = z + partner[k] * stride;
    const __m256d vc = _mm256_set1_pd(ck);
    for (int w = 0; w < kWide; ++w) {
      acc[w] =
          _mm256_add_pd(acc[w], _mm256_mul_pd(vc, _mm256_loadu_pd(zr + 4 * w)));
    }
    if constexpr (kHalf) {
      half = _mm_add_pd(half, _mm_mul_pd(_mm256_castpd256_pd128(vc),
                                         _mm_loadu_pd(zr + 4 * kWide)));
    }
    if constexpr (kOdd) odd = odd + ck * zr[N - 1];
  }
  for (int w = 0; w < kWide; ++w) _mm256_storeu_pd(o + 4 * w, acc[w]);
  if constexpr (kHalf) _mm_storeu_pd(o + 4 * kWide, half);
  if constexpr (kOdd) o[N - 1] = odd;
}

template <int N>
constexpr GatherFunction Gather() {
  if constexpr (N < 4) {
    return &FixedGather<N>;
  } else {
    return &Avx2Gather<N>;
  }
}

template <int N>
constexpr AxpyFunction Axpy() {
  if constexpr (N < 4) {
    return &FixedAxpy<N>;
  } else {
    return &Avx2Axpy<N>;
  }
}

template <int N>
constexpr DotFunction Dot() {
  if constexpr (N < 4) {
    return &FixedDot<N>;
  } else {
    return &Avx2Dot<N>;
  }
}

template <int... I>
RowKernels MakeAvx2Kernels(std::integer_sequence<int, I...>) {
  return {"avx2", {Axpy<I + 1>()...}, {Dot<I + 1>()...}, {Gather<I + 1>()...}};
}

const RowKernels kAvx2RowKernels =
    MakeAvx2Kernels(std::make_integer_sequence<int, kMaxFixedRow>{});

}  // namespace
#endif

const RowKernels* Avx2RowKernels() {
#ifdef CERES_IK_SDP_HAVE_AVX2_KERNELS
  // Before the library's constructors have run, the CPU model needs this.
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx2")) return &kAvx2RowKernels;
#endif
  return nullptr;
}

const RowKernels* active_row_kernels = &kBaselineRowKernels;

namespace {

const RowKernels* SelectRowKernels() {
  // The same switch as the dense kernels' (dense_cholesky.h).
  const char* cap = std::getenv("CERES_IK_SDP_SIMD");
  if (cap != nullptr && std::strcmp(cap, "default") == 0)
    return &kBaselineRowKernels;
  const RowKernels* avx2 = Avx2RowKernels();
  return avx2 != nullptr ? avx2 : &kBaselineRowKernels;
}

// Dynamic initialisation, after the constant one above.
const bool kRowKernelsSelected =
    (active_row_kernels = SelectRowKernels(), true);

}  // namespace
}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik
