// Fuzz target: the SDPA reader (sdp/sdpa_io.h). An accepted file must
// validate, write and read back.
#include "sdp/problem.h"
#include "sdp/sdpa_io.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ceres_ik;
  sdp::Problem problem;
  std::string error;
  if (!sdp::ReadSdpaFromString(fuzz::AsString(data, size), "fuzz.dat-s",
                               &problem, &error)) {
    fuzz::CheckError(error);
    return 0;
  }
  std::string text;
  fuzz::Require(sdp::WriteSdpaToString(problem, &text, &error),
                "an accepted problem does not write", error);
  sdp::Problem again;
  fuzz::Require(sdp::ReadSdpaFromString(text, "again.dat-s", &again, &error),
                "a written problem does not read back", error);
  return 0;
}
