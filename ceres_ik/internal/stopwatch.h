// Wall-clock milliseconds for the stage timings in the summaries.
#ifndef CERES_IK_INTERNAL_STOPWATCH_H_
#define CERES_IK_INTERNAL_STOPWATCH_H_

#include <chrono>

namespace ceres_ik {
namespace internal {

inline double MillisecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now() - start)
      .count();
}

}  // namespace internal
}  // namespace ceres_ik

#endif  // CERES_IK_INTERNAL_STOPWATCH_H_
