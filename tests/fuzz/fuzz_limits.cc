// Fuzz target: the limits file reader (ceres_ik/io/limits_file.h) applied
// to a fixed hand.
#include "ceres_ik/io/limits_file.h"
#include "tests/fuzz/fuzz_common.h"
#include "tests/fuzz/fuzz_skeletons.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ceres_ik;
  const Skeleton& hand = fuzz::HandSkeleton();
  Skeleton limited;
  std::string error;
  if (!ApplyLimitsJson(fuzz::AsString(data, size), "fuzz.json", hand, &limited,
                       &error)) {
    fuzz::CheckError(error);
    return 0;
  }
  fuzz::Require(limited.num_dofs() == hand.num_dofs(), "DOF count changed", "");
  return 0;
}
