// Wall-clock helpers of the solver (deadlines, per-level and certificate
// times).
#ifndef CERES_IK_SDP_INTERNAL_CLOCK_H_
#define CERES_IK_SDP_INTERNAL_CLOCK_H_

#include <chrono>

namespace ceres_ik {
namespace sdp {
namespace internal {

using Clock = std::chrono::steady_clock;

inline double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_SDP_INTERNAL_CLOCK_H_
