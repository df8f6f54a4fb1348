#include "sdp/internal/preconditioner.h"

#include <algorithm>
#include <cfloat>
#include <tuple>
#include <utility>
#include <vector>

#include "sdp/internal/manifold.h"
#include "sdp/internal/row_axpy.h"
#include "sdp/internal/sparse_solve.h"

namespace ceres_ik {
namespace sdp {
namespace internal {
namespace {
constexpr double kMaxJacobianRatio = 2.0;
// Dense Cholesky of c / sigma I + J_t J_t^T when its sparse factor fills
// more than this fraction of the triangle, for m in [kMinDenseGram,
// kMaxDenseGram] (below, both are cheap): the sparse factorisation then does
// about as many flops as the dense one, without blocking (theta2, m = 497,
// fill 44%: 320 -> 225 ms CPU; theta1, 27%, and the IK hand, 31%, stay
// sparse).
constexpr double kDenseFill = 0.35;
constexpr int kMinDenseGram = 100, kMaxDenseGram = 2000;
// A dense factor is computed and applied in single precision when c / sigma
// >= kSingleMargin * FLT_EPSILON * max_a G_aa. With G~ = G + E the matrix
// the rounded factor and solves stand for, I - J^T G~^{-1} J is positive
// definite iff c / sigma I + E is: the backward error E of the single
// precision Cholesky and solves (observed ~ FLT_EPSILON max_a G_aa times a
// small factor; the worst-case bound m^2 FLT_EPSILON is far off) must stay
// below the regularisation c / sigma. theta2's set-ups have c / sigma >= 2e-3
// max_a G_aa, qap5's >= 1e-3; a set-up below the margin is in double.
constexpr double kSingleMargin = 1e3;
}  // namespace

void PenaltyPreconditioner::BuildStructure() {
  const int m = model_.num_alm(), K = model_.num_blocks();
  ranks_.assign(K, 0);
  for (int k = 0; k < K; ++k) ranks_[k] = model_.block(k).rank;
  // a^T Y = 0 couples all rows of a block in the projection, so J_t is
  // dense on such a block. Used only while applying M^{-1} costs about as
  // much as a Hessian-vector product: nnz(J_t) <= kMaxJacobianRatio sum_k
  // (positions + constraint entries) r_k (IK hand: 0.97; theta1 with the
  // trace sphere projected: 3.8, and the Woodbury solve then cost more than
  // it saved, 1.3 -> 4.2 s).
  // A trace group (the Frobenius sphere, theta*) is left out of the
  // projection of J's rows: the component of row i along the unit normal
  // Y / |Y| is 2 <A_i, X> / |Y|, i.e. O(residual_i) for the b_i = 0
  // constraints that share a block with a trace constraint, so the rows of
  // J itself (sparse) stand in for those of J_t (dense on the block), and
  // Apply projects its result: P M^{-1} P is positive definite on the
  // tangent space whatever M is.
  long budget = 0;
  std::vector<char> whole(K, 0), trace(K, 0);
  project_output_ = false;
  for (int k = 0; k < K; ++k) {
    const Block& b = model_.block(k);
    budget += static_cast<long>(b.prow.size() + b.cidx.size()) * b.rank;
    whole[k] = b.lin.size() > 0;
    for (const Group& g : b.groups) trace[k] = trace[k] || g.trace;
    project_output_ = project_output_ || (trace[k] && !whole[k]);
  }
  // Terms per constraint (the transpose of the blocks' position lists).
  std::vector<std::vector<Term>> terms(m);
  for (int k = 0; k < K; ++k) {
    const Block& b = model_.block(k);
    for (size_t p = 0; p < b.prow.size(); ++p) {
      const int i = b.prow[p], j = b.pcol[p];
      for (int q = b.pstart[p]; q < b.pstart[p + 1]; ++q) {
        Term t;
        t.block = k;
        t.i = i;
        t.j = j;
        t.v = (i == j ? 1.0 : 2.0) * b.cval[q];
        terms[b.cidx[q]].push_back(t);
      }
    }
  }
  term_start_.assign(1, 0);
  terms_.clear();
  unit_start_.assign(1, 0);
  units_.clear();
  long num_values = 0;
  for (int a = 0; a < m; ++a) {
    std::vector<std::tuple<int, int, int, int>> units;  // block, start, ...
    for (const Term& t : terms[a]) {
      terms_.push_back(t);
      const Block& b = model_.block(t.block);
      for (int row : {t.i, t.j}) {
        if (whole[t.block]) {
          units.emplace_back(t.block, 0, b.n, -2);
        } else if (b.row_group[row] >= 0 && !trace[t.block]) {
          const Group& g = b.groups[b.row_group[row]];
          units.emplace_back(t.block, g.start, g.size, b.row_group[row]);
        } else {
          units.emplace_back(t.block, row, 1, -1);
        }
      }
    }
    term_start_.push_back(static_cast<int>(terms_.size()));
    std::sort(units.begin(), units.end());
    units.erase(std::unique(units.begin(), units.end()), units.end());
    for (const auto& u : units) {
      Unit unit;
      std::tie(unit.block, unit.start, unit.size, unit.group) = u;
      const Block& b = model_.block(unit.block);
      unit.var_begin = b.offset + unit.start * b.rank;
      unit.length = unit.size * b.rank;
      unit.value_begin = static_cast<int>(num_values);
      num_values += unit.length;
      units_.push_back(unit);
    }
    unit_start_.push_back(static_cast<int>(units_.size()));
    if (num_values > kMaxJacobianRatio * budget) break;
  }
  applicable_ = num_values <= kMaxJacobianRatio * budget;
  if (!applicable_) {
    terms_.clear();
    units_.clear();
    return;
  }
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(num_values);
  for (int a = 0; a < m; ++a) {
    for (int u = unit_start_[a]; u < unit_start_[a + 1]; ++u) {
      for (int v = 0; v < units_[u].length; ++v)
        trip.emplace_back(a, units_[u].var_begin + v, 1.0);
    }
  }
  jt_.resize(m, model_.num_vars());
  jt_.setFromTriplets(trip.begin(), trip.end());
  BuildGramPattern();
  BuildGather();
  scratch_.resize(K);
  for (int k = 0; k < K; ++k)
    scratch_[k].setZero(model_.block(k).n, model_.block(k).rank);
  analyzed_nonzeros_ = -1;
  dense_ = false;
}

// Apply's J_t^T w as one gather per variable range (the scatter "for each
// a, each unit u of a: z_range(u) -= w_a v_u" with the range in registers,
// the same terms in the same order: the same bits). Needs every range to be
// either equal to or disjoint from every other (true by construction, see
// BuildGramPattern; checked, else Apply keeps the scatter).
void PenaltyPreconditioner::BuildGather() {
  gather_ranges_.clear();
  gather_start_.assign(1, 0);
  gather_a_.clear();
  gather_value_.clear();
  const int nv = model_.num_vars();
  std::vector<int> owner(nv, -1);           // range index of each variable
  std::vector<std::pair<int, int>> ranges;  // (var_begin, length)
  std::vector<int> unit_range(units_.size());
  for (size_t u = 0; u < units_.size(); ++u) {
    const Unit& unit = units_[u];
    if (unit.length < 1) return;
    const int o = owner[unit.var_begin];
    if (o >= 0) {
      if (ranges[o].first != unit.var_begin ||
          ranges[o].second != unit.length) {
        return;
      }
      unit_range[u] = o;
      continue;
    }
    for (int v = 0; v < unit.length; ++v) {
      if (owner[unit.var_begin + v] >= 0) return;
      owner[unit.var_begin + v] = static_cast<int>(ranges.size());
    }
    unit_range[u] = static_cast<int>(ranges.size());
    ranges.emplace_back(unit.var_begin, unit.length);
  }
  std::vector<int> count(ranges.size() + 1, 0);
  for (int ur : unit_range) ++count[ur + 1];
  for (size_t i = 0; i < ranges.size(); ++i) count[i + 1] += count[i];
  gather_a_.resize(units_.size());
  gather_value_.resize(units_.size());
  std::vector<int> fill(count.begin(), count.end() - 1);
  const int m = static_cast<int>(unit_start_.size()) - 1;
  for (int a = 0; a < m; ++a) {  // a, then u ascending: the scatter's order
    for (int u = unit_start_[a]; u < unit_start_[a + 1]; ++u) {
      const int k = fill[unit_range[u]]++;
      gather_a_[k] = a;
      gather_value_[k] = units_[u].value_begin;
    }
  }
  gather_ranges_ = std::move(ranges);
  gather_start_ = std::move(count);
}

void PenaltyPreconditioner::BuildGramPattern() {
  // Units of different constraints either cover the same variables or none
  // (a unit is a whole block, a group or a row, fixed per block and row), so
  // (J_t J_t^T)_ab is the sum, over the units a and b share, of the dot
  // products of their values.
  const int m = model_.num_alm();
  std::vector<std::tuple<int, int, int, int>> uses;  // var_begin, a, ...
  for (int a = 0; a < m; ++a) {
    for (int u = unit_start_[a]; u < unit_start_[a + 1]; ++u)
      uses.emplace_back(units_[u].var_begin, a, units_[u].value_begin,
                        units_[u].length);
  }
  std::sort(uses.begin(), uses.end());
  std::vector<Eigen::Triplet<double>> trip;
  for (int a = 0; a < m; ++a) trip.emplace_back(a, a, 0.0);
  std::vector<std::pair<int, int>> pairs;  // indices into uses
  for (size_t s = 0; s < uses.size();) {
    size_t e = s;
    while (e < uses.size() && std::get<0>(uses[e]) == std::get<0>(uses[s])) ++e;
    for (size_t i = s; i < e; ++i) {
      for (size_t j = i; j < e; ++j) {
        const int a = std::get<1>(uses[i]), b = std::get<1>(uses[j]);
        trip.emplace_back(std::max(a, b), std::min(a, b), 0.0);
        pairs.emplace_back(static_cast<int>(i), static_cast<int>(j));
      }
    }
    s = e;
  }
  gram_.resize(m, m);
  gram_.setFromTriplets(trip.begin(), trip.end());
  gram_.makeCompressed();
  const auto index = [&](int r, int c) {
    const int* begin = gram_.innerIndexPtr() + gram_.outerIndexPtr()[c];
    const int* end = gram_.innerIndexPtr() + gram_.outerIndexPtr()[c + 1];
    return static_cast<int>(std::lower_bound(begin, end, r) -
                            gram_.innerIndexPtr());
  };
  gram_terms_.clear();
  for (const auto& [i, j] : pairs) {
    const int a = std::get<1>(uses[i]), b = std::get<1>(uses[j]);
    GramTerm t;
    t.value = index(std::max(a, b), std::min(a, b));
    t.first = std::get<2>(uses[i]);
    t.second = std::get<2>(uses[j]);
    t.length = std::get<3>(uses[i]);
    gram_terms_.push_back(t);
  }
  gram_diagonal_.resize(m);
  for (int a = 0; a < m; ++a) gram_diagonal_[a] = index(a, a);
}

bool PenaltyPreconditioner::Setup(const Eigen::VectorXd& x, double sigma,
                                  double c) {
  const int m = model_.num_alm(), K = model_.num_blocks();
  if (m == 0) return false;
  bool same = static_cast<int>(ranks_.size()) == K;
  for (int k = 0; same && k < K; ++k) same = ranks_[k] == model_.block(k).rank;
  if (!same || (applicable_ && jt_.cols() != model_.num_vars()))
    BuildStructure();
  if (!applicable_) return false;
  double* values = jt_.valuePtr();
  for (int a = 0; a < m; ++a) {
    for (int t = term_start_[a]; t < term_start_[a + 1]; ++t) {
      const Term& term = terms_[t];
      const auto Yk = model_.Y(x, term.block);
      RowMatrix& V = scratch_[term.block];
      const int n = static_cast<int>(V.cols());
      RowAxpy(term.v, Yk.data() + term.j * n, V.data() + term.i * n, n);
      RowAxpy(term.v, Yk.data() + term.i * n, V.data() + term.j * n, n);
    }
    for (int u = unit_start_[a]; u < unit_start_[a + 1]; ++u) {
      const Unit& unit = units_[u];
      const Block& b = model_.block(unit.block);
      const auto Yk = model_.Y(x, unit.block);
      RowMatrix& V = scratch_[unit.block];
      Factor Vk(V.data(), V.rows(), V.cols());
      if (unit.group == -2) {
        ProjectToTangent(b, Yk, Vk);
      } else if (unit.group >= 0) {
        ProjectGroup(b.groups[unit.group], Yk, Vk);
      }
      const int len = unit.size * b.rank;
      Eigen::Map<Eigen::VectorXd>(values, len) =
          Eigen::Map<const Eigen::VectorXd>(V.data() + unit.start * b.rank,
                                            len);
      values += len;
    }
    for (int u = unit_start_[a]; u < unit_start_[a + 1]; ++u) {
      const Unit& unit = units_[u];
      scratch_[unit.block].middleRows(unit.start, unit.size).setZero();
    }
  }
  // The lower triangle of c / sigma I + J_t J_t^T on its fixed pattern
  // (BuildGramPattern; the sparse product jt_ * jt_^T was ~4% of theta1).
  // Summed one product at a time over the shared variables in increasing
  // order, as the sparse product did: the same values bit for bit. (Eigen's
  // packet dot instead sent cmu_12_02_01_all_frame251 down another path,
  // 2.6 -> 22 s; docs/sdp_solver.md Sec. 7.11.)
  {
    double* g = gram_.valuePtr();
    std::fill(g, g + gram_.nonZeros(), 0.0);
    const double* v = jt_.valuePtr();
    for (const GramTerm& t : gram_terms_) {
      const double* p = v + t.first;
      const double* q = v + t.second;
      double sum = g[t.value];
      for (int i = 0; i < t.length; ++i) sum += p[i] * q[i];
      g[t.value] = sum;
    }
    for (int a = 0; a < m; ++a) g[gram_diagonal_[a]] += c / sigma;
  }
  w_.resize(m);
  u_.resize(m);
  dense_active_ = dense_;
  if (dense_) {
    setup_flops_ = m * (m + 1.0) * (m + 2.0) / 6.0;
    return FactorizeDense(c / sigma);
  }
  if (gram_.nonZeros() != analyzed_nonzeros_) {
    llt_.analyzePattern(gram_);
    analyzed_nonzeros_ = gram_.nonZeros();
  }
  llt_.factorize(gram_);
  {
    const auto& L = llt_.matrixL().nestedExpression();
    setup_flops_ = 0.0;
    for (int j = 0; j < L.outerSize(); ++j) {
      const double c = L.outerIndexPtr()[j + 1] - L.outerIndexPtr()[j];
      setup_flops_ += c * c;
    }
  }
  // A factor with much fill (theta2: 44% of the triangle for m = 497; J_t
  // J_t^T has the pattern of the line graph of a random graph) is faster
  // dense from the next Setup on: blocked factorisation and solves.
  if (llt_.info() == Eigen::Success && m >= kMinDenseGram &&
      m <= kMaxDenseGram &&
      static_cast<double>(llt_.matrixL().nestedExpression().nonZeros()) >
          kDenseFill * 0.5 * m * (m + 1.0)) {
    dense_ = true;
  }
  return llt_.info() == Eigen::Success;
}

bool PenaltyPreconditioner::FactorizeDense(double regularization) {
  // Straight from the sparse lower triangle into the kept dense storage
  // (a dense double copy and its float cast were ~3 MB of fresh pages per
  // set-up on theta2); the float entries are the same casts as before.
  const int m = static_cast<int>(gram_.rows());
  const double* g = gram_.valuePtr();
  double max_diagonal = g[gram_diagonal_[0]];
  for (int a = 1; a < m; ++a)
    max_diagonal = std::max(max_diagonal, g[gram_diagonal_[a]]);
  single_ = regularization >= kSingleMargin * FLT_EPSILON * max_diagonal;
  if (single_) {
    dense_single_.SetZero(m);
    const int* outer = gram_.outerIndexPtr();
    const int* inner = gram_.innerIndexPtr();
    for (int j = 0; j < m; ++j) {
      for (int p = outer[j]; p < outer[j + 1]; ++p)
        dense_single_(inner[p], j) = static_cast<float>(g[p]);
    }
    if (dense_single_.Factorize()) return true;
    single_ = false;  // not positive definite in single precision
  }
  dense_gram_ = gram_;
  dense_llt_.compute(dense_gram_);
  return dense_llt_.info() == Eigen::Success;
}

void PenaltyPreconditioner::Apply(const Eigen::VectorXd& r,
                                  Eigen::VectorXd* z) {
  // w = G^{-1} J_t r with G = P^T L L^T P, without temporaries.
  const int m = static_cast<int>(jt_.rows());
  // J_t row a is a list of contiguous variable ranges (Unit).
  const double* values = jt_.valuePtr();
  for (int a = 0; a < m; ++a) {
    double s = 0.0;
    for (int u = unit_start_[a]; u < unit_start_[a + 1]; ++u) {
      const Unit& unit = units_[u];
      s += RowDot(values + unit.value_begin, r.data() + unit.var_begin,
                  unit.length);
    }
    w_(a) = s;
  }
  if (dense_active_ && single_) {
    // CG stays in double: only the preconditioner is approximate.
    w_single_ = w_.cast<float>();
    dense_single_.SolveInPlace(w_single_.data());
    w_ = w_single_.cast<double>();
  } else if (dense_active_) {
    dense_llt_.solveInPlace(w_);
  } else {
    const auto& perm = llt_.permutationP().indices();
    for (int a = 0; a < m; ++a) u_(perm(a)) = w_(a);
    const auto& L = llt_.matrixL().nestedExpression();
    FactorLowerSolve(L, false, u_.data());
    // In Eigen's order: the IK relaxations' paths are sensitive to the
    // rounding here (with partial sums hand_all_noisy_3 no longer converged
    // in 10 s, 1.9 s before; docs/sdp_solver.md Sec. 7.11).
    FactorLowerTransposeSolve(L, false, u_.data(), false);
    for (int a = 0; a < m; ++a) w_(a) = u_(perm(a));
  }
  *z = r;
  if (!gather_ranges_.empty()) {
    neg_w_.resize(m);
    for (int a = 0; a < m; ++a) neg_w_[a] = -w_(a);
    for (size_t g = 0; g < gather_ranges_.size(); ++g) {
      const int b = gather_start_[g], e = gather_start_[g + 1];
      GatherRow(neg_w_.data(), gather_a_.data() + b, gather_value_.data() + b,
                e - b, values, z->data() + gather_ranges_[g].first,
                gather_ranges_[g].second);
    }
    return;
  }
  for (int a = 0; a < m; ++a) {
    for (int u = unit_start_[a]; u < unit_start_[a + 1]; ++u) {
      const Unit& unit = units_[u];
      // z - w v elementwise, as the Eigen expression did.
      RowAxpy(-w_(a), values + unit.value_begin, z->data() + unit.var_begin,
              unit.length);
    }
  }
}

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik
