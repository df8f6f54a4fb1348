// ik_tool's result file (JSON, documented in docs/ik_tool.md).
#ifndef CERES_IK_TOOLS_IK_OUTPUT_H_
#define CERES_IK_TOOLS_IK_OUTPUT_H_

#include <map>
#include <string>
#include <vector>

#include "ceres_ik/observations.h"
#include "ceres_ik/pose.h"
#include "ceres_ik/skeleton.h"

namespace ceres_ik {

// A method-specific top-level number of a frame: counts and indices are
// written as JSON integers, measurements as doubles (null if not finite).
struct JsonNumber {
  std::string name;
  double value = 0.0;
  bool is_integer = false;
};
inline JsonNumber Real(const std::string& name, double value) {
  return {name, value, false};
}
inline JsonNumber Integer(const std::string& name, int value) {
  return {name, static_cast<double>(value), true};
}

// What ik_tool knows about one solved frame.
struct FrameResult {
  int frame = 0;
  Pose pose;
  Observations observations;
  double cost_mm = -1.0;
  double objective_f_mm2 = -1.0;
  // Largest ||x_j - y_j|| (mm) and limit violation (deg) of `pose`
  // (EvaluatePose), and whether a lower bound certifies it.
  double max_error_mm = -1.0;
  double max_limit_violation_deg = 0.0;
  bool certified = false;
  std::string status;
  // Stage name -> milliseconds, in insertion order.
  std::vector<std::pair<std::string, double>> timings_ms;
  // Extra top-level numbers (method specific), e.g. "num_exact_starts".
  std::vector<JsonNumber> numbers;
  std::vector<std::pair<std::string, bool>> flags;
};

// JSON text of a run: a single frame's fields at top level, or a "frames"
// array when there are several.
std::string ResultsToJson(const Skeleton& skeleton, const std::string& method,
                          const std::vector<FrameResult>& frames);

// Checks, before any solve, that `path` (the value of `flag`, e.g.
// "--output") can be written: its directory exists and is writable and the
// path is not a directory. False with "--output=a/b.json: directory 'a' does
// not exist" and the like.
bool CheckOutputPath(const std::string& flag, const std::string& path,
                     std::string* error);

}  // namespace ceres_ik

#endif  // CERES_IK_TOOLS_IK_OUTPUT_H_
