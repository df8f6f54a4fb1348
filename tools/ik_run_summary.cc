#include "tools/ik_run_summary.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "ceres_ik/statistics.h"

namespace ceres_ik {
namespace {

// Limit violations above this count (deg): 1e-6 deg is far below any
// joint's accuracy, far above round-off.
constexpr double kViolationCountDeg = 1e-6;

}  // namespace

std::string RunSummaryLine(const std::vector<FrameStats>& frames,
                           const RunSummaryOptions& options) {
  std::vector<double> costs, times;
  int failed = 0, certified = 0, exact = 0, outside = 0;
  double max_error = -1.0, max_violation_deg = 0.0;
  for (const FrameStats& f : frames) {
    times.push_back(f.time_ms);
    if (f.failed) {
      ++failed;
      continue;
    }
    costs.push_back(f.cost_mm);
    if (f.certified) ++certified;
    if (f.max_error_mm <= options.exact_mm) ++exact;
    max_error = std::max(max_error, f.max_error_mm);
    const double violation_deg = f.max_limit_violation_rad * 180.0 / M_PI;
    if (violation_deg > kViolationCountDeg) ++outside;
    max_violation_deg = std::max(max_violation_deg, violation_deg);
  }
  std::sort(costs.begin(), costs.end());
  std::sort(times.begin(), times.end());
  char buffer[768];
  int n = std::snprintf(buffer, sizeof(buffer),
                        "ik_tool: summary: %zu frame(s) (%d failed), %d "
                        "certified",
                        frames.size(), failed, certified);
  auto append = [&](const char* format, auto... values) {
    if (n < 0 || n >= static_cast<int>(sizeof(buffer))) return;
    n += std::snprintf(buffer + n, sizeof(buffer) - n, format, values...);
  };
  if (!costs.empty()) {
    append(
        ", cost median %.4g p90 %.4g max %.4g mm, max per-joint error "
        "%.4g mm",
        Quantile(costs, 0.5), Quantile(costs, 0.9), costs.back(), max_error);
    if (options.report_exact) {
      append(", %d exact (max error <= %g mm)", exact, options.exact_mm);
    }
    append(", %d outside the limits (max %.3g deg)", outside,
           max_violation_deg);
  }
  if (!times.empty()) {
    append(", frame time median %.4g p90 %.4g ms", Quantile(times, 0.5),
           Quantile(times, 0.9));
  }
  if (!options.extra.empty()) append("; %s", options.extra.c_str());
  return buffer;
}

}  // namespace ceres_ik
