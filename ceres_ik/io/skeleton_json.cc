#include "ceres_ik/io/skeleton_json.h"

#include <cmath>
#include <utility>

#include "ceres_ik/internal/safe_normalize.h"
#include "ceres_ik/io/internal/json_reader.h"

namespace ceres_ik {
namespace {

using io_internal::Json;
using io_internal::JsonReader;

constexpr char kFormat[] = "ceres_ik/skeleton";
constexpr int kVersion = 1;

bool ReadRestRotation(const Json& value, const std::string& path,
                      double rad_per_unit, JsonReader* reader,
                      Eigen::Quaterniond* rotation) {
  if (!reader->RequireObject(value, path)) return false;
  if (value.size() != 1 && !(value.size() == 2 && value.contains("axis") &&
                             value.contains("angle"))) {
    return reader->Fail(path,
                        "give exactly one of {\"axis\", \"angle\"}, "
                        "\"rpy\" or \"quaternion_wxyz\"");
  }
  if (value.contains("axis")) {
    Eigen::Vector3d axis;
    double angle = 0.0;
    if (!reader->AsVector3(value["axis"], path + "/axis", &axis)) return false;
    if (!reader->GetNumber(value, path, "angle", &angle)) return false;
    // Overflow-safe: [1e200, 1e200, 0] is a direction, not zero.
    if (!internal::SafeNormalize(&axis)) {
      return reader->Fail(path + "/axis", "axis is the zero vector");
    }
    *rotation = Eigen::AngleAxisd(angle * rad_per_unit, axis);
    return true;
  }
  if (value.contains("rpy")) {
    Eigen::Vector3d rpy;
    if (!reader->AsVector3(value["rpy"], path + "/rpy", &rpy)) return false;
    rpy *= rad_per_unit;
    // URDF convention: fixed axes X then Y then Z, R = Rz(y) Ry(p) Rx(r).
    *rotation = Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX());
    return true;
  }
  if (value.contains("quaternion_wxyz")) {
    double q[4];
    if (!reader->AsNumbers(value["quaternion_wxyz"], path + "/quaternion_wxyz",
                           4, q)) {
      return false;
    }
    *rotation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
    if (!internal::SafeNormalize(&rotation->coeffs())) {
      return reader->Fail(path + "/quaternion_wxyz", "zero quaternion");
    }
    return true;
  }
  return reader->Fail(path,
                      "unknown rest rotation form (use \"axis\"+\"angle\", "
                      "\"rpy\" or \"quaternion_wxyz\")");
}

bool ReadDof(const Json& value, const std::string& path, double rad_per_unit,
             JsonReader* reader, DofSpec* dof) {
  if (!reader->RequireObject(value, path)) return false;
  if (!reader->CheckKnownFields(value, path,
                                {"name", "axis", "limits", "comment"})) {
    return false;
  }
  if (value.contains("name")) {
    if (!reader->GetString(value, path, "name", &dof->name)) return false;
  }
  if (!value.contains("axis"))
    return reader->Fail(path, "missing field 'axis'");
  if (!reader->AsVector3(value["axis"], path + "/axis", &dof->axis)) {
    return false;
  }
  if (internal::IsZeroVector(dof->axis)) {
    return reader->Fail(path + "/axis", "axis is the zero vector");
  }
  if (!value.contains("limits")) {
    return reader->Fail(path, "missing field 'limits' ([lower, upper])");
  }
  double limits[2];
  if (!reader->AsNumbers(value["limits"], path + "/limits", 2, limits)) {
    return false;
  }
  if (limits[0] > limits[1]) {
    return reader->Fail(path + "/limits", "lower limit > upper limit");
  }
  dof->lower = limits[0] * rad_per_unit;
  dof->upper = limits[1] * rad_per_unit;
  return true;
}

bool ReadJoint(const Json& value, const std::string& path, double mm_per_unit,
               double rad_per_unit, JsonReader* reader, JointSpec* joint) {
  if (!reader->RequireObject(value, path)) return false;
  if (!reader->CheckKnownFields(
          value, path,
          {"name", "parent", "offset", "rest_rotation", "dofs", "comment"})) {
    return false;
  }
  if (!reader->GetString(value, path, "name", &joint->name)) return false;
  if (joint->name.empty()) return reader->Fail(path + "/name", "empty name");
  auto parent = value.find("parent");
  if (parent != value.end() && !parent->is_null()) {
    if (!parent->is_string()) {
      return reader->Fail(path + "/parent", "expected a joint name or null");
    }
    joint->parent = parent->get<std::string>();
    if (joint->parent.empty()) {
      return reader->Fail(path + "/parent", "empty parent name (use null)");
    }
  }
  if (value.contains("offset")) {
    if (!reader->AsVector3(value["offset"], path + "/offset", &joint->offset)) {
      return false;
    }
    joint->offset *= mm_per_unit;
  }
  if (value.contains("rest_rotation")) {
    if (!ReadRestRotation(value["rest_rotation"], path + "/rest_rotation",
                          rad_per_unit, reader, &joint->rest_rotation)) {
      return false;
    }
  }
  if (value.contains("dofs")) {
    const Json& dofs = value["dofs"];
    if (!dofs.is_array())
      return reader->Fail(path + "/dofs", "expected an array");
    if (dofs.size() > 3) {
      return reader->Fail(path + "/dofs",
                          "more than 3 DOF (" + std::to_string(dofs.size()) +
                              "); a joint has 0 to 3 rotations");
    }
    for (size_t k = 0; k < dofs.size(); ++k) {
      DofSpec dof;
      if (!ReadDof(dofs[k], path + "/dofs/" + std::to_string(k), rad_per_unit,
                   reader, &dof)) {
        return false;
      }
      joint->dofs.push_back(dof);
    }
  }
  return true;
}

}  // namespace

bool ParseSkeletonJson(const std::string& text, const std::string& source,
                       Skeleton* skeleton, std::string* error) {
  Json root;
  if (!io_internal::ParseJson(text, source, &root, error)) return false;
  JsonReader reader(source);
  auto fail = [&]() {
    *error = reader.error();
    return false;
  };
  if (!reader.RequireObject(root, "")) return fail();
  if (!reader.CheckKnownFields(root, "",
                               {"format", "version", "name", "description",
                                "units", "joints", "comment"})) {
    return fail();
  }
  if (!reader.CheckFormatAndVersion(root, kFormat, kVersion)) return fail();
  std::string name;
  if (root.contains("name") && !reader.GetString(root, "", "name", &name)) {
    return fail();
  }
  double mm_per_unit = 1.0, rad_per_unit = 1.0;
  if (!io_internal::ReadUnits(root, &reader, &mm_per_unit, &rad_per_unit)) {
    return fail();
  }
  auto joints_it = root.find("joints");
  if (joints_it == root.end()) {
    reader.Fail("", "missing field 'joints'");
    return fail();
  }
  if (!joints_it->is_array() || joints_it->empty()) {
    reader.Fail("/joints", "expected a non-empty array of joints");
    return fail();
  }
  std::vector<JointSpec> joints;
  joints.reserve(joints_it->size());
  for (size_t i = 0; i < joints_it->size(); ++i) {
    JointSpec joint;
    if (!ReadJoint((*joints_it)[i], "/joints/" + std::to_string(i), mm_per_unit,
                   rad_per_unit, &reader, &joint)) {
      return fail();
    }
    joints.push_back(std::move(joint));
    // Each joint's DOM is released once read: the DOM is several times the
    // size of the joints (a 100k-joint chain: ~100 MB).
    (*joints_it)[i] = nullptr;
  }
  root = Json();
  std::string validation;
  if (!Skeleton::Create(name, joints, skeleton, &validation)) {
    *error = source + ": " + validation;
    return false;
  }
  return true;
}

bool LoadSkeletonJson(const std::string& path, Skeleton* skeleton,
                      std::string* error) {
  std::string text;
  if (!io_internal::ReadFile(path, &text, error)) return false;
  return ParseSkeletonJson(text, path, skeleton, error);
}

std::string SkeletonToJson(const Skeleton& skeleton) {
  constexpr double kDegPerRad = 180.0 / M_PI;
  using OrderedJson = nlohmann::ordered_json;
  OrderedJson root = OrderedJson::object();
  root["format"] = kFormat;
  root["version"] = kVersion;
  root["name"] = skeleton.name();
  root["units"] = {{"length", "mm"}, {"angle", "deg"}};
  OrderedJson joints = OrderedJson::array();
  for (int j = 0; j < skeleton.num_joints(); ++j) {
    const JointSpec& spec = skeleton.joint(j);
    OrderedJson joint = OrderedJson::object();
    joint["name"] = spec.name;
    if (skeleton.parent(j) >= 0) {
      joint["parent"] = skeleton.joint(skeleton.parent(j)).name;
      joint["offset"] = {spec.offset.x(), spec.offset.y(), spec.offset.z()};
    }
    if (!spec.rest_rotation.coeffs().isApprox(
            Eigen::Quaterniond::Identity().coeffs(), 0.0)) {
      const Eigen::Quaterniond& q = spec.rest_rotation;
      joint["rest_rotation"] = {
          {"quaternion_wxyz", {q.w(), q.x(), q.y(), q.z()}}};
    }
    if (!spec.dofs.empty()) {
      OrderedJson dofs = OrderedJson::array();
      for (const DofSpec& d : spec.dofs) {
        OrderedJson dof = OrderedJson::object();
        if (!d.name.empty()) dof["name"] = d.name;
        dof["axis"] = {d.axis.x(), d.axis.y(), d.axis.z()};
        dof["limits"] = {d.lower * kDegPerRad, d.upper * kDegPerRad};
        dofs.push_back(dof);
      }
      joint["dofs"] = dofs;
    }
    joints.push_back(joint);
  }
  root["joints"] = joints;
  return root.dump(2) + "\n";
}

bool SaveSkeletonJson(const Skeleton& skeleton, const std::string& path,
                      std::string* error) {
  return io_internal::WriteFile(path, SkeletonToJson(skeleton), error);
}

}  // namespace ceres_ik
