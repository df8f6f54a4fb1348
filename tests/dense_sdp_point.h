// A point of an SDP as dense blocks, and <A, X> of sparse data at it: how the
// relaxation tests check lifted poses without a solver.
#ifndef CERES_IK_TESTS_DENSE_SDP_POINT_H_
#define CERES_IK_TESTS_DENSE_SDP_POINT_H_

#include <vector>

#include "Eigen/Core"
#include "sdp/problem.h"
#include "sdp/solution.h"

namespace ceres_ik {

// <A, X> for triplets in the SDPA convention (off-diagonal counts twice).
inline double Inner(const std::vector<sdp::Triplet>& entries,
                    const std::vector<Eigen::MatrixXd>& blocks) {
  double sum = 0.0;
  for (const sdp::Triplet& t : entries) {
    sum +=
        (t.row == t.col ? 1.0 : 2.0) * t.value * blocks[t.block](t.row, t.col);
  }
  return sum;
}

inline std::vector<Eigen::MatrixXd> DenseBlocks(const sdp::Problem& problem,
                                                const sdp::Solution& solution) {
  std::vector<Eigen::MatrixXd> blocks;
  for (int k = 0; k < problem.num_blocks(); ++k) {
    blocks.push_back(solution.DenseBlock(problem, k));
  }
  return blocks;
}

}  // namespace ceres_ik

#endif  // CERES_IK_TESTS_DENSE_SDP_POINT_H_
