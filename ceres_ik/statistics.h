// Summary statistics of per-frame figures (SequenceSolver's and ik_tool's
// run summaries), one definition so the two report the same quantiles.
#ifndef CERES_IK_STATISTICS_H_
#define CERES_IK_STATISTICS_H_

#include <algorithm>
#include <cmath>
#include <vector>

namespace ceres_ik {

// Linear interpolation between order statistics (the "type 7" quantile of
// R and NumPy's default); `sorted` ascending and non-empty, q in [0, 1].
inline double Quantile(const std::vector<double>& sorted, double q) {
  const double position = q * static_cast<double>(sorted.size() - 1);
  const size_t below = static_cast<size_t>(std::floor(position));
  const size_t above = std::min(below + 1, sorted.size() - 1);
  const double t = position - static_cast<double>(below);
  return sorted[below] + t * (sorted[above] - sorted[below]);
}

}  // namespace ceres_ik

#endif  // CERES_IK_STATISTICS_H_
