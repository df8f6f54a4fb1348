// Fuzz target: the ASF reader (ceres_ik/io/asf_amc.h).
#include "ceres_ik/io/asf_amc.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ceres_ik;
  AsfSkeleton asf;
  std::string error;
  if (!ParseAsf(fuzz::AsString(data, size), "fuzz.asf", AsfImportOptions(),
                &asf, &error)) {
    fuzz::CheckError(error);
    return 0;
  }
  fuzz::Require(asf.root_position_mm.allFinite() &&
                    asf.root_position_mm.cwiseAbs().maxCoeff() <= kMaxLengthMm,
                "root position out of range", "");
  fuzz::Require(asf.skeleton.num_joints() >= 1, "empty skeleton", "");
  return 0;
}
