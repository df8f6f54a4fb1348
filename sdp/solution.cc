// Solution::DenseBlock and DualSlackBlock (solver.h): X_k and S_k in user
// units from a Solution.
#include <Eigen/SparseCore>
#include <vector>

#include "sdp/internal/logging.h"
#include "sdp/solver.h"

namespace ceres_ik {
namespace sdp {

Eigen::MatrixXd Solution::DenseBlock(const Problem& problem, int k) const {
  CHECK_GE(k, 0);
  CHECK_LT(k, static_cast<int>(factors.size()));
  const Eigen::MatrixXd& Y = factors[k];
  if (problem.block_type(k) == BlockType::kDiagonal) {
    return Y.col(0).array().square().matrix().asDiagonal();
  }
  return Y * Y.transpose();
}

Eigen::SparseMatrix<double> DualSlackBlock(const Problem& problem,
                                           const Solution& solution, int k) {
  CHECK_GE(k, 0);
  CHECK_LT(k, problem.num_blocks());
  const int n = problem.block_size(k);
  const double s = problem.sense() == Sense::kMinimize ? 1.0 : -1.0;
  // S = s * (C - sum y A - sum E Lambda E^T) with y, Lambda in user sense;
  // for kMaximize that is sum y A - C + sum E Lambda E^T.
  std::vector<Eigen::Triplet<double>> trip;
  auto add = [&trip, k](const Triplet& t, double scale) {
    if (t.block != k) return;
    trip.emplace_back(t.row, t.col, scale * t.value);
    if (t.row != t.col) trip.emplace_back(t.col, t.row, scale * t.value);
  };
  for (const Triplet& t : problem.objective_entries()) add(t, s);
  for (int i = 0; i < problem.num_constraints(); ++i) {
    if (i >= solution.y.size()) break;
    for (const Triplet& t : problem.constraint_entries(i))
      add(t, -s * solution.y(i));
  }
  const auto& subs = problem.identity_subblocks();
  for (size_t g = 0;
       g < subs.size() && g < solution.subblock_multipliers.size(); ++g) {
    if (subs[g].block != k) continue;
    const Eigen::MatrixXd& L = solution.subblock_multipliers[g];
    for (int u = 0; u < subs[g].size; ++u)
      for (int v = 0; v < subs[g].size; ++v)
        trip.emplace_back(subs[g].start + u, subs[g].start + v, -s * L(u, v));
  }
  Eigen::SparseMatrix<double> S(n, n);
  S.setFromTriplets(trip.begin(), trip.end());
  return S;
}

}  // namespace sdp
}  // namespace ceres_ik
