// Fuzz target: the BVH reader (ceres_ik/io/bvh.h), hierarchy and motion.
// Every accepted pose must be valid for the skeleton (finite, in range).
#include "ceres_ik/io/bvh.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ceres_ik;
  Skeleton skeleton;
  BvhMotion motion;
  std::string error;
  if (!ParseBvh(fuzz::AsString(data, size), "fuzz.bvh", BvhImportOptions(),
                &skeleton, &motion, &error)) {
    fuzz::CheckError(error);
    return 0;
  }
  for (const Pose& pose : motion.poses) {
    fuzz::Require(pose.IsValidFor(skeleton), "an accepted pose is invalid", "");
    fuzz::Require(pose.world_t_root.cwiseAbs().maxCoeff() <= kMaxLengthMm,
                  "root position out of range", "");
  }
  return 0;
}
