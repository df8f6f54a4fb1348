// The closing summary line of a multi-frame or sequence run of ik_tool:
// frames, certified, cost (15) median / p90 / max, the largest per-joint
// error, limit violations, frame time median / p90 (docs/ik_tool.md).
#ifndef CERES_IK_TOOLS_IK_RUN_SUMMARY_H_
#define CERES_IK_TOOLS_IK_RUN_SUMMARY_H_

#include <string>
#include <vector>

namespace ceres_ik {

// One frame as the summary sees it.
struct FrameStats {
  bool failed = false;
  bool certified = false;
  double cost_mm = -1.0;       // Eq. (15).
  double max_error_mm = -1.0;  // Largest ||x_j - y_j||.
  double max_limit_violation_rad = 0.0;
  double time_ms = 0.0;
};

struct RunSummaryOptions {
  // A frame whose largest per-joint error is <= exact_mm is an exact fit.
  double exact_mm = 0.01;
  // Print the exact-fit count: for synthetic or recorded motion, not for
  // real observations, which are never exact.
  bool report_exact = true;
  // Appended after a semicolon (e.g. the sequence's solver counts).
  std::string extra;
};

// "ik_tool: summary: N frames (F failed), C certified, cost median ... mm,
// ..." in one line.
std::string RunSummaryLine(const std::vector<FrameStats>& frames,
                           const RunSummaryOptions& options);

}  // namespace ceres_ik

#endif  // CERES_IK_TOOLS_IK_RUN_SUMMARY_H_
