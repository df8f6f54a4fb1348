#include "tools/pose_file.h"

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "nlohmann/json.hpp"

namespace ceres_ik {
namespace {

using Json = nlohmann::json;

bool ReadPose(const Json& frame, const std::string& where,
              const Skeleton& skeleton, Pose* pose, std::string* error) {
  auto fail = [&](const std::string& message) {
    *error = where + ": " + message;
    return false;
  };
  if (!frame.is_object() || !frame.contains("root") ||
      !frame.contains("dofs")) {
    return fail("needs 'root' and 'dofs' (an ik_tool result file)");
  }
  const Json& root = frame["root"];
  if (!root.is_object()) return fail("root: not an object");
  const Json t = root.value("translation_mm", Json());
  const Json q = root.value("rotation_wxyz", Json());
  if (!t.is_array() || t.size() != 3 || !q.is_array() || q.size() != 4) {
    return fail("root needs translation_mm [3] and rotation_wxyz [4]");
  }
  *pose = Pose::Zero(skeleton);
  for (int k = 0; k < 3; ++k) {
    if (!t[k].is_number()) return fail("root.translation_mm: not a number");
    pose->world_t_root[k] = t[k].get<double>();
  }
  double wxyz[4];
  for (int k = 0; k < 4; ++k) {
    if (!q[k].is_number()) return fail("root.rotation_wxyz: not a number");
    wxyz[k] = q[k].get<double>();
  }
  pose->world_R_root = Eigen::Quaterniond(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
  if (!(pose->world_R_root.norm() > 0.0)) {
    return fail("root.rotation_wxyz: zero quaternion");
  }
  pose->world_R_root.normalize();
  std::map<std::string, int> dof_index;
  for (int i = 0; i < skeleton.num_dofs(); ++i) {
    dof_index[skeleton.DofName(i)] = i;
  }
  std::vector<bool> given(skeleton.num_dofs(), false);
  const Json& dofs = frame["dofs"];
  if (!dofs.is_array()) return fail("dofs: not an array");
  for (size_t k = 0; k < dofs.size(); ++k) {
    const Json& d = dofs[k];
    const std::string at = "dofs/" + std::to_string(k);
    if (!d.is_object() || !d.contains("name") || !d["name"].is_string() ||
        !d.contains("angle_deg") || !d["angle_deg"].is_number()) {
      return fail(at + ": needs name and angle_deg");
    }
    const auto it = dof_index.find(d["name"].get<std::string>());
    if (it == dof_index.end()) {
      return fail(at + ": no DOF '" + d["name"].get<std::string>() +
                  "' in skeleton '" + skeleton.name() + "'");
    }
    pose->angles[it->second] = d["angle_deg"].get<double>() * M_PI / 180.0;
    given[it->second] = true;
  }
  for (int i = 0; i < skeleton.num_dofs(); ++i) {
    if (!given[i])
      return fail("dofs: no angle for '" + skeleton.DofName(i) + "'");
  }
  if (!pose->IsValidFor(skeleton)) return fail("non-finite values");
  return true;
}

}  // namespace

bool LoadPosesFromResultFile(const std::string& path, const Skeleton& skeleton,
                             std::vector<Pose>* poses, std::string* error) {
  std::ifstream file(path);
  if (!file) {
    *error = path + ": cannot open";
    return false;
  }
  std::stringstream text;
  text << file.rdbuf();
  const Json json =
      Json::parse(text.str(), nullptr, /*allow_exceptions=*/false);
  if (json.is_discarded()) {
    *error = path + ": not valid JSON";
    return false;
  }
  poses->clear();
  if (json.is_object() && json.contains("frames")) {
    const Json& frames = json["frames"];
    if (!frames.is_array() || frames.empty()) {
      *error = path + ": frames: not a non-empty array";
      return false;
    }
    for (size_t f = 0; f < frames.size(); ++f) {
      Pose pose;
      if (!ReadPose(frames[f], path + ": frames/" + std::to_string(f), skeleton,
                    &pose, error)) {
        return false;
      }
      poses->push_back(pose);
    }
    return true;
  }
  Pose pose;
  if (!ReadPose(json, path, skeleton, &pose, error)) return false;
  poses->push_back(pose);
  return true;
}

}  // namespace ceres_ik
