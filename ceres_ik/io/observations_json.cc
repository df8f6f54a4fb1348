#include "ceres_ik/io/observations_json.h"

#include "ceres_ik/io/internal/json_reader.h"
#include "sdp/internal/quote.h"

namespace ceres_ik {
namespace {

using io_internal::Json;
using io_internal::JsonReader;

constexpr char kFormat[] = "ceres_ik/observations";
constexpr int kVersion = 1;

bool ReadFrame(const Json& joints, const std::string& path,
               const Skeleton& skeleton, double mm_per_unit, JsonReader* reader,
               Observations* observations) {
  if (!joints.is_array()) return reader->Fail(path, "expected an array");
  if (joints.empty()) {
    return reader->Fail(path, "no observed joints (empty frame)");
  }
  std::vector<int> seen_at(skeleton.num_joints(), -1);
  for (size_t i = 0; i < joints.size(); ++i) {
    const std::string item = path + "/" + std::to_string(i);
    const Json& value = joints[i];
    if (!reader->RequireObject(value, item)) return false;
    if (!reader->CheckKnownFields(value, item,
                                  {"name", "position", "weight", "comment"})) {
      return false;
    }
    std::string name;
    if (!reader->GetString(value, item, "name", &name)) return false;
    JointObservation o;
    o.joint = skeleton.FindJoint(name);
    if (o.joint < 0) {
      return reader->Fail(item + "/name",
                          "unknown joint " + sdp::internal::Quote(name) +
                              " (not in skeleton " +
                              sdp::internal::Quote(skeleton.name()) + ")");
    }
    if (seen_at[o.joint] >= 0) {
      return reader->Fail(item + "/name",
                          "joint " + sdp::internal::Quote(name) +
                              " already observed at " + path + "/" +
                              std::to_string(seen_at[o.joint]));
    }
    seen_at[o.joint] = static_cast<int>(i);
    if (!value.contains("position")) {
      return reader->Fail(item, "missing field 'position'");
    }
    if (!reader->AsVector3(value["position"], item + "/position",
                           &o.position)) {
      return false;
    }
    o.position *= mm_per_unit;
    // The range ValidateObservations accepts (observations.h), checked here
    // so that the message names the file and the field.
    if (!ObservedPositionInRange(o.position)) {
      return reader->Fail(item + "/position",
                          "position is out of range (|coordinate| <= 1e9 mm)");
    }
    if (value.contains("weight")) {
      if (!reader->GetNumber(value, item, "weight", &o.weight)) return false;
      if (!ObservationWeightInRange(o.weight)) {
        return reader->Fail(item + "/weight", "weight must be > 0 and <= 1e9");
      }
    }
    observations->joints.push_back(o);
  }
  return true;
}

}  // namespace

bool ParseObservationsJson(const std::string& text, const std::string& source,
                           const Skeleton& skeleton,
                           std::vector<ObservationFrame>* frames,
                           std::string* error) {
  frames->clear();
  Json root;
  if (!io_internal::ParseJson(text, source, &root, error)) return false;
  JsonReader reader(source);
  auto fail = [&]() {
    *error = reader.error();
    frames->clear();
    return false;
  };
  if (!reader.RequireObject(root, "")) return fail();
  if (!reader.CheckKnownFields(root, "",
                               {"format", "version", "description", "units",
                                "frames", "joints", "comment"})) {
    return fail();
  }
  if (!reader.CheckFormatAndVersion(root, kFormat, kVersion)) return fail();
  double mm_per_unit = 1.0, rad_per_unit = 1.0;
  if (!io_internal::ReadUnits(root, &reader, &mm_per_unit, &rad_per_unit)) {
    return fail();
  }
  if (root.contains("joints") && root.contains("frames")) {
    reader.Fail("",
                "give either 'frames' or a single-frame 'joints', not both");
    return fail();
  }
  if (root.contains("joints")) {
    ObservationFrame frame;
    if (!ReadFrame(root["joints"], "/joints", skeleton, mm_per_unit, &reader,
                   &frame.observations)) {
      return fail();
    }
    frames->push_back(frame);
    return true;
  }
  if (!root.contains("frames")) {
    reader.Fail("", "missing field 'frames' (or a single-frame 'joints')");
    return fail();
  }
  const Json& list = root["frames"];
  if (!list.is_array() || list.empty()) {
    reader.Fail("/frames", "expected a non-empty array of frames");
    return fail();
  }
  for (size_t f = 0; f < list.size(); ++f) {
    const std::string path = "/frames/" + std::to_string(f);
    if (!reader.RequireObject(list[f], path)) return fail();
    if (!reader.CheckKnownFields(list[f], path,
                                 {"frame", "joints", "comment"})) {
      return fail();
    }
    ObservationFrame frame;
    frame.frame = static_cast<int>(f);
    if (list[f].contains("frame") &&
        !reader.GetInt(list[f], path, "frame", &frame.frame)) {
      return fail();
    }
    if (!list[f].contains("joints")) {
      reader.Fail(path, "missing field 'joints'");
      return fail();
    }
    if (!ReadFrame(list[f]["joints"], path + "/joints", skeleton, mm_per_unit,
                   &reader, &frame.observations)) {
      return fail();
    }
    frames->push_back(frame);
  }
  return true;
}

bool LoadObservationsJson(const std::string& path, const Skeleton& skeleton,
                          std::vector<ObservationFrame>* frames,
                          std::string* error) {
  std::string text;
  if (!io_internal::ReadFile(path, &text, error)) return false;
  return ParseObservationsJson(text, path, skeleton, frames, error);
}

std::string ObservationsToJson(const Skeleton& skeleton,
                               const std::vector<ObservationFrame>& frames) {
  using OrderedJson = nlohmann::ordered_json;
  OrderedJson root = OrderedJson::object();
  root["format"] = kFormat;
  root["version"] = kVersion;
  root["units"] = {{"length", "mm"}};
  OrderedJson list = OrderedJson::array();
  for (const ObservationFrame& frame : frames) {
    OrderedJson joints = OrderedJson::array();
    for (const JointObservation& o : frame.observations.joints) {
      OrderedJson item = OrderedJson::object();
      item["name"] = skeleton.joint(o.joint).name;
      item["position"] = {o.position.x(), o.position.y(), o.position.z()};
      if (o.weight != 1.0) item["weight"] = o.weight;
      joints.push_back(item);
    }
    list.push_back({{"frame", frame.frame}, {"joints", joints}});
  }
  root["frames"] = list;
  return root.dump(2) + "\n";
}

bool SaveObservationsJson(const Skeleton& skeleton,
                          const std::vector<ObservationFrame>& frames,
                          const std::string& path, std::string* error) {
  return io_internal::WriteFile(path, ObservationsToJson(skeleton, frames),
                                error);
}

}  // namespace ceres_ik
