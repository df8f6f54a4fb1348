// Presolve: constraints that add nothing to the feasible set.
//
// A constraint <A_i, X> = b_i whose A_i is a linear combination of the
// earlier ones (and of the identity sub-blocks) is implied by them when the
// right-hand sides agree, and contradicts them otherwise. Keeping it changes
// no feasible point and no optimum, but leaves the dual multipliers
// non-unique (a whole subspace of y gives the same S), which the augmented
// Lagrangian's multiplier updates and the preconditioner's J J^T handle
// badly. Relaxations built from families of redundant products (the moment
// relaxation of ceres_ik: a third of its rows) remove them here.
#ifndef CERES_IK_SDP_PRESOLVE_H_
#define CERES_IK_SDP_PRESOLVE_H_

#include <string>
#include <vector>

#include "sdp/problem.h"

namespace ceres_ik {
namespace sdp {

struct DependentConstraints {
  // Per constraint: its A_i is (to the tolerance) a linear combination of
  // the identity sub-blocks and the kept constraints before it.
  std::vector<bool> dependent;
  int num_dependent = 0;
  // Largest |b_i - b of the combination| over the dependent rows (relative
  // to 1 + |b_i|): > 0 beyond round-off means the constraints contradict
  // each other.
  double max_inconsistency = 0.0;
};

// Greedy in constraint order: constraint i is dependent when the part of
// A_i (its entries as a vector, off-diagonal entries once) orthogonal to
// the kept rows has squared norm <= relative_tolerance * ||A_i||^2.
// Dense in the number of kept rows: O(m k^2) time, O(m^2) memory for m
// constraints of which k are kept. relative_tolerance in (0, 1), well
// above the round-off of the squared norms (~1e-16): e.g. 1e-10.
DependentConstraints FindDependentConstraints(const Problem& problem,
                                              double relative_tolerance);

// `problem` without the constraints marked in `drop` (same blocks,
// objective, identity sub-blocks, trace bounds, sense).
Problem WithoutConstraints(const Problem& problem,
                           const std::vector<bool>& drop);

}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_SDP_PRESOLVE_H_
