// The SDP-IK relaxation exported by ik_tool for a hand with the wrist and
// tips observed and 10 mm noise (tests/sdp/data/ik_hand_end_n10_1.dat-s):
// the IK instance of the sdp/ tests (Stiefel row groups, an LP slack block,
// the rotation cut). Shared by the solver, preconditioner and
// constraint-manifold tests.
#ifndef CERES_IK_TESTS_SDP_IK_HAND_PROBLEM_H_
#define CERES_IK_TESTS_SDP_IK_HAND_PROBLEM_H_

#include <string>

#include "gtest/gtest.h"
#include "sdp/problem.h"
#include "sdp/sdpa_io.h"

namespace ceres_ik {
namespace sdp {

// Reads the instance into *problem; the failure carries the reader's error.
inline ::testing::AssertionResult ReadIkHandProblem(Problem* problem) {
  std::string error;
  if (ReadSdpa(std::string(CERES_IK_SOURCE_DIR) +
                   "/tests/sdp/data/ik_hand_end_n10_1.dat-s",
               problem, &error)) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << error;
}

}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_TESTS_SDP_IK_HAND_PROBLEM_H_
