// Fuzz target: the observations JSON reader (ceres_ik/io/observations_json.h)
// against a fixed hand. Accepted observations must pass
// ValidateObservations, write and read back.
#include "ceres_ik/io/observations_json.h"
#include "ceres_ik/observations.h"
#include "tests/fuzz/fuzz_common.h"
#include "tests/fuzz/fuzz_skeletons.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ceres_ik;
  const Skeleton& hand = fuzz::HandSkeleton();
  std::vector<ObservationFrame> frames;
  std::string error;
  if (!ParseObservationsJson(fuzz::AsString(data, size), "fuzz.json", hand,
                             &frames, &error)) {
    fuzz::CheckError(error);
    return 0;
  }
  for (const ObservationFrame& frame : frames) {
    fuzz::Require(ValidateObservations(hand, frame.observations, &error),
                  "accepted observations do not validate", error);
  }
  std::vector<ObservationFrame> again;
  fuzz::Require(ParseObservationsJson(ObservationsToJson(hand, frames),
                                      "again.json", hand, &again, &error),
                "written observations do not read back", error);
  fuzz::Require(again.size() == frames.size(), "frame count differs", error);
  return 0;
}
