// Poses read back from an ik_tool result file (docs/ik_tool.md, "Output
// file"): `root.translation_mm`, `root.rotation_wxyz` and every DOF's
// `angle_deg` by name, of a single-frame file or of each entry of its
// `frames` array. For --evaluate_pose: any pose, e.g. one a user edited or
// produced elsewhere in that format, judged by EvaluatePose.
#ifndef CERES_IK_TOOLS_POSE_FILE_H_
#define CERES_IK_TOOLS_POSE_FILE_H_

#include <string>
#include <vector>

#include "ceres_ik/pose.h"
#include "ceres_ik/skeleton.h"

namespace ceres_ik {

// False, with a message naming the file and the field, on a missing or
// malformed field, a DOF name the skeleton does not have or a DOF of the
// skeleton the file does not give.
bool LoadPosesFromResultFile(const std::string& path, const Skeleton& skeleton,
                             std::vector<Pose>* poses, std::string* error);

}  // namespace ceres_ik

#endif  // CERES_IK_TOOLS_POSE_FILE_H_
