#include "tools/sdp_ik_flags.h"

#include <cerrno>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "gflags/gflags.h"

DEFINE_string(relaxation, "gram",
              "sdp_ik: the relaxation the SDP stage solves: gram (small, exact "
              "fits stop early) or moment (tight on noisy fits, slow; "
              "docs/sdp_ik.md Sec. 8).");
DEFINE_string(moment_families, "",
              "sdp_ik --relaxation=moment: the redundant constraint families "
              "beyond O1, U, K1, LIM, comma separated from O2, H, K2, K3, "
              "LIMX (every pair of limited hinges), LIMX_ANCESTORS; 'none' "
              "for the base alone (default: SdpIkProblem's).");
DEFINE_string(rotation_cuts, "root",
              "sdp_ik: conv(SO(3)) cuts on none, the root or all frames.");
DEFINE_double(sdp_max_time_s, -1.0,
              "sdp_ik: time limit of the SDP stage in seconds (> 0; -1: "
              "SdpIkProblem's).");
DEFINE_int32(sdp_max_iterations, -1,
             "sdp_ik: limit of the SDP stage on inner iterations (>= 1; -1: "
             "the solver's); unlike the time limit, the result then does not "
             "depend on the machine's load.");
DEFINE_string(sdp_early_stop, "",
              "sdp_ik: inner iterations (ascending, comma separated) at which "
              "the SDP's iterate is rounded and refined, stopping the SDP on "
              "an exact fit; 'none' runs the SDP to convergence (default: "
              "SdpIkProblem's, 4,8,16,32,64,128,256).");
DEFINE_int32(sdp_early_stop_candidates, -1,
             "sdp_ik: rounding candidates refined at each early stop "
             "(>= 1; -1: SdpIkProblem's).");
DEFINE_int32(fallback_starts, -1,
             "sdp_ik: seeded starts refined when the certificate fails "
             "(>= 0; -1: SdpIkProblem's).");

DEFINE_int32(fallback_patience, -1,
             "sdp_ik: stop the fallback after this many starts in a row "
             "without a lower f, where the bound explains most of f "
             "(>= 1; -1: SdpIkProblem's).");

namespace ceres_ik {

bool ApplySdpIkFlags(SdpIkProblem::Options* options, std::string* error) {
  if (!RotationCutsFromString(FLAGS_rotation_cuts,
                              &options->relaxation.rotation_cuts)) {
    *error = "--rotation_cuts must be none, root or all (got '" +
             FLAGS_rotation_cuts + "')";
    return false;
  }
  if (!RelaxationTypeFromString(FLAGS_relaxation, &options->relaxation_type)) {
    *error =
        "--relaxation must be gram or moment (got '" + FLAGS_relaxation + "')";
    return false;
  }
  if (!FLAGS_moment_families.empty()) {
    MomentRelaxationOptions& m = options->moment_relaxation;
    m.row_orthonormality = m.handedness = false;
    m.relative_rotation = m.parent_from_child = false;
    m.limit_products = LimitProducts::kNone;
    std::stringstream list(FLAGS_moment_families);
    std::string family;
    while (std::getline(list, family, ',')) {
      if (family == "O2") {
        m.row_orthonormality = true;
      } else if (family == "H") {
        m.handedness = true;
      } else if (family == "K2") {
        m.relative_rotation = true;
      } else if (family == "K3") {
        m.parent_from_child = true;
      } else if (family == "LIMX") {
        m.limit_products = LimitProducts::kAll;
      } else if (family == "LIMX_ANCESTORS") {
        m.limit_products = LimitProducts::kAncestors;
      } else if (family != "none" || FLAGS_moment_families != "none") {
        *error = "--moment_families: unknown family '" + family +
                 "' (O2, H, K2, K3, LIMX, LIMX_ANCESTORS or none)";
        return false;
      }
    }
  }
  // -1 (the flags' default) keeps SdpIkProblem's value; anything else must
  // be a valid value, so that a NaN or a negative number is an error
  // instead of silently meaning "the default".
  if (FLAGS_sdp_max_time_s != -1.0) {
    if (!(FLAGS_sdp_max_time_s > 0.0)) {
      *error = "--sdp_max_time_s must be > 0 seconds, or -1 for the default";
      return false;
    }
    options->sdp.max_time_seconds = FLAGS_sdp_max_time_s;
    options->moment_sdp.max_time_seconds = FLAGS_sdp_max_time_s;
  }
  const struct {
    const char* name;
    int value;
    int min;
    int* target;
  } counts[] = {
      {"sdp_max_iterations", FLAGS_sdp_max_iterations, 1,
       &options->sdp.max_iterations},
      {"sdp_early_stop_candidates", FLAGS_sdp_early_stop_candidates, 1,
       &options->early_stop_candidates},
      {"fallback_patience", FLAGS_fallback_patience, 1,
       &options->fallback_patience},
      {"fallback_starts", FLAGS_fallback_starts, 0,
       &options->fallback_random_starts},
  };
  for (const auto& c : counts) {
    if (c.value == -1) continue;
    if (c.value < c.min) {
      *error = std::string("--") + c.name +
               " must be >= " + std::to_string(c.min) +
               ", or -1 for the default (got " + std::to_string(c.value) + ")";
      return false;
    }
    *c.target = c.value;
  }
  if (FLAGS_sdp_max_iterations != -1) {
    options->moment_sdp.max_iterations = FLAGS_sdp_max_iterations;
  }
  if (FLAGS_sdp_early_stop == "none") {
    options->early_stop_iterations.clear();
  } else if (!FLAGS_sdp_early_stop.empty()) {
    std::vector<int> stops;
    std::stringstream list(FLAGS_sdp_early_stop);
    std::string item;
    while (std::getline(list, item, ',')) {
      char* end = nullptr;
      errno = 0;
      const long value = std::strtol(item.c_str(), &end, 10);
      if (item.empty() || *end != '\0' || errno != 0 || value < 1 ||
          value > 1000000000 || (!stops.empty() && value <= stops.back())) {
        *error =
            "--sdp_early_stop must be 'none' or ascending positive "
            "integers separated by commas (got '" +
            FLAGS_sdp_early_stop + "')";
        return false;
      }
      stops.push_back(static_cast<int>(value));
    }
    options->early_stop_iterations = stops;
  }
  return options->IsValid(error);
}

}  // namespace ceres_ik
