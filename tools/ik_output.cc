#include "tools/ik_output.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>

#include "ceres_ik/forward_kinematics.h"
#include "nlohmann/json.hpp"

namespace ceres_ik {
namespace {

using Json = nlohmann::ordered_json;
constexpr double kDegPerRad = 180.0 / M_PI;

Json Vector(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

Json FrameToJson(const Skeleton& skeleton, const FrameResult& result) {
  Json out = Json::object();
  out["frame"] = result.frame;
  out["status"] = result.status;
  out["certified"] = result.certified;
  out["cost_mm"] = result.cost_mm;
  out["objective_f_mm2"] = result.objective_f_mm2;
  out["max_error_mm"] = result.max_error_mm;
  out["max_limit_violation_deg"] = result.max_limit_violation_deg;
  for (const JsonNumber& n : result.numbers) {
    if (!std::isfinite(n.value)) {
      // JSON has no infinity: a missing bound is null.
      out[n.name] = nullptr;
    } else if (n.is_integer) {
      out[n.name] = static_cast<int64_t>(n.value);
    } else {
      out[n.name] = n.value;
    }
  }
  for (const auto& f : result.flags) out[f.first] = f.second;
  Json timings = Json::object();
  for (const auto& t : result.timings_ms) timings[t.first] = t.second;
  out["timings_ms"] = timings;

  const Pose& pose = result.pose;
  const Eigen::Quaterniond& q = pose.world_R_root;
  Json root = Json::object();
  root["joint"] = skeleton.joint(Skeleton::kRoot).name;
  root["translation_mm"] = Vector(pose.world_t_root);
  root["rotation_wxyz"] = {q.w(), q.x(), q.y(), q.z()};
  const Eigen::AngleAxisd axis_angle(q);
  root["rotation_axis_angle_deg"] = {
      axis_angle.axis().x(), axis_angle.axis().y(), axis_angle.axis().z(),
      axis_angle.angle() * kDegPerRad};
  out["root"] = root;

  Json dofs = Json::array();
  for (int i = 0; i < skeleton.num_dofs(); ++i) {
    const DofInfo& info = skeleton.dof(i);
    Json dof = Json::object();
    dof["name"] = skeleton.DofName(i);
    dof["joint"] = skeleton.joint(info.joint).name;
    dof["angle_deg"] = pose.angles[i] * kDegPerRad;
    dof["lower_deg"] = info.lower * kDegPerRad;
    dof["upper_deg"] = info.upper * kDegPerRad;
    dofs.push_back(dof);
  }
  out["dofs"] = dofs;

  std::vector<const JointObservation*> observed(skeleton.num_joints(), nullptr);
  for (const JointObservation& o : result.observations.joints) {
    observed[o.joint] = &o;
  }
  const std::vector<Eigen::Vector3d> x = JointPositions(skeleton, pose);
  Json joints = Json::array();
  for (int j = 0; j < skeleton.num_joints(); ++j) {
    Json joint = Json::object();
    joint["name"] = skeleton.joint(j).name;
    joint["position_mm"] = Vector(x[j]);
    if (observed[j] != nullptr) {
      joint["observed_mm"] = Vector(observed[j]->position);
      joint["error_mm"] = (x[j] - observed[j]->position).norm();
    }
    joints.push_back(joint);
  }
  out["joints"] = joints;
  return out;
}

}  // namespace

std::string ResultsToJson(const Skeleton& skeleton, const std::string& method,
                          const std::vector<FrameResult>& frames) {
  Json out = Json::object();
  out["format"] = "ceres_ik/result";
  out["version"] = 1;
  out["skeleton"] = skeleton.name();
  out["method"] = method;
  out["units"] = {{"length", "mm"}, {"angle", "deg"}};
  if (frames.size() == 1) {
    const Json frame = FrameToJson(skeleton, frames[0]);
    for (const auto& item : frame.items()) {
      out[item.key()] = item.value();
    }
  } else {
    Json list = Json::array();
    for (const FrameResult& f : frames)
      list.push_back(FrameToJson(skeleton, f));
    out["frames"] = list;
  }
  return out.dump(2) + "\n";
}

bool CheckOutputPath(const std::string& flag, const std::string& path,
                     std::string* error) {
  const std::string what = flag + "=" + path + ": ";
  struct stat info;
  if (stat(path.c_str(), &info) == 0 && S_ISDIR(info.st_mode)) {
    *error = what + "is a directory, not a file";
    return false;
  }
  const std::string::size_type slash = path.rfind('/');
  const std::string dir = slash == std::string::npos ? "."
                          : slash == 0               ? "/"
                                                     : path.substr(0, slash);
  if (stat(dir.c_str(), &info) != 0) {
    *error = what + "directory '" + dir + "' does not exist";
    return false;
  }
  if (!S_ISDIR(info.st_mode)) {
    *error = what + "'" + dir + "' is not a directory";
    return false;
  }
  if (access(dir.c_str(), W_OK) != 0) {
    *error = what + "directory '" + dir + "' is not writable (" +
             std::strerror(errno) + ")";
    return false;
  }
  return true;
}

}  // namespace ceres_ik
