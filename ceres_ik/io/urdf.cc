#include "ceres_ik/io/urdf.h"

#include "ceres_ik/io/internal/json_reader.h"

#ifdef CERES_IK_HAVE_URDFDOM

#include <cmath>
#include <cstring>
#include <exception>
#include <map>
#include <mutex>
#include <set>

#include "Eigen/Geometry"
#include "ceres_ik/internal/safe_normalize.h"
#include "console_bridge/console.h"
#include "sdp/internal/quote.h"
#include "tinyxml.h"
#include "urdf_parser/urdf_parser.h"

namespace ceres_ik {
namespace {

constexpr double kMmPerM = 1000.0;
constexpr double kTwoPi = 2.0 * M_PI;
// Ranges up to 360 degrees plus the round-off of a value written in radians.
constexpr double kFullCircleSlack = 1e-9;

using sdp::internal::Quote;

// Deepest element nesting accepted. TinyXML (ours and urdfdom's) parses
// recursively: 40,000 levels overflow the stack and 20,000 take 12 s. A
// URDF nests 5 deep (robot, link, visual, geometry, mesh).
constexpr int kMaxXmlDepth = 256;

// Finds the first element nested deeper than kMaxXmlDepth without building a
// tree (one linear scan of tags, comments, CDATA, declarations and
// processing instructions; quoted attribute values may hold '>'). Returns
// its line, or 0 if there is none.
int FindTooDeepElement(const std::string& xml) {
  int depth = 0;
  int line = 1;
  const size_t n = xml.size();
  // Advances i past `end`, counting lines; false if `end` never comes.
  auto skip_past = [&](size_t* i, const char* end) {
    const size_t at = xml.find(end, *i);
    const size_t stop = at == std::string::npos ? n : at + std::strlen(end);
    for (size_t k = *i; k < stop; ++k) line += xml[k] == '\n';
    *i = stop;
  };
  size_t i = 0;
  while (i < n) {
    const char c = xml[i];
    if (c != '<') {
      line += c == '\n';
      ++i;
      continue;
    }
    if (xml.compare(i, 4, "<!--") == 0) {
      skip_past(&i, "-->");
    } else if (xml.compare(i, 9, "<![CDATA[") == 0) {
      skip_past(&i, "]]>");
    } else if (xml.compare(i, 2, "<?") == 0) {
      skip_past(&i, "?>");
    } else if (xml.compare(i, 2, "<!") == 0) {
      skip_past(&i, ">");
    } else if (xml.compare(i, 2, "</") == 0) {
      skip_past(&i, ">");
      if (depth > 0) --depth;
    } else {
      // A start tag: up to the '>' outside quotes.
      const int tag_line = line;
      char quote = 0;
      char previous = 0;
      ++i;
      while (i < n && (quote != 0 || xml[i] != '>')) {
        if (quote == 0 && (xml[i] == '"' || xml[i] == '\'')) {
          quote = xml[i];
        } else if (quote != 0 && xml[i] == quote) {
          quote = 0;
        }
        line += xml[i] == '\n';
        if (xml[i] != ' ' && xml[i] != '\t' && xml[i] != '\r' &&
            xml[i] != '\n') {
          previous = xml[i];
        }
        ++i;
      }
      if (i < n) ++i;  // The '>'.
      if (previous != '/' && ++depth > kMaxXmlDepth) return tag_line;
    }
  }
  return 0;
}

// The line of the first byte sequence that is not UTF-8, or 0. TinyXML
// (2.6.2, ours and urdfdom's) steps over a truncated multi-byte sequence at
// the end of the text and reads past it (heap-buffer-overflow, found by
// fuzz_urdf).
int FindInvalidUtf8(const std::string& xml) {
  int line = 1;
  const size_t n = xml.size();
  for (size_t i = 0; i < n;) {
    const unsigned char c = static_cast<unsigned char>(xml[i]);
    if (c == '\n') ++line;
    int follow = 0;
    if (c < 0x80) {
      follow = 0;
    } else if (c >= 0xc2 && c <= 0xdf) {
      follow = 1;
    } else if (c >= 0xe0 && c <= 0xef) {
      follow = 2;
    } else if (c >= 0xf0 && c <= 0xf4) {
      follow = 3;
    } else {
      return line;  // A continuation byte without a lead, or 0xc0, 0xc1, 0xf5+.
    }
    if (follow > 0 && i + follow >= n) return line;
    for (int k = 1; k <= follow; ++k) {
      const unsigned char d = static_cast<unsigned char>(xml[i + k]);
      if (d < 0x80 || d > 0xbf) return line;
    }
    i += 1 + follow;
  }
  return 0;
}

// Collects urdfdom's messages while it parses, instead of printing them.
class CollectingHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level,
           const char* /*filename*/, int /*line*/) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) {
      if (!messages_.empty()) messages_ += "; ";
      messages_ += text;
    }
  }
  const std::string& messages() const { return messages_; }

 private:
  std::string messages_;
};

std::mutex& ParseMutex() {
  static std::mutex mutex;
  return mutex;
}

// Lines of the <joint> and <link> elements under <robot>, by name.
struct ElementLines {
  std::map<std::string, int> joints;
  std::map<std::string, int> links;
};

std::string Where(const std::string& source, int line) {
  return line > 0 ? source + ":" + std::to_string(line) : source;
}

const char* TypeName(int type) {
  switch (type) {
    case urdf::Joint::REVOLUTE:
      return "revolute";
    case urdf::Joint::CONTINUOUS:
      return "continuous";
    case urdf::Joint::PRISMATIC:
      return "prismatic";
    case urdf::Joint::FLOATING:
      return "floating";
    case urdf::Joint::PLANAR:
      return "planar";
    case urdf::Joint::FIXED:
      return "fixed";
    default:
      return "unknown";
  }
}

}  // namespace

bool HaveUrdfSupport() { return true; }

bool ParseUrdf(const std::string& xml, const std::string& source,
               const UrdfImportOptions& options, Skeleton* skeleton,
               std::vector<std::string>* warnings, std::string* error) {
  // 1. XML syntax, with a position, and the lines of the elements.
  ElementLines lines;
  if (const int bad = FindInvalidUtf8(xml); bad > 0) {
    *error = source + ":" + std::to_string(bad) +
             ": XML error: the text is not UTF-8 (a byte sequence that is "
             "not a character)";
    return false;
  }
  if (const int deep = FindTooDeepElement(xml); deep > 0) {
    *error = source + ":" + std::to_string(deep) +
             ": XML error: elements nested deeper than " +
             std::to_string(kMaxXmlDepth) + " levels";
    return false;
  }
  {
    TiXmlDocument document;
    document.Parse(xml.c_str());
    if (document.Error()) {
      *error = source + ":" + std::to_string(document.ErrorRow()) + ":" +
               std::to_string(document.ErrorCol()) +
               ": XML error: " + document.ErrorDesc();
      return false;
    }
    // Per child link: the joint that has it as child.
    struct JointLink {
      std::string joint;
      std::string parent;
      int line = 0;
    };
    std::map<std::string, JointLink> parent_joint;
    const TiXmlElement* robot = document.FirstChildElement("robot");
    if (robot == nullptr) {
      *error = source + ": no <robot> element";
      return false;
    }
    for (const TiXmlElement* e = robot->FirstChildElement(); e != nullptr;
         e = e->NextSiblingElement()) {
      const char* name = e->Attribute("name");
      if (name == nullptr) continue;
      if (e->ValueStr() == "joint") lines.joints[name] = e->Row();
      if (e->ValueStr() == "link") lines.links[name] = e->Row();
      // urdfdom takes such a joint into a cycle (and leaks it); its message
      // does not name the joint. Longer cycles and second parents are
      // checked below.
      if (e->ValueStr() == "joint") {
        const TiXmlElement* parent = e->FirstChildElement("parent");
        const TiXmlElement* child = e->FirstChildElement("child");
        const char* parent_link =
            parent == nullptr ? nullptr : parent->Attribute("link");
        const char* child_link =
            child == nullptr ? nullptr : child->Attribute("link");
        if (parent_link != nullptr && child_link != nullptr &&
            std::string(parent_link) == child_link) {
          *error = source + ":" + std::to_string(e->Row()) + ": joint " +
                   Quote(name) + ": parent and child are the same link " +
                   Quote(parent_link);
          return false;
        }
        if (parent_link != nullptr && child_link != nullptr) {
          const auto [it, inserted] = parent_joint.emplace(
              child_link, JointLink{name, parent_link, e->Row()});
          if (!inserted) {
            *error = source + ":" + std::to_string(e->Row()) + ": joint " +
                     Quote(name) + ": link " + Quote(child_link) +
                     " is already the child of joint " +
                     Quote(it->second.joint) + " (line " +
                     std::to_string(it->second.line) + ")";
            return false;
          }
        }
      }
    }
    // A cycle of joints (l1 -> l2 -> l1) leaks inside urdfdom too: walk up
    // from every link, each link once (O(joints)).
    std::map<std::string, int> state;  // 1: on the current walk, 2: done.
    for (const auto& start : parent_joint) {
      std::vector<std::string> walk;
      std::string link = start.first;
      while (state[link] == 0) {
        state[link] = 1;
        walk.push_back(link);
        const auto up = parent_joint.find(link);
        if (up == parent_joint.end()) break;
        link = up->second.parent;
        if (state[link] == 1) {
          const JointLink& j = parent_joint.at(link);
          *error = source + ":" + std::to_string(j.line) + ": joint " +
                   Quote(j.joint) + ": the joints form a cycle through link " +
                   Quote(link);
          return false;
        }
      }
      for (const std::string& l : walk) state[l] = 2;
    }
  }

  // 2. The model, through urdfdom, its messages captured.
  urdf::ModelInterfaceSharedPtr model;
  std::string messages;
  {
    std::lock_guard<std::mutex> lock(ParseMutex());
    CollectingHandler handler;
    console_bridge::useOutputHandler(&handler);
    try {
      model = urdf::parseURDF(xml);
    } catch (const std::exception& e) {
      model.reset();
      handler.log(e.what(), console_bridge::CONSOLE_BRIDGE_LOG_ERROR, "", 0);
    } catch (...) {
      model.reset();
      handler.log("unknown exception", console_bridge::CONSOLE_BRIDGE_LOG_ERROR,
                  "", 0);
    }
    console_bridge::restorePreviousOutputHandler();
    messages = handler.messages();
  }
  if (model == nullptr || model->getRoot() == nullptr) {
    // Point at the element urdfdom names, if it names one as "[name]".
    int line = 0;
    for (const auto* table : {&lines.joints, &lines.links}) {
      for (const auto& [name, row] : *table) {
        if (line == 0 && messages.find("[" + name + "]") != std::string::npos) {
          line = row;
        }
      }
    }
    *error = Where(source, line) + ": urdfdom could not build the model" +
             (messages.empty() ? std::string() : ": " + messages);
    return false;
  }

  // 3. Links to joints, depth first from the root link.
  std::vector<std::string> notes;
  std::vector<JointSpec> joints;
  JointSpec root;
  root.name = model->getRoot()->name;
  joints.push_back(root);
  std::vector<urdf::LinkConstSharedPtr> stack = {model->getRoot()};
  std::set<std::string> visited = {root.name};
  while (!stack.empty()) {
    const urdf::LinkConstSharedPtr link = stack.back();
    stack.pop_back();
    for (auto it = link->child_joints.rbegin(); it != link->child_joints.rend();
         ++it) {
      const urdf::JointSharedPtr& j = *it;
      if (j == nullptr) continue;
      const auto line_it = lines.joints.find(j->name);
      const std::string where =
          Where(source, line_it == lines.joints.end() ? 0 : line_it->second);
      const urdf::LinkConstSharedPtr child = model->getLink(j->child_link_name);
      if (child == nullptr || !visited.insert(child->name).second) {
        *error = where + ": joint " + Quote(j->name) + ": bad child link " +
                 Quote(j->child_link_name) + "";
        return false;
      }
      const urdf::Pose& origin = j->parent_to_joint_origin_transform;
      JointSpec spec;
      spec.name = child->name;
      spec.parent = link->name;
      spec.offset = Eigen::Vector3d(origin.position.x, origin.position.y,
                                    origin.position.z) *
                    kMmPerM;
      spec.rest_rotation =
          Eigen::Quaterniond(origin.rotation.w, origin.rotation.x,
                             origin.rotation.y, origin.rotation.z);
      const Eigen::Vector3d axis(j->axis.x, j->axis.y, j->axis.z);
      if (!spec.offset.allFinite() ||
          !spec.rest_rotation.coeffs().allFinite() || !axis.allFinite()) {
        *error =
            where + ": joint " + Quote(j->name) + ": non-finite origin or axis";
        return false;
      }
      if (!internal::SafeNormalize(&spec.rest_rotation.coeffs())) {
        *error = where + ": joint " + Quote(j->name) + ": zero origin rotation";
        return false;
      }
      const bool is_mimic = j->mimic != nullptr;
      const int type = j->type;
      const bool rotational =
          type == urdf::Joint::REVOLUTE || type == urdf::Joint::CONTINUOUS;
      Eigen::Vector3d unit_axis = axis;
      if (rotational || type == urdf::Joint::PRISMATIC) {
        if (!internal::SafeNormalize(&unit_axis)) {
          *error = where + ": joint " + Quote(j->name) + ": zero axis";
          return false;
        }
      }
      if (is_mimic || !(rotational || type == urdf::Joint::FIXED)) {
        const std::string what = std::string(is_mimic ? "mimic " : "") +
                                 TypeName(type) + " joint " + Quote(j->name) +
                                 "";
        if (!options.skip_unsupported_joints) {
          *error = where + ": " + what +
                   " is not supported: the skeleton model has rotational, "
                   "independent DOF only below the root (set "
                   "UrdfImportOptions::skip_unsupported_joints to import it "
                   "as fixed)";
          return false;
        }
        // Fixed at the joint value it has when everything else is 0.
        const double value = is_mimic ? j->mimic->offset : 0.0;
        if (!std::isfinite(value)) {
          *error = where + ": " + what + ": non-finite mimic offset";
          return false;
        }
        if (rotational && value != 0.0) {
          spec.rest_rotation =
              spec.rest_rotation *
              Eigen::Quaterniond(Eigen::AngleAxisd(value, unit_axis));
        } else if (type == urdf::Joint::PRISMATIC && value != 0.0) {
          spec.offset += spec.rest_rotation * (unit_axis * value * kMmPerM);
        }
        notes.push_back(where + ": " + what + " imported as fixed at " +
                        std::to_string(value));
      } else if (rotational) {
        DofSpec dof;
        dof.name = j->name;
        dof.axis = axis;
        dof.lower = -M_PI;
        dof.upper = M_PI;
        if (type == urdf::Joint::REVOLUTE) {
          if (j->limits == nullptr) {
            *error = where + ": revolute joint " + Quote(j->name) +
                     " has no <limit>";
            return false;
          }
          const double lower = j->limits->lower;
          const double upper = j->limits->upper;
          if (!std::isfinite(lower) || !std::isfinite(upper) || lower > upper) {
            *error = where + ": revolute joint " + Quote(j->name) +
                     ": limits must be finite with lower <= upper";
            return false;
          }
          if (upper - lower > kTwoPi + kFullCircleSlack) {
            notes.push_back(where + ": revolute joint " + Quote(j->name) +
                            ": range wider than 360 degrees, imported as "
                            "[-pi, pi]");
          } else {
            dof.lower = lower;
            dof.upper = upper;
          }
        }
        spec.dofs.push_back(dof);
      }
      joints.push_back(spec);
      stack.push_back(child);
    }
  }
  Skeleton result;
  std::string create_error;
  const std::string name =
      model->getName().empty() ? std::string("urdf") : model->getName();
  if (!Skeleton::Create(name, joints, &result, &create_error)) {
    *error = source + ": " + create_error;
    return false;
  }
  *skeleton = std::move(result);
  if (warnings != nullptr) *warnings = std::move(notes);
  return true;
}

}  // namespace ceres_ik

#else  // CERES_IK_HAVE_URDFDOM

namespace ceres_ik {

bool HaveUrdfSupport() { return false; }

bool ParseUrdf(const std::string& /*xml*/, const std::string& source,
               const UrdfImportOptions& /*options*/, Skeleton* /*skeleton*/,
               std::vector<std::string>* /*warnings*/, std::string* error) {
  *error = source +
           ": URDF import is not available: ceres_ik was built without "
           "urdfdom (install liburdfdom-dev and reconfigure)";
  return false;
}

}  // namespace ceres_ik

#endif  // CERES_IK_HAVE_URDFDOM

namespace ceres_ik {

bool LoadUrdf(const std::string& path, const UrdfImportOptions& options,
              Skeleton* skeleton, std::vector<std::string>* warnings,
              std::string* error) {
  std::string text;
  if (!io_internal::ReadFile(path, &text, error)) return false;
  return ParseUrdf(text, path, options, skeleton, warnings, error);
}

}  // namespace ceres_ik
