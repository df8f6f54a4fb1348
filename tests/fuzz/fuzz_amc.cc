// Fuzz target: the AMC reader (ceres_ik/io/asf_amc.h) against a fixed
// two-bone ASF. Every accepted pose must be valid for the skeleton.
#include "ceres_ik/io/asf_amc.h"
#include "tests/fuzz/fuzz_common.h"
#include "tests/fuzz/fuzz_skeletons.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ceres_ik;
  const AsfSkeleton& asf = fuzz::SmallAsf();
  AmcMotion motion;
  std::string error;
  if (!ParseAmc(fuzz::AsString(data, size), "fuzz.amc", asf, &motion, &error)) {
    fuzz::CheckError(error);
    return 0;
  }
  fuzz::Require(motion.poses.size() == motion.frame_numbers.size(),
                "poses and frame numbers differ", "");
  for (const Pose& pose : motion.poses) {
    fuzz::Require(pose.IsValidFor(asf.skeleton), "an accepted pose is invalid",
                  "");
    fuzz::Require(pose.world_t_root.cwiseAbs().maxCoeff() <= kMaxLengthMm,
                  "root position out of range", "");
  }
  return 0;
}
