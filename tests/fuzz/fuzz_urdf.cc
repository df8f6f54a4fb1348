// Fuzz target: the URDF reader (ceres_ik/io/urdf.h; TinyXML and urdfdom
// underneath). urdfdom's own messages are passed on as they are, so only a
// non-empty message is required.
#include "ceres_ik/io/urdf.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ceres_ik;
  Skeleton skeleton;
  std::string error;
  UrdfImportOptions options;
  options.skip_unsupported_joints = size % 2 == 0;
  if (!ParseUrdf(fuzz::AsString(data, size), "fuzz.urdf", options, &skeleton,
                 nullptr, &error)) {
    fuzz::CheckError(error, /*bounded=*/false);
  }
  return 0;
}
