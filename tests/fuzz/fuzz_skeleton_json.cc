// Fuzz target: the skeleton JSON reader (ceres_ik/io/skeleton_json.h). An
// accepted skeleton must write and read back with the same joints.
#include "ceres_ik/io/skeleton_json.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ceres_ik;
  Skeleton skeleton;
  std::string error;
  if (!ParseSkeletonJson(fuzz::AsString(data, size), "fuzz.json", &skeleton,
                         &error)) {
    fuzz::CheckError(error);
    return 0;
  }
  Skeleton again;
  fuzz::Require(
      ParseSkeletonJson(SkeletonToJson(skeleton), "again.json", &again, &error),
      "a written skeleton does not read back", error);
  fuzz::Require(again.num_joints() == skeleton.num_joints() &&
                    again.num_dofs() == skeleton.num_dofs(),
                "the read-back skeleton differs", error);
  return 0;
}
