// Iteration callbacks of Solver::Solve (docs/sdp_solver.md Sec. 5), in the
// shape of ceres::IterationCallback: observe the iterate, or stop the solve
// early (e.g. once a rounding of the current factors is good enough).
//
// Called after every outer iteration (a multiplier update) that does not end
// the solve, and, with Solver::Options::callback_inner_interval = N > 0,
// also after every N-th inner iteration (counted over the whole solve).
// Returning kTerminateSuccessfully stops the solve with
// TerminationType::kUserSuccess, kAbort with kUserFailure; either way the
// certificate and rigorous bound are formed at the point the callback saw,
// as after a time limit, and Solve returns exactly the `current` it passed.
#ifndef CERES_IK_SDP_ITERATION_CALLBACK_H_
#define CERES_IK_SDP_ITERATION_CALLBACK_H_

#include "sdp/solution.h"

namespace ceres_ik {
namespace sdp {

enum class CallbackReturnType {
  kContinue,
  kTerminateSuccessfully,  // -> TerminationType::kUserSuccess
  kAbort,                  // -> TerminationType::kUserFailure
};

// The state after one inner iteration or one outer iteration.
struct IterationSummary {
  int level = 0;             // staircase level (0-based)
  int outer_iteration = 0;   // outer iterations completed in the solve
  int inner_iterations = 0;  // inner iterations so far in the solve
  // true right after a multiplier update (the end of an outer iteration),
  // false inside an inner solve.
  bool outer_step = false;
  // <C, X> in the problem's units and sense.
  double primal_objective = 0.0;
  // ||A(X) - b|| / (1 + ||b||) as in Solver::Summary.
  double infeasibility = 0.0;
  double time_seconds = 0.0;  // since Solve was called
};

class IterationCallback {
 public:
  virtual ~IterationCallback() = default;
  // `current` holds the current factors in problem units, same layout as the
  // Solution that Solve returns (factors[k], y the current multipliers,
  // subblock_multipliers, penalty). Valid only during the call.
  virtual CallbackReturnType operator()(const IterationSummary& summary,
                                        const Solution& current) = 0;
};

}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_SDP_ITERATION_CALLBACK_H_
