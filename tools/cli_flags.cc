#include "tools/cli_flags.h"

#include <unistd.h>

#include <cctype>
#include <cstdio>
#include <fstream>
#include <functional>

#include "gflags/gflags.h"

namespace ceres_ik {
namespace {

std::string Value(const char* name) {
  std::string value;
  gflags::GetCommandLineOption(name, &value);
  return value;
}

bool Given(const char* name) {
  return !gflags::GetCommandLineFlagInfoOrDie(name).is_default;
}

bool EndsWith(const std::string& text, const std::string& suffix) {
  return text.size() >= suffix.size() &&
         text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// What the other flags select.
struct Mode {
  bool sequence = false;   // --sequence, --motion or --calibrate_bones.
  bool motion = false;     // --motion.
  bool synthetic = false;  // Single frame without --observations.
  bool local = false;      // Single frame, --method=local.
  bool sdp_every_frame = false;
  bool penalty = false;   // --limits=penalty.
  bool bvh = false;       // A .bvh skeleton or motion.
  bool evaluate = false;  // --evaluate_pose: nothing is solved locally.
  std::string name;       // For messages.
};

Mode CurrentMode() {
  Mode mode;
  mode.motion = !Value("motion").empty();
  mode.sequence = mode.motion || Value("sequence") == "true" ||
                  Value("calibrate_bones") == "true";
  mode.synthetic = !mode.sequence && Value("observations").empty();
  mode.local = !mode.sequence && Value("method") == "local";
  mode.evaluate = !mode.sequence && !Value("evaluate_pose").empty();
  mode.sdp_every_frame = mode.sequence && Value("sdp_every_frame") == "true";
  mode.penalty = Value("limits") == "penalty";
  mode.bvh =
      EndsWith(Value("skeleton"), ".bvh") || EndsWith(Value("motion"), ".bvh");
  if (mode.sequence) {
    mode.name =
        mode.motion ? "sequence mode (--motion)" : "sequence mode (--sequence)";
    if (mode.sdp_every_frame) mode.name += " with --sdp_every_frame";
  } else {
    mode.name = std::string("single frames with --method=") +
                (mode.local ? "local" : "sdp_ik");
    if (mode.synthetic) mode.name += " on a synthetic pose";
    if (mode.evaluate) mode.name += " with --evaluate_pose";
  }
  return mode;
}

struct Rule {
  const char* flag;
  std::function<bool(const Mode&)> applies;
  const char* where;
};

const std::vector<Rule>& Rules() {
  static const std::vector<Rule> rules = {
      {"skip_unsupported_joints",
       [](const Mode&) { return EndsWith(Value("skeleton"), ".urdf"); },
       "it applies to a .urdf --skeleton"},
      {"synthetic_seed", [](const Mode& m) { return m.synthetic || m.motion; },
       "it seeds a synthetic pose (no --observations) or --motion's noise"},
      {"noise_mm", [](const Mode& m) { return m.synthetic || m.motion; },
       "it applies to a synthetic pose or --motion, not to --observations"},
      {"observe", [](const Mode& m) { return m.synthetic || m.motion; },
       "it applies to a synthetic pose or --motion, not to --observations"},
      {"method", [](const Mode& m) { return !m.sequence; },
       "it applies to single frames; sequence mode picks SDP-IK or tracking "
       "per frame"},
      {"export_sdpa", [](const Mode& m) { return !m.sequence && !m.local; },
       "it applies to single frames with --method=sdp_ik"},
      {"evaluate_pose", [](const Mode& m) { return !m.sequence; },
       "it applies to single frames"},
      {"svg", [](const Mode& m) { return !m.sequence; },
       "it applies to single frames"},
      {"local_method", [](const Mode& m) { return m.local && !m.evaluate; },
       "it applies to --method=local, which solves nothing with "
       "--evaluate_pose"},
      {"num_starts", [](const Mode& m) { return m.local && !m.evaluate; },
       "it applies to --method=local, which solves nothing with "
       "--evaluate_pose"},
      {"max_iterations",
       [](const Mode& m) {
         return (m.local && !m.evaluate) || (m.sequence && !m.sdp_every_frame);
       },
       "it applies to --method=local and to tracked sequence frames"},
      {"lambda",
       [](const Mode& m) {
         return m.penalty && ((m.local && !m.evaluate) ||
                              (m.sequence && !m.sdp_every_frame));
       },
       "the penalty weight applies with --limits=penalty (--method=local or "
       "tracking); with bounds the penalty is 0 inside the limits"},
      {"limits",
       [](const Mode& m) {
         return !m.penalty || (m.local && !m.evaluate) ||
                (m.sequence && !m.sdp_every_frame);
       },
       "--limits=penalty applies to --method=local and tracking; SDP-IK always "
       "bounds the angles"},
      {"frames", [](const Mode& m) { return !m.synthetic; },
       "it selects frames of --observations or --motion"},
      {"clamp_motion_to_limits", [](const Mode& m) { return m.motion; },
       "it applies to --motion"},
      {"sdp_every_frame", [](const Mode& m) { return m.sequence; },
       "it applies to sequence mode"},
      {"threads", [](const Mode& m) { return m.sequence; },
       "it applies to sequence mode"},
      {"chunk_frames", [](const Mode& m) { return m.sequence; },
       "it applies to sequence mode"},
      {"reseed_mm",
       [](const Mode& m) { return m.sequence && !m.sdp_every_frame; },
       "it applies to tracked sequence frames"},
      {"reseed_factor",
       [](const Mode& m) { return m.sequence && !m.sdp_every_frame; },
       "it applies to tracked sequence frames"},
      {"output_csv", [](const Mode& m) { return m.sequence; },
       "it applies to sequence mode"},
      {"output_bvh", [](const Mode& m) { return m.sequence; },
       "it applies to sequence mode"},
      {"progress", [](const Mode& m) { return m.sequence; },
       "it applies to sequence mode"},
      {"frame_time", [](const Mode&) { return !Value("output_bvh").empty(); },
       "it applies to --output_bvh"},
      {"bvh_mm_per_unit",
       [](const Mode& m) { return m.bvh || !Value("output_bvh").empty(); },
       "it applies to a .bvh --skeleton or --motion and to --output_bvh"},
      {"limits_file", [](const Mode& m) { return m.sequence && m.bvh; },
       "it applies to a .bvh --skeleton or --motion in sequence mode"},
      {"moment_families",
       [](const Mode&) { return Value("relaxation") == "moment"; },
       "it needs --relaxation=moment"},
      {"rotation_cuts",
       [](const Mode&) { return Value("relaxation") != "moment"; },
       "it applies to --relaxation=gram"},
      {"calibrated_skeleton",
       [](const Mode&) { return Value("calibrate_bones") == "true"; },
       "it needs --calibrate_bones"},
      {"calibration_prior",
       [](const Mode&) { return Value("calibrate_bones") == "true"; },
       "it needs --calibrate_bones"},
  };
  return rules;
}

// The SDP-IK flags (sdp_ik_flags.cc): everywhere SDP-IK runs.
constexpr const char* kSdpIkFlags[] = {
    "relaxation",
    "moment_families",
    "rotation_cuts",
    "sdp_max_time_s",
    "sdp_max_iterations",
    "sdp_early_stop",
    "sdp_early_stop_candidates",
    "fallback_starts",
    "fallback_patience",
};

// The folder of the running binary (Linux /proc/self/exe), or "".
std::string BinaryDirectory() {
  char buffer[4096];
  const ssize_t n = readlink("/proc/self/exe", buffer, sizeof(buffer) - 1);
  if (n <= 0) return "";
  std::string path(buffer, static_cast<size_t>(n));
  const size_t slash = path.rfind('/');
  return slash == std::string::npos ? "" : path.substr(0, slash);
}

bool Exists(const std::string& path) {
  std::ifstream file(path);
  return file.good();
}

}  // namespace

bool CheckFlagsApply(std::string* error) {
  const Mode mode = CurrentMode();
  for (const Rule& rule : Rules()) {
    if (Given(rule.flag) && !rule.applies(mode)) {
      *error = std::string("--") + rule.flag + " does not apply to " +
               mode.name + " (" + rule.where + ")";
      return false;
    }
  }
  if (mode.local) {
    for (const char* flag : kSdpIkFlags) {
      if (Given(flag)) {
        *error = std::string("--") + flag + " does not apply to " + mode.name +
                 " (it applies where SDP-IK runs: --method=sdp_ik or sequence "
                 "mode)";
        return false;
      }
    }
  }
  return true;
}

void ShowIkToolFlags(const char* argv0) {
  // Every flag whose defining file is under tools/: ik_tool's own flags live
  // in three files, and gflags' --helpshort lists only ik_tool.cc's.
  gflags::ShowUsageWithFlagsRestrict(argv0, "tools/");
}

std::string CliMessage(const std::string& library_message) {
  static const struct {
    const char* option;
    const char* flag;
  } kNames[] = {
      {"set UrdfImportOptions::skip_unsupported_joints",
       "pass --skip_unsupported_joints"},
      {"UrdfImportOptions::skip_unsupported_joints",
       "--skip_unsupported_joints"},
      {"BvhExportOptions::mm_per_unit", "--bvh_mm_per_unit"},
      {"BvhImportOptions::mm_per_unit", "--bvh_mm_per_unit"},
      {"exact_fit_tolerance_mm", "--exact_mm"},
      {"limit_weight", "--lambda"},
      {"max_iterations", "--max_iterations"},
      {"num_starts", "--num_starts"},
  };
  std::string out = library_message;
  for (const auto& name : kNames) {
    const std::string option = name.option;
    for (size_t at = out.find(option); at != std::string::npos;
         at = out.find(option, at + 1)) {
      // Whole names only, and not inside a name already rewritten.
      const bool left_ok =
          at == 0 || !(std::isalnum(out[at - 1]) || out[at - 1] == '_' ||
                       out[at - 1] == '-');
      const size_t end = at + option.size();
      const bool right_ok =
          end >= out.size() || !(std::isalnum(out[end]) || out[end] == '_');
      if (left_ok && right_ok) {
        out.replace(at, option.size(), name.flag);
        at += std::string(name.flag).size() - 1;
      }
    }
  }
  return out;
}

std::string ResolveDataPath(const std::string& path) {
  if (Exists(path)) return path;
  const std::string prefix = "data/";
  if (path.compare(0, prefix.size(), prefix) != 0) return path;
  const std::string bin = BinaryDirectory();
  if (bin.empty()) return path;
  const std::string installed =
      bin + "/../share/ceres_ik/" + path.substr(prefix.size());
  return Exists(installed) ? installed : path;
}

std::vector<std::string> ResolveFlagfileArguments(int argc, char** argv) {
  std::vector<std::string> args(argv, argv + argc);
  const std::string flag = "--flagfile=";
  for (std::string& a : args) {
    if (a.compare(0, flag.size(), flag) == 0) {
      a = flag + ResolveDataPath(a.substr(flag.size()));
    }
  }
  return args;
}

}  // namespace ceres_ik
