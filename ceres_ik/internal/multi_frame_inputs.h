// The shared input check of the multi-frame solvers (SequenceSolver,
// BoneCalibration): reset the summary, validate the options, require at
// least one frame. On failure summary->message says why.
#ifndef CERES_IK_INTERNAL_MULTI_FRAME_INPUTS_H_
#define CERES_IK_INTERNAL_MULTI_FRAME_INPUTS_H_

#include <cstddef>
#include <string>

namespace ceres_ik {
namespace internal {

template <typename Options, typename Summary>
bool CheckMultiFrameInputs(const Options& options, size_t num_frames,
                           Summary* summary) {
  *summary = Summary();
  std::string error;
  if (!options.IsValid(&error)) {
    summary->message = "invalid options: " + error;
    return false;
  }
  if (num_frames == 0) {
    summary->message = "no frames";
    return false;
  }
  return true;
}

}  // namespace internal
}  // namespace ceres_ik

#endif  // CERES_IK_INTERNAL_MULTI_FRAME_INPUTS_H_
