// The tie-break shared by both relaxations (docs/sdp_ik.md Sec. 2): a DOF
// that no observed position depends on leaves f unchanged, so the optimum is
// not unique in it, and a relaxation's optimal face then has extra rank that
// rounding cannot resolve. Such a DOF is fixed at the middle of its interval
// and enters a relaxation as a constant rotation; min f is the same, so the
// relaxation's bound stays a bound on the original problem.
//
// A DOF is unobservable when nothing observed lies below it, or when every
// observed joint below it lies on its axis with no other free DOF in between
// (e.g. a neck twist with only the head end observed).
#ifndef CERES_IK_TIE_BREAK_H_
#define CERES_IK_TIE_BREAK_H_

#include <vector>

#include "ceres_ik/observations.h"
#include "ceres_ik/skeleton.h"

namespace ceres_ik {

struct TieBreak {
  std::vector<bool> fixed;    // Per DOF: fixed by the tie-break.
  std::vector<double> value;  // Its value (rad) where fixed, else 0.
  int num_fixed() const;
};

// `axis_alignment_tolerance` (rad) is the angular tolerance of the "on the
// axis" test. Observations must be valid for the skeleton.
TieBreak FixUnobservableDofs(const Skeleton& skeleton,
                             const Observations& observations,
                             double axis_alignment_tolerance);

}  // namespace ceres_ik

#endif  // CERES_IK_TIE_BREAK_H_
