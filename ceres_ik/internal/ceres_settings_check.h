// The settings every Options struct that drives a Ceres solve shares: one
// check (one wording of the messages, one place to change a rule) and one
// copy into ceres::Solver::Options.
#ifndef CERES_IK_INTERNAL_CERES_SETTINGS_CHECK_H_
#define CERES_IK_INTERNAL_CERES_SETTINGS_CHECK_H_

#include <cmath>
#include <string>

#include "ceres/solver.h"

namespace ceres_ik {
namespace internal {

// False with a message naming the field if a setting is out of range.
inline bool CheckCeresSettings(double limit_weight, int max_iterations,
                               double max_time_seconds,
                               double function_tolerance,
                               double gradient_tolerance,
                               double parameter_tolerance,
                               std::string* message) {
  if (!(limit_weight >= 0.0) || !std::isfinite(limit_weight)) {
    *message = "limit_weight must be finite and >= 0";
  } else if (max_iterations <= 0) {
    *message = "max_iterations must be > 0";
  } else if (!(max_time_seconds > 0.0)) {
    *message = "max_time_seconds must be > 0";
  } else if (!(function_tolerance > 0.0) || !(gradient_tolerance > 0.0) ||
             !(parameter_tolerance > 0.0)) {
    *message = "function/gradient/parameter tolerances must be > 0";
  } else {
    return true;
  }
  return false;
}

// The same on the fields of the same names of an Options struct.
template <typename Options>
bool CheckCeresSettings(const Options& options, std::string* message) {
  return CheckCeresSettings(
      options.limit_weight, options.max_iterations, options.max_time_seconds,
      options.function_tolerance, options.gradient_tolerance,
      options.parameter_tolerance, message);
}

// Copies the iteration and time limits and the three tolerances of an
// Options struct into `solver_options`; leaves every other field alone.
template <typename Options>
void SetCeresSettings(const Options& options,
                      ceres::Solver::Options* solver_options) {
  solver_options->max_num_iterations = options.max_iterations;
  solver_options->max_solver_time_in_seconds = options.max_time_seconds;
  solver_options->function_tolerance = options.function_tolerance;
  solver_options->gradient_tolerance = options.gradient_tolerance;
  solver_options->parameter_tolerance = options.parameter_tolerance;
}

}  // namespace internal
}  // namespace ceres_ik

#endif  // CERES_IK_INTERNAL_CERES_SETTINGS_CHECK_H_
