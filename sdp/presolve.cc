#include "sdp/presolve.h"

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

namespace ceres_ik {
namespace sdp {
namespace {

using Entry = std::tuple<int, int, int>;  // block, row, col (row <= col)

}  // namespace

DependentConstraints FindDependentConstraints(const Problem& problem,
                                              double relative_tolerance) {
  const int m = problem.num_constraints();
  // Rows: first the identity sub-blocks' entries (always kept), then the
  // constraints. Columns: the distinct matrix entries.
  std::map<Entry, int> column_of;
  auto column = [&](int block, int row, int col) {
    const Entry key(block, std::min(row, col), std::max(row, col));
    auto it = column_of.find(key);
    if (it != column_of.end()) return it->second;
    const int c = static_cast<int>(column_of.size());
    column_of.emplace(key, c);
    return c;
  };
  std::vector<Eigen::Triplet<double>> triplets;
  std::vector<double> rhs;
  int num_rows = 0;
  for (const IdentitySubblock& g : problem.identity_subblocks()) {
    for (int i = 0; i < g.size; ++i) {
      for (int j = i; j < g.size; ++j) {
        triplets.emplace_back(num_rows,
                              column(g.block, g.start + i, g.start + j), 1.0);
        rhs.push_back(i == j ? g.scale : 0.0);
        ++num_rows;
      }
    }
  }
  const int first_constraint = num_rows;
  for (int i = 0; i < m; ++i) {
    for (const Triplet& t : problem.constraint_entries(i)) {
      triplets.emplace_back(num_rows, column(t.block, t.row, t.col), t.value);
    }
    rhs.push_back(problem.rhs(i));
    ++num_rows;
  }
  Eigen::SparseMatrix<double, Eigen::RowMajor> a(
      num_rows, static_cast<int>(column_of.size()));
  a.setFromTriplets(triplets.begin(), triplets.end());
  const Eigen::MatrixXd gram =
      Eigen::MatrixXd(Eigen::SparseMatrix<double>(a * a.transpose()));

  // Cholesky of the kept rows' Gram matrix, grown one row at a time:
  // factor.row(k) holds L's row for the k-th kept row.
  DependentConstraints out;
  out.dependent.assign(m, false);
  std::vector<int> kept;
  Eigen::MatrixXd factor = Eigen::MatrixXd::Zero(num_rows, num_rows);
  Eigen::VectorXd l;
  for (int r = 0; r < num_rows; ++r) {
    const int k = static_cast<int>(kept.size());
    Eigen::VectorXd v(k);
    for (int j = 0; j < k; ++j) v[j] = gram(r, kept[j]);
    const auto lower =
        factor.topLeftCorner(k, k).triangularView<Eigen::Lower>();
    l = lower.solve(v);
    const double norm2 = gram(r, r);
    const double residual = norm2 - l.squaredNorm();
    const bool is_constraint = r >= first_constraint;
    if (norm2 > 0.0 && residual > relative_tolerance * norm2) {
      factor.row(k).head(k) = l.transpose();
      factor(k, k) = std::sqrt(residual);
      kept.push_back(r);
      continue;
    }
    if (!is_constraint) continue;  // Repeated identity entry: impossible.
    out.dependent[r - first_constraint] = true;
    ++out.num_dependent;
    // The combination's right-hand side: coefficients c with
    // a_r = sum_j c_j a_kept[j], i.e. L^T c = l.
    const Eigen::VectorXd c = lower.transpose().solve(l);
    double implied = 0.0;
    for (int j = 0; j < k; ++j) implied += c[j] * rhs[kept[j]];
    out.max_inconsistency =
        std::max(out.max_inconsistency,
                 std::fabs(rhs[r] - implied) / (1.0 + std::fabs(rhs[r])));
  }
  return out;
}

Problem WithoutConstraints(const Problem& problem,
                           const std::vector<bool>& drop) {
  Problem out;
  out.set_sense(problem.sense());
  for (int k = 0; k < problem.num_blocks(); ++k) {
    if (problem.block_type(k) == BlockType::kPsd) {
      out.AddPsdBlock(problem.block_size(k));
    } else {
      out.AddDiagonalBlock(problem.block_size(k));
    }
    const double bound = problem.trace_bound(k);
    if (std::isfinite(bound)) out.SetTraceBound(k, bound);
  }
  for (const Triplet& t : problem.objective_entries()) {
    out.AddObjectiveEntry(t.block, t.row, t.col, t.value);
  }
  for (int i = 0; i < problem.num_constraints(); ++i) {
    if (drop[i]) continue;
    const int j = out.AddConstraint(problem.rhs(i));
    for (const Triplet& t : problem.constraint_entries(i)) {
      out.AddConstraintEntry(j, t.block, t.row, t.col, t.value);
    }
  }
  for (const IdentitySubblock& g : problem.identity_subblocks()) {
    out.AddIdentitySubblock(g.block, g.start, g.size, g.scale);
  }
  return out;
}

}  // namespace sdp
}  // namespace ceres_ik
