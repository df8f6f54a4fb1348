// The Lovasz theta SDP of a graph, as SDPLIB's theta* instances state it:
// max <J, X> s.t. tr X = 1, X_ij = 0 on the edges. Shared by the sdp/ tests
// of the trace sphere, the low-rank objective and the constraint manifold.
#ifndef CERES_IK_TESTS_SDP_THETA_PROBLEM_H_
#define CERES_IK_TESTS_SDP_THETA_PROBLEM_H_

#include <algorithm>
#include <utility>
#include <vector>

#include "sdp/problem.h"

namespace ceres_ik {
namespace sdp {

// `duplicate_first_edge`: that constraint twice (J J^T is then singular at
// every point: LICQ fails everywhere).
inline Problem ThetaProblem(int n,
                            const std::vector<std::pair<int, int>>& edges,
                            bool duplicate_first_edge = false) {
  Problem p;
  p.set_sense(Sense::kMaximize);
  p.AddPsdBlock(n);
  for (int i = 0; i < n; ++i)
    for (int j = i; j < n; ++j) p.AddObjectiveEntry(0, i, j, 1.0);
  const int trace = p.AddConstraint(1.0);
  for (int i = 0; i < n; ++i) p.AddConstraintEntry(trace, 0, i, i, 1.0);
  for (size_t e = 0; e < edges.size(); ++e) {
    const int copies = duplicate_first_edge && e == 0 ? 2 : 1;
    for (int copy = 0; copy < copies; ++copy) {
      const int c = p.AddConstraint(0.0);
      p.AddConstraintEntry(c, 0, std::min(edges[e].first, edges[e].second),
                           std::max(edges[e].first, edges[e].second), 1.0);
    }
  }
  return p;
}

}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_TESTS_SDP_THETA_PROBLEM_H_
