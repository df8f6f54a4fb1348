// Model::Build: compiles a Problem into blocks, row groups kept by the
// manifold and scaled ALM constraints (docs/sdp_solver.md Sec. 1-3.1).
#include "sdp/internal/model.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <tuple>
#include <utility>

namespace ceres_ik {
namespace sdp {
namespace internal {

namespace {

// +1 if A (merged triplets, all blocks) is PSD, -1 if NSD, 0 otherwise or
// when too large to check densely. A constraint <A, X> = 0 with a
// semidefinite A (gpp*: <J, X> = 0, i.e. Y^T e = 0) forces A X = 0: like a
// hinge axis its gradient vanishes on the feasible set, and any multiplier
// beyond the optimal one in the direction that adds a PSD term to S is dual
// optimal (docs/sdp_solver.md Sec. 3.1).
int SemidefiniteSign(const MergedEntries& merged) {
  if (merged.empty()) return 0;
  // The sign of the diagonal; the diagonal positions (block, row) come out
  // sorted because merged is.
  std::vector<std::pair<int, int>> diag;
  int sign = 0;
  for (const MergedEntry& e : merged) {
    if (e.row == e.col && e.value != 0.0) {
      const int s = e.value > 0.0 ? 1 : -1;
      if (sign != 0 && s != sign) return 0;
      sign = s;
      diag.emplace_back(e.block, e.row);
    }
  }
  if (sign == 0) return 0;
  auto has_diag = [&](int k, int r) {
    return std::binary_search(diag.begin(), diag.end(), std::make_pair(k, r));
  };
  for (const MergedEntry& e : merged) {
    // An off-diagonal entry next to a zero diagonal: indefinite.
    if (e.row != e.col && e.value != 0.0 &&
        (!has_diag(e.block, e.row) || !has_diag(e.block, e.col)))
      return 0;
  }
  // One dense eigenvalue check per block on the rows it touches.
  size_t begin = 0;
  while (begin < merged.size()) {
    const int k = merged[begin].block;
    size_t end = begin;
    std::vector<int> rows;
    for (; end < merged.size() && merged[end].block == k; ++end) {
      rows.push_back(merged[end].row);
      rows.push_back(merged[end].col);
    }
    std::sort(rows.begin(), rows.end());
    rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
    const int nk = static_cast<int>(rows.size());
    if (nk > kMaxLeastSquaresBlock) return 0;
    if (nk > 1) {
      auto local = [&](int r) {
        return static_cast<int>(std::lower_bound(rows.begin(), rows.end(), r) -
                                rows.begin());
      };
      Eigen::MatrixXd A = Eigen::MatrixXd::Zero(nk, nk);
      for (size_t q = begin; q < end; ++q) {
        const int a = local(merged[q].row), b = local(merged[q].col);
        A(a, b) = A(b, a) = sign * merged[q].value;
      }
      const Eigen::VectorXd ev = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(
                                     A, Eigen::EigenvaluesOnly)
                                     .eigenvalues();
      if (ev(0) < -1e-12 * std::max(1.0, ev(nk - 1)) * nk) return 0;
    }
    begin = end;
  }
  return sign;
}

}  // namespace

void MergeTriplets(const std::vector<Triplet>& triplets, MergedEntries* out) {
  out->clear();
  out->reserve(triplets.size());
  for (const Triplet& t : triplets)
    out->push_back(MergedEntry{t.block, t.row, t.col, t.value});
  auto key = [](const MergedEntry& e) {
    return std::make_tuple(e.block, e.row, e.col);
  };
  auto less = [&](const MergedEntry& a, const MergedEntry& b) {
    return key(a) < key(b);
  };
  // Stable, so that duplicates are summed in the order given. Most
  // constraints have a handful of entries: insertion sort, no buffer.
  if (out->size() <= 32) {
    for (size_t i = 1; i < out->size(); ++i) {
      const MergedEntry e = (*out)[i];
      size_t j = i;
      for (; j > 0 && less(e, (*out)[j - 1]); --j) (*out)[j] = (*out)[j - 1];
      (*out)[j] = e;
    }
  } else {
    std::stable_sort(out->begin(), out->end(), less);
  }
  size_t w = 0;
  for (size_t r = 0; r < out->size(); ++r) {
    if (w > 0 && key((*out)[w - 1]) == key((*out)[r])) {
      (*out)[w - 1].value += (*out)[r].value;
    } else {
      (*out)[w++] = (*out)[r];
    }
  }
  out->resize(w);
}

// A constraint <A, X> = b with A supported on one off-diagonal block
// X_PQ between two identity groups of the same scale t is a boundary
// constraint when b equals the largest value <A, X> can take on the
// manifold, 2 t ||M||_* (M the P x Q part of A; ||Y_P Y_Q^T||_2 <= t). Then
// h = <A, X> - b <= 0 holds for every factor, h = 0 means Y_P^T u = Y_Q^T v
// (linear in Y, e.g. a hinge axis), and grad h = 0 on the feasible set: the
// quadratic penalty alone restores feasibility only like |h|^(3/2), while
// the multiplier term -y h with y > 0 is a quadratic well around it. Any
// y >= max(0, y*) is optimal for such a constraint (adding delta > 0 to y
// adds delta * w w^T >= 0 to S after the group multipliers absorb the
// diagonal part), so the solver may start its multiplier high.
bool Model::IsBoundaryConstraint(const MergedEntries& merged,
                                 double rhs) const {
  if (merged.empty() || !(rhs > 0.0)) return false;
  const int k = merged.front().block;
  const Block& blk = blocks_[k];
  if (blk.diagonal) return false;
  int gp = -1, gq = -1;
  for (const MergedEntry& e : merged) {
    const int r = e.row, c = e.col;
    if (e.block != k || r == c) return false;
    int a = blk.row_group[r], b = blk.row_group[c];
    if (a < 0 || b < 0 || a == b) return false;
    if (gp < 0) {
      gp = a;
      gq = b;
    }
    if (!((a == gp && b == gq) || (a == gq && b == gp))) return false;
  }
  const Group& P = blk.groups[gp];
  const Group& Q = blk.groups[gq];
  if (P.trace || Q.trace || P.scale != Q.scale) return false;
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(P.size, Q.size);
  for (const MergedEntry& e : merged) {
    if (blk.row_group[e.row] == gp) {
      M(e.row - P.start, e.col - Q.start) += e.value;
    } else {
      M(e.col - P.start, e.row - Q.start) += e.value;
    }
  }
  const double nuclear =
      Eigen::JacobiSVD<Eigen::MatrixXd>(M).singularValues().sum();
  return rhs >= 2.0 * P.scale * nuclear * (1.0 - 1e-9);
}
// A semidefinite <A, X> = 0 on one PSD block with rank-one A = s a a^T
// means a^T Y = 0: linear in Y, so the manifold keeps it exactly (Block::lin)
// when the block's other manifold rows are single-row spheres (gpp*:
// diag(X) = 1, <J, X> = 0). The constraint stays in the augmented
// Lagrangian for its multiplier (its residual is then ~1e-16).
void Model::SetLinearConstraint(const MergedEntries& merged) {
  const int k = merged.front().block;
  Block& blk = blocks_[k];
  if (blk.diagonal || blk.lin.size() > 0 || blk.n > kMaxLeastSquaresBlock)
    return;
  for (const Group& g : blk.groups)
    if (g.trace || g.size != 1) return;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(blk.n, blk.n);
  for (const MergedEntry& e : merged) {
    if (e.block != k) return;
    A(e.row, e.col) = A(e.col, e.row) = e.value;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(A);
  const Eigen::VectorXd& ev = es.eigenvalues();
  // The eigenvalue of largest magnitude, the others ~0.
  const int top = std::fabs(ev(0)) > std::fabs(ev(blk.n - 1)) ? 0 : blk.n - 1;
  const double big = std::fabs(ev(top));
  if (!(big > 0.0)) return;
  for (int i = 0; i < blk.n; ++i)
    if (i != top && std::fabs(ev(i)) > 1e-12 * big * blk.n) return;
  blk.lin = es.eigenvectors().col(top).normalized();
}

// LP variables whose constraint column is far from unit norm after the row
// scaling (arch0: a slack with coefficient 1 in a row whose PSD entries
// reach 4900, i.e. 2e-4 scaled) are rescaled, x_j = s_j x'_j with s_j =
// 1 / ||column j||, so that the squared-slack factor v'_j = sqrt(x'_j) is
// O(1) like the PSD factors. Columns with norms in [0.1, 10] are left alone.
// C_k = cu diag(cs) cu^T when C_k is at least half dense and of a rank q
// small enough that applying it through the factors (2 q n r flops) costs
// less than half of the positions it removes from the per-iteration loops
// (4 r flops each), at most kMaxLowRankObjective. The row space of C_k is
// found by Gram-Schmidt over its rows, stopped as soon as the rank exceeds
// the limit (O(n q^2) then), and the factorisation is accepted only if it
// reproduces every entry to kLowRankObjectiveTolerance. theta*: C = J, q = 1
// (theta1: 1275 positions, 103 with constraints).
void Model::DetectLowRankObjective(Block* blk) const {
  constexpr int kMaxLowRankObjective = 8;
  constexpr double kLowRankObjectiveTolerance = 1e-13;
  if (blk->diagonal) return;
  const int n = blk->n, np = static_cast<int>(blk->prow.size());
  std::vector<int> alm_pos;
  int c_only = 0;
  for (int p = 0; p < np; ++p) {
    if (blk->pstart[p] < blk->pstart[p + 1]) {
      alm_pos.push_back(p);
    } else if (blk->pc[p] != 0.0) {
      ++c_only;
    }
  }
  const int q_max = std::min(kMaxLowRankObjective, c_only / (2 * n));
  if (q_max < 1 || 4L * c_only < static_cast<long>(n) * (n + 1)) return;
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(n, n);
  for (int p = 0; p < np; ++p) {
    C(blk->prow[p], blk->pcol[p]) = blk->pc[p];
    C(blk->pcol[p], blk->prow[p]) = blk->pc[p];
  }
  const double cmax = C.cwiseAbs().maxCoeff();
  if (!(cmax > 0.0)) return;
  Eigen::MatrixXd Q(n, 0);
  for (int i = 0; i < n; ++i) {
    Eigen::VectorXd v = C.col(i);
    for (int pass = 0; pass < 2; ++pass) v -= Q * (Q.transpose() * v);
    const double nv = v.norm();
    if (!(nv > 1e-10 * cmax)) continue;
    if (Q.cols() == q_max) return;
    Q.conservativeResize(n, Q.cols() + 1);
    Q.col(Q.cols() - 1) = v / nv;
  }
  const Eigen::MatrixXd M = Q.transpose() * C * Q;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(M);
  const Eigen::MatrixXd cu = Q * eig.eigenvectors();
  const Eigen::VectorXd cs = eig.eigenvalues();
  const double err =
      (C - cu * cs.asDiagonal() * cu.transpose()).cwiseAbs().maxCoeff();
  if (!(err <= kLowRankObjectiveTolerance * cmax)) return;
  blk->cu = cu;
  blk->cs = cs;
  blk->alm_pos = alm_pos;
}

void Model::BuildRowIncidence(Block* blk) {
  const int n = blk->n;
  std::vector<int> visited;
  if (blk->low_rank_c()) {
    visited = blk->alm_pos;
  } else {
    visited.resize(blk->prow.size());
    for (size_t p = 0; p < visited.size(); ++p)
      visited[p] = static_cast<int>(p);
  }
  blk->inc_start.assign(n + 1, 0);
  for (int p : visited) {
    ++blk->inc_start[blk->prow[p] + 1];
    if (blk->prow[p] != blk->pcol[p]) ++blk->inc_start[blk->pcol[p] + 1];
  }
  for (int i = 0; i < n; ++i) blk->inc_start[i + 1] += blk->inc_start[i];
  blk->inc_pos.resize(blk->inc_start[n]);
  blk->inc_partner.resize(blk->inc_start[n]);
  std::vector<int> fill(blk->inc_start.begin(), blk->inc_start.end() - 1);
  for (int p : visited) {  // increasing p: each row's list is in p order
    const int r = blk->prow[p], c = blk->pcol[p];
    blk->inc_pos[fill[r]] = p;
    blk->inc_partner[fill[r]++] = c;
    if (r != c) {
      blk->inc_pos[fill[c]] = p;
      blk->inc_partner[fill[c]++] = r;
    }
  }
}

void Model::ScaleLpColumns(Block* blk) {
  if (!blk->diagonal) return;
  const int np = static_cast<int>(blk->prow.size());
  std::vector<double> s(blk->n, 1.0);
  bool any = false;
  for (int p = 0; p < np; ++p) {
    double n2 = 0.0;
    for (int q = blk->pstart[p]; q < blk->pstart[p + 1]; ++q)
      n2 += blk->cval[q] * blk->cval[q];
    if (!(n2 > 0.0)) continue;
    const double nrm = std::sqrt(n2);
    if (nrm >= 0.1 && nrm <= 10.0) continue;
    const double sj = 1.0 / nrm;
    s[blk->prow[p]] = sj;  // C's entries: SetObjectiveValues
    for (int q = blk->pstart[p]; q < blk->pstart[p + 1]; ++q)
      blk->cval[q] *= sj;
    any = true;
  }
  if (any) blk->var_scale = s;
}

// Identity sub-blocks written out as single-entry constraints (an SDPA
// file of a problem with identity sub-blocks, docs/sdp_solver.md Sec. 1):
// a maximal run of consecutive rows s..s+p-1 of a PSD block, each with a
// constraint a X_ii = b (the same t = b / a > 0) and, for every pair, a
// constraint v X_ij = 0, is the group X_I = t I_p (a scaled Stiefel
// manifold). Runs of one row are left to the sphere detection below.
void Model::DetectIdentityRuns(const Problem& problem) {
  const int m = problem.num_constraints();
  std::map<std::tuple<int, int, int>, int> zero;  // (block, i, j) -> constraint
  std::map<std::pair<int, int>, int> diag;        // (block, i) -> constraint
  for (int i = 0; i < m; ++i) {
    const auto& e = problem.constraint_entries(i);
    if (e.size() != 1 || e[0].value == 0.0) continue;
    const Triplet& t = e[0];
    if (blocks_[t.block].diagonal) continue;
    if (t.row == t.col) {
      if (problem.rhs(i) / t.value > 0.0)
        diag.emplace(std::make_pair(t.block, t.row), i);
    } else if (problem.rhs(i) == 0.0) {
      zero.emplace(std::make_tuple(t.block, t.row, t.col), i);
    }
  }
  if (zero.empty()) return;
  auto scale_of = [&](int c) {
    const Triplet& t = problem.constraint_entries(c)[0];
    return problem.rhs(c) / t.value;
  };
  for (size_t k = 0; k < blocks_.size(); ++k) {
    Block& blk = blocks_[k];
    const int kk = static_cast<int>(k);
    int s = 0;
    while (s < blk.n) {
      const auto ds = diag.find({kk, s});
      if (blk.row_group[s] != -1 || ds == diag.end()) {
        ++s;
        continue;
      }
      const double t = scale_of(ds->second);
      int end = s + 1;
      while (end < blk.n && blk.row_group[end] == -1) {
        const auto de = diag.find({kk, end});
        if (de == diag.end() || scale_of(de->second) != t) break;
        bool all = true;
        for (int i = s; i < end && all; ++i)
          all = zero.count(std::make_tuple(kk, i, end)) > 0;
        if (!all) break;
        ++end;
      }
      if (end - s < 2) {
        ++s;
        continue;
      }
      Group g;
      g.start = s;
      g.size = end - s;
      g.scale = t;
      const int gi = static_cast<int>(blk.groups.size());
      for (int i = s; i < end; ++i) {
        blk.row_group[i] = gi;
        for (int j = i; j < end; ++j) {
          const int c = i == j ? diag.at({kk, i}) : zero.at({kk, i, j});
          Group::Entry en;
          en.constraint = c;
          en.u = i - s;
          en.v = j - s;
          en.coefficient = problem.constraint_entries(c)[0].value;
          g.entries.push_back(en);
          user_group_block_[c] = kk;
          user_group_index_[c] = gi;
        }
      }
      blk.groups.push_back(g);
      num_manifold_constraints_ += g.size * (g.size + 1) / 2;
      s = end;
    }
  }
}

bool Model::Build(const Problem& problem, bool boundary, std::string* error) {
  *this = Model();
  if (!problem.Validate(error)) return false;
  sense_ = problem.sense() == Sense::kMinimize ? 1.0 : -1.0;
  const int K = problem.num_blocks();
  const int m = problem.num_constraints();
  blocks_.assign(K, Block());
  for (int k = 0; k < K; ++k) {
    blocks_[k].n = problem.block_size(k);
    blocks_[k].diagonal = problem.block_type(k) == BlockType::kDiagonal;
    blocks_[k].row_group.assign(blocks_[k].n, -1);
  }
  // Identity sub-blocks given by the user.
  const auto& subs = problem.identity_subblocks();
  for (size_t s = 0; s < subs.size(); ++s) {
    Group g;
    g.start = subs[s].start;
    g.size = subs[s].size;
    g.scale = subs[s].scale;
    g.subblock = static_cast<int>(s);
    Block& blk = blocks_[subs[s].block];
    for (int r = g.start; r < g.start + g.size; ++r) {
      blk.row_group[r] = static_cast<int>(blk.groups.size());
    }
    blk.groups.push_back(g);
    num_manifold_constraints_ += g.size * (g.size + 1) / 2;
  }
  user_group_block_.assign(m, -1);
  user_group_index_.assign(m, -1);
  DetectIdentityRuns(problem);
  // Fixed diagonal entries a * X_jj = b (b / a > 0) become sphere rows.
  for (int i = 0; i < m; ++i) {
    const auto& e = problem.constraint_entries(i);
    if (e.size() != 1 || e[0].row != e[0].col || e[0].value == 0.0) continue;
    const double t = problem.rhs(i) / e[0].value;
    if (!(t > 0.0)) continue;
    Block& blk = blocks_[e[0].block];
    if (blk.row_group[e[0].row] != -1) continue;
    Group g;
    g.start = e[0].row;
    g.size = 1;
    g.scale = t;
    g.user_constraint = i;
    g.coefficient = e[0].value;
    blk.row_group[g.start] = static_cast<int>(blk.groups.size());
    user_group_block_[i] = e[0].block;
    user_group_index_[i] = static_cast<int>(blk.groups.size());
    blk.groups.push_back(g);
    ++num_manifold_constraints_;
  }
  // Trace constraints a * trace(X_k) = b (b / a > 0) on a PSD block
  // without other manifold rows become the Frobenius sphere.
  for (int i = 0; i < m; ++i) {
    if (user_group_block_[i] != -1) continue;
    const auto& e = problem.constraint_entries(i);
    if (e.empty()) continue;
    const int k = e[0].block;
    Block& blk = blocks_[k];
    if (blk.diagonal || !blk.groups.empty() ||
        static_cast<int>(e.size()) != blk.n || blk.n < 2) {
      continue;
    }
    std::vector<char> seen(blk.n, 0);
    bool ok = true;
    for (const Triplet& t : e) {
      if (t.block != k || t.row != t.col || t.value != e[0].value ||
          seen[t.row]) {
        ok = false;
        break;
      }
      seen[t.row] = 1;
    }
    const double t = problem.rhs(i) / e[0].value;
    if (!ok || !(t > 0.0)) continue;
    Group g;
    g.start = 0;
    g.size = blk.n;
    g.scale = t;
    g.trace = true;
    g.user_constraint = i;
    g.coefficient = e[0].value;
    for (int r = 0; r < blk.n; ++r) blk.row_group[r] = 0;
    user_group_block_[i] = k;
    user_group_index_[i] = 0;
    blk.groups.push_back(g);
    ++num_manifold_constraints_;
  }
  // ALM constraints and scaling.
  double bn2 = 0.0;
  for (int i = 0; i < m; ++i) bn2 += problem.rhs(i) * problem.rhs(i);
  for (const auto& s : subs) bn2 += s.size * s.scale * s.scale;
  b_norm_ = std::sqrt(bn2);
  std::vector<double> bvals;
  // The merged entries of every ALM constraint, kept for the positions.
  std::vector<MergedEntries> alm_merged;
  for (int i = 0; i < m; ++i) {
    if (user_group_block_[i] != -1) continue;
    // Frobenius norm of A_i (off-diagonal triplets count twice).
    alm_merged.emplace_back();
    MergedEntries& merged = alm_merged.back();
    MergeTriplets(problem.constraint_entries(i), &merged);
    double nrm2 = 0.0;
    for (const MergedEntry& e : merged) {
      nrm2 += (e.row != e.col ? 2.0 : 1.0) * e.value * e.value;
    }
    double a = nrm2 > 0.0 ? std::sqrt(nrm2) : 1.0;
    // <A, X> = 0 with A semidefinite (SemidefiniteSign): a boundary
    // constraint; stored with A NSD (a < 0 flips a PSD A) so that, as for
    // IsBoundaryConstraint, h = <A, X> <= 0 on every factor.
    const int sd_sign =
        boundary && problem.rhs(i) == 0.0 ? SemidefiniteSign(merged) : 0;
    if (sd_sign > 0) a = -a;
    semidefinite_.push_back(sd_sign != 0);
    if (sd_sign != 0) SetLinearConstraint(merged);
    alm_user_.push_back(i);
    alm_scale_.push_back(a);
    bvals.push_back(problem.rhs(i) / a);
  }
  b_ = Eigen::Map<Eigen::VectorXd>(bvals.data(), bvals.size());
  MergedEntries cmerged;
  MergeTriplets(problem.objective_entries(), &cmerged);
  // Positions per block: every (row, col) of C or of an ALM constraint, in
  // (block, row, col) order, the objective first (source -1) and then the
  // constraints touching it in ALM order.
  struct PositionEntry {
    int block, row, col, source;
    double value;
  };
  std::vector<PositionEntry> entries;
  for (const MergedEntry& e : cmerged) {
    entries.push_back({e.block, e.row, e.col, -1, 0.0});  // values: below
  }
  block_m_.assign(K, 0);
  for (int j = 0; j < num_alm(); ++j) {
    const MergedEntries& merged = alm_merged[j];
    std::vector<char> touched(K, 0);
    bool diag_positive = !merged.empty();
    double vmax = 0.0;
    for (const MergedEntry& e : merged) {
      const double v = e.value / alm_scale_[j];
      entries.push_back({e.block, e.row, e.col, j, v});
      touched[e.block] = 1;
      if (e.row != e.col || !(v > 0.0)) diag_positive = false;
      vmax = std::max(vmax, v);
    }
    for (int k = 0; k < K; ++k) block_m_[k] += touched[k];
    boundary_.push_back(
        boundary && (semidefinite_[j] ||
                     IsBoundaryConstraint(merged, problem.rhs(alm_user_[j]))));
    if (diag_positive) {
      trace_cons_.push_back(j);
      trace_weight_.push_back(1.0 / vmax);
    }
  }
  std::sort(entries.begin(), entries.end(),
            [](const PositionEntry& a, const PositionEntry& b) {
              return std::tie(a.block, a.row, a.col, a.source) <
                     std::tie(b.block, b.row, b.col, b.source);
            });
  for (int k = 0; k < K; ++k) blocks_[k].pstart.push_back(0);
  objective_positions_.clear();
  for (size_t q = 0; q < entries.size(); ++q) {
    const PositionEntry& e = entries[q];
    Block& blk = blocks_[e.block];
    const bool new_position = q == 0 || entries[q - 1].block != e.block ||
                              entries[q - 1].row != e.row ||
                              entries[q - 1].col != e.col;
    if (new_position) {
      blk.prow.push_back(e.row);
      blk.pcol.push_back(e.col);
      blk.pc.push_back(0.0);
      blk.pstart.push_back(static_cast<int>(blk.cidx.size()));
    }
    if (e.source < 0) {
      objective_positions_.emplace_back(e.block,
                                        static_cast<int>(blk.prow.size()) - 1);
    } else {
      blk.cidx.push_back(e.source);
      blk.cval.push_back(e.value);
      blk.pstart.back() = static_cast<int>(blk.cidx.size());
    }
  }
  for (int k = 0; k < K; ++k) {
    Block& blk = blocks_[k];
    block_m_[k] += static_cast<int>(blk.groups.size());
    num_groups_ += static_cast<int>(blk.groups.size());
    ScaleLpColumns(&blk);
  }
  for (char c : boundary_) num_boundary_ += c;
  trace_bound_.assign(K, std::numeric_limits<double>::infinity());
  trace_bound_inferred_.assign(K, 0);
  for (int k = 0; k < K; ++k) {
    const Block& blk = blocks_[k];
    double fixed = 0.0;
    int covered = 0;
    for (const Group& g : blk.groups) {
      if (g.trace) {
        fixed = g.scale;
        covered = blk.n;
        break;
      }
      fixed += g.scale * g.size;
      covered += g.size;
    }
    if (covered == blk.n) trace_bound_[k] = fixed;
    double tb = problem.trace_bound(k);
    if (!blk.var_scale.empty() && std::isfinite(tb)) {
      // trace(X') = sum_j x_j / s_j <= T / min_j s_j.
      tb /= *std::min_element(blk.var_scale.begin(), blk.var_scale.end());
    }
    trace_bound_[k] = std::min(trace_bound_[k], tb);
  }
  objective_keys_ = cmerged;
  SetObjectiveValues(cmerged);
  return true;
}

void Model::SetObjectiveValues(const MergedEntries& cmerged) {
  double c2 = 0.0;
  c_max_ = 0.0;
  for (const MergedEntry& e : cmerged) {
    c2 += (e.row != e.col ? 2.0 : 1.0) * e.value * e.value;
    c_max_ = std::max(c_max_, std::fabs(e.value));
  }
  c_scale_ = c2 > 0.0 ? std::sqrt(c2) : 1.0;
  for (Block& blk : blocks_) std::fill(blk.pc.begin(), blk.pc.end(), 0.0);
  for (size_t i = 0; i < cmerged.size(); ++i) {
    const auto& kp = objective_positions_[i];
    blocks_[kp.first].pc[kp.second] = sense_ * cmerged[i].value / c_scale_;
  }
  for (Block& blk : blocks_) {
    // The LP column scaling of ScaleLpColumns (1 where unscaled).
    if (!blk.var_scale.empty()) {
      for (size_t p = 0; p < blk.pc.size(); ++p)
        blk.pc[p] *= blk.var_scale[blk.prow[p]];
    }
    blk.cu.resize(0, 0);
    blk.cs.resize(0);
    blk.alm_pos.clear();
    DetectLowRankObjective(&blk);
    BuildRowIncidence(&blk);
  }
  ls_dirs_.clear();
  BuildLeastSquaresDirection(false);
  BuildLeastSquaresDirection(true);
}

bool Model::ReplaceObjective(const Problem& problem) {
  MergedEntries cmerged;
  MergeTriplets(problem.objective_entries(), &cmerged);
  if (cmerged.size() != objective_keys_.size()) return false;
  for (size_t i = 0; i < cmerged.size(); ++i) {
    const MergedEntry& a = cmerged[i];
    const MergedEntry& b = objective_keys_[i];
    if (a.block != b.block || a.row != b.row || a.col != b.col ||
        !std::isfinite(a.value)) {
      return false;
    }
  }
  SetObjectiveValues(cmerged);
  return true;
}

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik
