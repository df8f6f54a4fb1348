// A check of ceres::GradientChecker's results shared by the residual tests.
#ifndef CERES_IK_TESTS_GRADIENT_CHECK_H_
#define CERES_IK_TESTS_GRADIENT_CHECK_H_

#include <algorithm>
#include <string>

#include "ceres/gradient_checker.h"
#include "gtest/gtest.h"

namespace ceres_ik {

// Expects every tangent-space Jacobian block of a Probe to match its
// numeric counterpart to `precision` times the block's scale
// 1 + max(|J_user|, |J_numeric|). Probe's own verdict is purely relative, so
// it flags exact zeros (e.g. an axial rotation about the bone) where the
// differences give ~1e-13. `label` names the case in a failure.
inline void ExpectJacobiansMatchAtBlockScale(
    const ceres::GradientChecker::ProbeResults& results, double precision,
    const std::string& label) {
  for (size_t b = 0; b < results.local_jacobians.size(); ++b) {
    const ceres::Matrix& user = results.local_jacobians[b];
    const ceres::Matrix& numeric = results.local_numeric_jacobians[b];
    const double scale = 1.0 + std::max(user.cwiseAbs().maxCoeff(),
                                        numeric.cwiseAbs().maxCoeff());
    EXPECT_LE((user - numeric).cwiseAbs().maxCoeff(), precision * scale)
        << label << ", block " << b << "\n"
        << results.error_log;
  }
}

}  // namespace ceres_ik

#endif  // CERES_IK_TESTS_GRADIENT_CHECK_H_
