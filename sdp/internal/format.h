// Small text helpers shared by the solver's log lines and reports.
#ifndef CERES_IK_SDP_INTERNAL_FORMAT_H_
#define CERES_IK_SDP_INTERNAL_FORMAT_H_

#include <sstream>
#include <string>
#include <vector>

namespace ceres_ik {
namespace sdp {
namespace internal {

// "5,4,1".
inline std::string FormatRanks(const std::vector<int>& r) {
  std::ostringstream os;
  for (size_t i = 0; i < r.size(); ++i) os << (i ? "," : "") << r[i];
  return os.str();
}

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_SDP_INTERNAL_FORMAT_H_
