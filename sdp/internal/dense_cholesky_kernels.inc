// The wide kernels of dense_cholesky.cc, included once per instruction set
// inside a region compiled for it (and a namespace of its own), after the
// definitions of the vector type V, its width kW, the tile sizes kR and kC
// and the operations Load, Store, Set1, Zero, Add, Mul, Fmadd (a b + c),
// Fnmadd (c - a b), Sub, Lane (lane c of a vector in all lanes),
// TransposeReduce (lane c = the sum of the lanes of vector c of kW) and
// Sqrt. No #include here: an inline function
// of a header instantiated in the region would be compiled for the wider
// instruction set and could be the one copy the linker keeps (ODR).
//
// Layout (dense_cholesky.h): column-major, leading dimension ld, n = ld (the
// padded size, a multiple of 16, so of kW and kC): every vector access is a
// whole vector at a row that is a multiple of kW, and every column block is
// whole. Vector loops start at the multiple of kW at or below the diagonal,
// so they also touch the strict upper triangle next to it (scratch): those
// entries only ever feed other upper ones.

// A(i0 + [0, R kW), j0 + [0, kC)) -= L(i0 + ., [0, p_end)) L(j0 + [0, kC),
// [0, p_end))^T: the register tile of the left-looking update, R x kC
// vector accumulators, R loads and kC broadcasts per column of L.
template <int R>
inline void UpdateTile(float* a, long ld, long i0, long j0, long p_end) {
  V acc[R][kC];
  for (int c = 0; c < kC; ++c) {
    for (int r = 0; r < R; ++r)
      acc[r][c] = Load(a + (j0 + c) * ld + i0 + r * kW);
  }
  const float* col = a;
  for (long p = 0; p < p_end; ++p, col += ld) {
    V l[R];
    for (int r = 0; r < R; ++r) l[r] = Load(col + i0 + r * kW);
    for (int c = 0; c < kC; ++c) {
      const V b = Set1(col[j0 + c]);
      for (int r = 0; r < R; ++r) acc[r][c] = Fnmadd(l[r], b, acc[r][c]);
    }
  }
  for (int c = 0; c < kC; ++c) {
    for (int r = 0; r < R; ++r)
      Store(a + (j0 + c) * ld + i0 + r * kW, acc[r][c]);
  }
}

// Left-looking by blocks of kC columns: the block less L(block rows, [0,
// j0)) L(block, [0, j0))^T in register tiles (the bulk of the flops, with
// the accumulators in registers for the whole inner product), then the block
// itself a column at a time. The factor of a 497 x 497 matrix (1 MB padded)
// stays in L2 throughout.
bool Factor(float* a, long n, long ld) {
  constexpr long kTile = kR * kW;
  for (long j0 = 0; j0 < n; j0 += kC) {
    if (j0 > 0) {
      long i = j0 / kW * kW;
      for (; i + kTile <= n; i += kTile) UpdateTile<kR>(a, ld, i, j0, j0);
      for (; i < n; i += kW) UpdateTile<1>(a, ld, i, j0, j0);
    }
    for (long c = 0; c < kC; ++c) {
      const long j = j0 + c;
      float* cj = a + j * ld;
      const float d = cj[j];
      // Not positive definite (or overflowed: an infinite or NaN pivot).
      if (!(d > 0.0f) || !(d <= kFloatMax)) return false;
      const float s = Sqrt(d), inv = 1.0f / s;
      const V vinv = Set1(inv);
      for (long i = j / kW * kW; i < n; i += kW)
        Store(cj + i, Mul(Load(cj + i), vinv));
      cj[j] = s;
      for (long c2 = c + 1; c2 < kC; ++c2) {
        const long k = j0 + c2;
        float* ck = a + k * ld;
        const V b = Set1(cj[k]);
        for (long i = k / kW * kW; i < n; i += kW)
          Store(ck + i, Fnmadd(Load(cj + i), b, Load(ck + i)));
      }
    }
  }
  return true;
}

// The factor rearranged for the solves: for each block J of kW columns
// (j0 = J kW), the tiles L(i0 + [0, kW), j0 + [0, kW)) for i0 = j0 + kW,
// ..., n - kW, each as kW column vectors, one after the other (so a solve
// streams through `packed` with one pointer), and the inverse D_J^{-1} of
// the diagonal block and its transpose as kW column vectors each (so the
// block's triangle is a small matrix-vector product, not a chain of scalar
// divisions). packed: n (n - kW) / 2 floats, inverses: 2 n kW.
void Pack(const float* a, long n, long ld, float* packed, float* inverses) {
  for (long j0 = 0; j0 < n; j0 += kW) {
    for (long i0 = j0 + kW; i0 < n; i0 += kW) {
      for (long c = 0; c < kW; ++c, packed += kW)
        Store(packed, Load(a + (j0 + c) * ld + i0));
    }
    // D^{-1} column by column (forward substitution on e_k); its strict
    // upper triangle is zero.
    float* inv = inverses + 2 * j0 * kW;
    float* inv_t = inv + kW * kW;
    for (long k = 0; k < kW; ++k) {
      float* z = inv + k * kW;
      for (long i = 0; i < k; ++i) z[i] = 0.0f;
      z[k] = 1.0f / a[(j0 + k) * ld + j0 + k];
      for (long i = k + 1; i < kW; ++i) {
        float t = 0.0f;
        for (long p = k; p < i; ++p) t += a[(j0 + p) * ld + j0 + i] * z[p];
        z[i] = -t / a[(j0 + i) * ld + j0 + i];
      }
    }
    for (long c = 0; c < kW; ++c) {
      for (long i = 0; i < kW; ++i) inv_t[c * kW + i] = inv[i * kW + c];
    }
  }
}

// sum_c m(:, c) v_c for a kW x kW matrix of column vectors m: two
// accumulators (half the FMA latency chain).
inline V BlockProduct(const float* m, V v) {
  V acc0 = Mul(Load(m), Lane(v, 0)), acc1 = Mul(Load(m + kW), Lane(v, 1));
  for (int c = 2; c < kW; c += 2) {
    acc0 = Fmadd(Load(m + c * kW), Lane(v, c), acc0);
    acc1 = Fmadd(Load(m + (c + 1) * kW), Lane(v, c + 1), acc1);
  }
  return Add(acc0, acc1);
}

// x = (L L^T)^{-1} x, x of length n (zero in the padding), from Pack's
// arrays. Forward by blocks of kW columns: the block's triangle by D^{-1},
// the rows below by kW-column axpys; backward over the same tiles as kW dot
// products per block (the packed factor, ~0.5 MB for theta2, is read once
// per triangular solve).
void Solve(const float* packed, const float* inverses, long n, float* x) {
  const float* p = packed;
  for (long j0 = 0; j0 < n; j0 += kW) {
    const V y = BlockProduct(inverses + 2 * j0 * kW, Load(x + j0));
    Store(x + j0, y);
    V b[kW];
    for (int c = 0; c < kW; ++c) b[c] = Lane(y, c);
    for (long i = j0 + kW; i < n; i += kW) {
      V acc0 = Load(x + i), acc1 = Zero();
      for (int c = 0; c < kW; c += 2, p += 2 * kW) {
        acc0 = Fnmadd(Load(p), b[c], acc0);
        acc1 = Fnmadd(Load(p + kW), b[c + 1], acc1);
      }
      Store(x + i, Add(acc0, acc1));
    }
  }
  for (long j0 = n - kW; j0 >= 0; j0 -= kW) {
    // The panel of block j0 starts where those of the blocks before it end.
    p = packed + j0 * (n - kW) - j0 * (j0 - kW) / 2;
    V acc[kW];
    for (int c = 0; c < kW; ++c) acc[c] = Zero();
    for (long i = j0 + kW; i < n; i += kW) {
      const V xv = Load(x + i);
      for (int c = 0; c < kW; ++c, p += kW) acc[c] = Fmadd(Load(p), xv, acc[c]);
    }
    const V t = Sub(Load(x + j0), TransposeReduce(acc));
    Store(x + j0, BlockProduct(inverses + 2 * j0 * kW + kW * kW, t));
  }
}
