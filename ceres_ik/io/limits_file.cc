#include "ceres_ik/io/limits_file.h"

#include <cmath>
#include <map>

#include "ceres_ik/io/internal/json_reader.h"
#include "sdp/internal/logging.h"
#include "sdp/internal/quote.h"

namespace ceres_ik {
namespace {

using io_internal::Json;
using io_internal::JsonReader;

constexpr char kFormat[] = "ceres_ik/limits";
constexpr int kVersion = 1;
constexpr double kTwoPi = 2.0 * M_PI;

// Angular distance from a to b, in [0, pi].
double AngularDistance(double a, double b) {
  return std::abs(std::remainder(a - b, kTwoPi));
}

// Where `angle` goes: the 2 pi shift closest to the interval centre if it
// fits, else the nearer limit. Returns 0 if inside, 1 if wrapped, 2 if
// clamped; `violation` is the distance of a clamped angle from the interval.
int ClampAngle(double lower, double upper, double* angle, double* violation) {
  *violation = 0.0;
  if (*angle >= lower && *angle <= upper) return 0;
  const double centre = 0.5 * (lower + upper);
  const double shifted =
      *angle - kTwoPi * std::round((*angle - centre) / kTwoPi);
  if (shifted >= lower && shifted <= upper) {
    *angle = shifted;
    return 1;
  }
  const double to_lower = AngularDistance(shifted, lower);
  const double to_upper = AngularDistance(shifted, upper);
  *angle = to_lower <= to_upper ? lower : upper;
  *violation = std::min(to_lower, to_upper);
  return 2;
}

void ClampOrCount(const Skeleton& skeleton, std::vector<Pose>* poses,
                  bool modify, LimitClampReport* report) {
  LimitClampReport r;
  r.outside_per_dof.assign(skeleton.num_dofs(), 0);
  for (Pose& pose : *poses) {
    CHECK_EQ(static_cast<int>(pose.angles.size()), skeleton.num_dofs());
    for (int i = 0; i < skeleton.num_dofs(); ++i) {
      const DofInfo& dof = skeleton.dof(i);
      double angle = pose.angles[i];
      double violation = 0.0;
      ++r.num_values;
      const int outcome = ClampAngle(dof.lower, dof.upper, &angle, &violation);
      if (outcome == 0) continue;
      ++r.num_outside;
      ++r.outside_per_dof[i];
      if (outcome == 1) {
        ++r.num_wrapped;
      } else {
        ++r.num_clamped;
        r.max_violation_rad = std::max(r.max_violation_rad, violation);
      }
      if (modify) pose.angles[i] = angle;
    }
  }
  if (report != nullptr) *report = std::move(r);
}

}  // namespace

bool ApplyLimitsJson(const std::string& text, const std::string& source,
                     const Skeleton& input, Skeleton* output,
                     std::string* error) {
  Json root;
  if (!io_internal::ParseJson(text, source, &root, error)) return false;
  JsonReader reader(source);
  if (!reader.RequireObject(root, "")) {
    *error = reader.error();
    return false;
  }
  for (auto it = root.begin(); it != root.end(); ++it) {
    const std::string& key = it.key();
    if (key != "format" && key != "version" && key != "units" &&
        key != "limits" && key != "description") {
      reader.Fail("/" + key,
                  "unknown field (expected format, version, units, "
                  "description, limits)");
      *error = reader.error();
      return false;
    }
  }
  if (root.contains("format")) {
    std::string format;
    if (!reader.GetString(root, "", "format", &format)) {
      *error = reader.error();
      return false;
    }
    if (format != kFormat) {
      reader.Fail("/format", "expected \"" + std::string(kFormat) + "\"");
      *error = reader.error();
      return false;
    }
  }
  if (root.contains("version")) {
    int version = 0;
    if (!reader.GetInt(root, "", "version", &version) || version != kVersion) {
      reader.Fail("/version", "expected 1");
      *error = reader.error();
      return false;
    }
  }
  double mm_per_unit = 1.0;
  double rad_per_unit = M_PI / 180.0;
  if (!io_internal::ReadUnits(root, &reader, &mm_per_unit, &rad_per_unit)) {
    *error = reader.error();
    return false;
  }
  auto limits = root.find("limits");
  if (limits == root.end() || !limits->is_object()) {
    reader.Fail("/limits",
                "missing or not an object of \"joint.dof\": "
                "[lower, upper] entries");
    *error = reader.error();
    return false;
  }

  std::map<std::string, int> dof_by_name;
  for (int i = 0; i < input.num_dofs(); ++i) dof_by_name[input.DofName(i)] = i;
  std::vector<JointSpec> joints = input.joints();
  // Joint-wide entries first, so that a "joint.dof" entry wins.
  for (int pass = 0; pass < 2; ++pass) {
    for (auto it = limits->begin(); it != limits->end(); ++it) {
      const std::string path = "/limits/" + it.key();
      double bounds[2];
      if (!reader.AsNumbers(*it, path, 2, bounds)) {
        *error = reader.error();
        return false;
      }
      const double lower = bounds[0] * rad_per_unit;
      const double upper = bounds[1] * rad_per_unit;
      if (lower > upper) {
        reader.Fail(path, "lower > upper");
        *error = reader.error();
        return false;
      }
      auto dof = dof_by_name.find(it.key());
      const int joint = input.FindJoint(it.key());
      if (dof == dof_by_name.end() && joint < 0) {
        reader.Fail(path,
                    "names no DOF (\"joint.dofname\") and no joint of "
                    "skeleton " +
                        sdp::internal::Quote(input.name()));
        *error = reader.error();
        return false;
      }
      if (pass == 0 && dof == dof_by_name.end()) {
        if (joints[joint].dofs.empty()) {
          reader.Fail(path, "joint has no DOF");
          *error = reader.error();
          return false;
        }
        for (DofSpec& spec : joints[joint].dofs) {
          spec.lower = lower;
          spec.upper = upper;
        }
      } else if (pass == 1 && dof != dof_by_name.end()) {
        const DofInfo& info = input.dof(dof->second);
        DofSpec& spec = joints[info.joint].dofs[info.index_in_joint];
        spec.lower = lower;
        spec.upper = upper;
      }
    }
  }
  Skeleton result;
  std::string create_error;
  if (!Skeleton::Create(input.name(), joints, &result, &create_error)) {
    *error = source + ": " + create_error;
    return false;
  }
  *output = std::move(result);
  return true;
}

bool ApplyLimitsFile(const std::string& path, const Skeleton& input,
                     Skeleton* output, std::string* error) {
  std::string text;
  if (!io_internal::ReadFile(path, &text, error)) return false;
  return ApplyLimitsJson(text, path, input, output, error);
}

void ClampPosesToLimits(const Skeleton& skeleton, std::vector<Pose>* poses,
                        LimitClampReport* report) {
  CHECK(poses != nullptr);
  ClampOrCount(skeleton, poses, /*modify=*/true, report);
}

void CountLimitViolations(const Skeleton& skeleton,
                          const std::vector<Pose>& poses,
                          LimitClampReport* report) {
  std::vector<Pose> copy = poses;
  ClampOrCount(skeleton, &copy, /*modify=*/false, report);
}

}  // namespace ceres_ik
