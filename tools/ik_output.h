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

// What ik_tool knows about one solved frame.
struct FrameResult {
  int frame = 0;
  Pose pose;
  Observations observations;
  double cost_mm = -1.0;
  double objective_f_mm2 = -1.0;
  std::string status;
  // Stage name -> milliseconds, in insertion order.
  std::vector<std::pair<std::string, double>> timings_ms;
  // Extra top-level numbers (method specific), e.g. "num_exact_starts".
  std::vector<std::pair<std::string, double>> numbers;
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
