// The wide kernels of dense_cholesky.cc, included once per instruction set
// inside a region compiled for it (and a namespace of its own), after the
// definitions of the vector type V, its width kW (8 or 16), the register
// tile sizes kR and kC and the operations Load, Store, Set1, Zero, Add, Sub,
// Mul, Fmadd (a b + c), Fnmadd (c - a b), Lane (lane c of a vector in all
// lanes), TransposeReduce (lane c = the sum of the lanes of vector c of kW)
// and Sqrt. No #include here: an inline function of a header instantiated
// in the region would be compiled for the wider instruction set and could be
// the one copy the linker keeps (ODR).
//
// Layout (dense_cholesky.h): the lower triangle of the padded n x n matrix
// (n = 16 nb) in 16 x 16 column-major tiles, 1 KB each; panel J (columns
// [16 J, 16 J + 16)) holds its tiles I = J, ..., nb - 1 one after the other,
// and the panels follow each other. So a column's 16 rows of a tile are one
// or two whole vectors, a panel is contiguous (the solves stream through it),
// and only the lower triangle is stored (half the memory, and half the fresh
// pages of a first factorisation, of a full square). The strict upper
// triangle of the diagonal tiles is scratch: vector loops run over whole
// tiles, and those entries only ever feed other upper ones.

constexpr long kT = 16, kTile = kT * kT, kVectors = kT / kW;

// Float offset of tile (I, J), I >= J.
inline long TileOffset(long nb, long I, long J) {
  return kTile * (J * nb - J * (J - 1) / 2 + I - J);
}
// Of entry (i, j): tile (i / 16, j / 16), column j % 16, row i % 16.
inline long EntryOffset(long nb, long i, long j) {
  return TileOffset(nb, i / kT, j / kT) + (j % kT) * kT + i % kT;
}

// A(i0 + [0, R kW), j0 + [0, kC)) -= L(i0 + ., [0, j0)) L(j0 + [0, kC),
// [0, j0))^T: the register tile of the left-looking update, R x kC vector
// accumulators, R loads and kC broadcasts per column of L, one panel of L at
// a time. i0 is a multiple of kW, j0 of kC (so j0 + [0, kC) is in one tile).
template <int R>
inline void UpdateTile(float* a, long nb, long i0, long j0) {
  float* out[R];
  V acc[R][kC];
  for (int r = 0; r < R; ++r) {
    out[r] = a + EntryOffset(nb, i0 + r * kW, j0);
    for (int c = 0; c < kC; ++c) acc[r][c] = Load(out[r] + c * kT);
  }
  for (long p0 = 0; p0 < j0; p0 += kT) {
    const float* rows[R];
    for (int r = 0; r < R; ++r) rows[r] = a + EntryOffset(nb, i0 + r * kW, p0);
    const float* bc = a + EntryOffset(nb, j0, p0);
    const long count = j0 - p0 < kT ? j0 - p0 : kT;
    // A panel's 16 products summed on their own, then subtracted: a sum of
    // j0 / 16 + 16 terms in float instead of j0 (the factor's error was ~4x
    // Eigen's blocked one at m = 497 with one running sum, ~1x with these).
    V part[R][kC];
    for (int r = 0; r < R; ++r) {
      for (int c = 0; c < kC; ++c) part[r][c] = Zero();
    }
    for (long p = 0; p < count; ++p) {
      V l[R];
      for (int r = 0; r < R; ++r) l[r] = Load(rows[r] + p * kT);
      for (int c = 0; c < kC; ++c) {
        const V b = Set1(bc[p * kT + c]);
        for (int r = 0; r < R; ++r) part[r][c] = Fmadd(l[r], b, part[r][c]);
      }
    }
    for (int r = 0; r < R; ++r) {
      for (int c = 0; c < kC; ++c) acc[r][c] = Sub(acc[r][c], part[r][c]);
    }
  }
  for (int r = 0; r < R; ++r) {
    for (int c = 0; c < kC; ++c) Store(out[r] + c * kT, acc[r][c]);
  }
}

// Left-looking by blocks of kC columns: the block less L(block rows, [0,
// j0)) L(block, [0, j0))^T in register tiles (the bulk of the flops, with
// the accumulators in registers for the whole inner product), then the block
// itself a column at a time. The factor of a 497 x 497 matrix (0.5 MB)
// stays in L2 throughout.
bool Factor(float* a, long nb) {
  const long n = nb * kT;
  constexpr long kRows = kR * kW;
  for (long j0 = 0; j0 < n; j0 += kC) {
    const long first = j0 / kT * kT;  // the diagonal tile's first row
    if (j0 > 0) {
      long i = first;
      for (; i + kRows <= n; i += kRows) UpdateTile<kR>(a, nb, i, j0);
      for (; i < n; i += kW) UpdateTile<1>(a, nb, i, j0);
    }
    // Column j's rows [first, n): kVectors vectors per tile, tiles kTile
    // apart.
    float* const end = a + EntryOffset(nb, first, j0) + (n - first) * kT;
    for (long c = 0; c < kC; ++c) {
      const long j = j0 + c;
      float* cj = a + EntryOffset(nb, first, j);
      const float d = cj[j % kT];
      // Not positive definite (or overflowed: an infinite or NaN pivot).
      if (!(d > 0.0f) || !(d <= kFloatMax)) return false;
      const float s = Sqrt(d);
      const V inv = Set1(1.0f / s);
      for (float* q = cj; q < end; q += kTile) {
        for (long v = 0; v < kVectors; ++v)
          Store(q + v * kW, Mul(Load(q + v * kW), inv));
      }
      cj[j % kT] = s;
      for (long c2 = c + 1; c2 < kC; ++c2) {
        float* ck = cj + (c2 - c) * kT;
        const V b = Set1(cj[(j0 + c2) % kT]);
        for (long t = 0; cj + t < end; t += kTile) {
          for (long v = 0; v < kVectors; ++v) {
            Store(ck + t + v * kW,
                  Fnmadd(Load(cj + t + v * kW), b, Load(ck + t + v * kW)));
          }
        }
      }
    }
  }
  return true;
}

// The inverse D_J^{-1} of each diagonal tile and its transpose, as 16 x 16
// column-major matrices (2 kTile floats per tile), so a solve's diagonal
// step is a small matrix-vector product, not a chain of scalar divisions.
void InvertDiagonalTiles(const float* a, long nb, float* inverses) {
  for (long J = 0; J < nb; ++J) {
    const float* d = a + TileOffset(nb, J, J);  // d[c * kT + i] = L(i, c)
    float* inv = inverses + 2 * J * kTile;
    float* inv_t = inv + kTile;
    // Column k of D^{-1}: forward substitution on e_k.
    for (long k = 0; k < kT; ++k) {
      float* z = inv + k * kT;
      for (long i = 0; i < k; ++i) z[i] = 0.0f;
      z[k] = 1.0f / d[k * kT + k];
      for (long i = k + 1; i < kT; ++i) {
        float t = 0.0f;
        for (long p = k; p < i; ++p) t += d[p * kT + i] * z[p];
        z[i] = -t / d[i * kT + i];
      }
    }
    for (long c = 0; c < kT; ++c) {
      for (long i = 0; i < kT; ++i) inv_t[c * kT + i] = inv[i * kT + c];
    }
  }
}

// out = M t for a 16 x 16 column-major M and t, out as kVectors vectors;
// two accumulators each (half the FMA latency chain).
inline void TileProduct(const float* m, const V* t, V* out) {
  V acc[kVectors][2];
  for (long v = 0; v < kVectors; ++v) acc[v][0] = acc[v][1] = Zero();
  for (int c = 0; c < kT; ++c) {
    const V b = Lane(t[c / kW], c % kW);
    for (long v = 0; v < kVectors; ++v)
      acc[v][c & 1] = Fmadd(Load(m + c * kT + v * kW), b, acc[v][c & 1]);
  }
  for (long v = 0; v < kVectors; ++v) out[v] = Add(acc[v][0], acc[v][1]);
}

// x = (L L^T)^{-1} x, x of length n = 16 nb (zero in the padding). Forward
// by panels: the diagonal tile by D^{-1}, the tiles below by 16-column
// axpys; backward over the same panels with the tiles below as dot products
// (kW columns at a time), then D^{-T}. Each triangular solve streams through
// the factor once.
void Solve(const float* a, const float* inverses, long nb, float* x) {
  const long n = nb * kT;
  for (long J = 0; J < nb; ++J) {
    const long j0 = J * kT;
    V t[kVectors], y[kVectors];
    for (long v = 0; v < kVectors; ++v) t[v] = Load(x + j0 + v * kW);
    TileProduct(inverses + 2 * J * kTile, t, y);
    for (long v = 0; v < kVectors; ++v) Store(x + j0 + v * kW, y[v]);
    // kW columns at a time: their broadcasts stay in registers (AVX2 has
    // 16, not 32).
    for (long h = 0; h < kVectors; ++h) {
      V b[kW];
      for (int c = 0; c < kW; ++c) b[c] = Lane(y[h], c);
      const float* tile = a + TileOffset(nb, J, J) + kTile + h * kW * kT;
      for (long i = j0 + kT; i < n; i += kT, tile += kTile) {
        for (long v = 0; v < kVectors; ++v) {
          V acc0 = Load(x + i + v * kW), acc1 = Zero();
          for (int c = 0; c < kW; c += 2) {
            acc0 = Fnmadd(Load(tile + c * kT + v * kW), b[c], acc0);
            acc1 = Fnmadd(Load(tile + (c + 1) * kT + v * kW), b[c + 1], acc1);
          }
          Store(x + i + v * kW, Add(acc0, acc1));
        }
      }
    }
  }
  for (long J = nb - 1; J >= 0; --J) {
    const long j0 = J * kT;
    V t[kVectors];
    for (long h = 0; h < kVectors; ++h) {  // columns j0 + h kW + [0, kW)
      V acc[kW];
      for (int c = 0; c < kW; ++c) acc[c] = Zero();
      const float* tile = a + TileOffset(nb, J, J) + kTile + h * kW * kT;
      for (long i = j0 + kT; i < n; i += kT, tile += kTile) {
        for (long v = 0; v < kVectors; ++v) {
          const V xv = Load(x + i + v * kW);
          for (int c = 0; c < kW; ++c)
            acc[c] = Fmadd(Load(tile + c * kT + v * kW), xv, acc[c]);
        }
      }
      t[h] = Sub(Load(x + j0 + h * kW), TransposeReduce(acc));
    }
    V out[kVectors];
    TileProduct(inverses + 2 * J * kTile + kTile, t, out);
    for (long v = 0; v < kVectors; ++v) Store(x + j0 + v * kW, out[v]);
  }
}
