#include "ceres_ik/io/bvh.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "ceres_ik/io/internal/json_reader.h"
#include "ceres_ik/io/limits_file.h"
#include "sdp/internal/quote.h"

namespace ceres_ik {
namespace {

using sdp::internal::Quote;

constexpr double kDegToRad = M_PI / 180.0;
constexpr double kRadToDeg = 180.0 / M_PI;
// A BVH joint has at most 3 position and 3 rotation channels.
constexpr int kMaxChannels = 6;

struct Token {
  std::string text;
  int line = 0;
};

// Whitespace-separated tokens with their line numbers; braces are tokens of
// their own even when glued to a word.
std::vector<Token> Tokenize(const std::string& text, int* num_lines) {
  std::vector<Token> tokens;
  int line = 1;
  std::string current;
  int current_line = 1;
  auto flush = [&]() {
    if (!current.empty()) tokens.push_back({current, current_line});
    current.clear();
  };
  for (char c : text) {
    if (c == '\n') {
      flush();
      ++line;
    } else if (c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v') {
      flush();
    } else if (c == '{' || c == '}') {
      flush();
      tokens.push_back({std::string(1, c), line});
    } else {
      if (current.empty()) current_line = line;
      current.push_back(c);
    }
  }
  flush();
  *num_lines = line;
  return tokens;
}

bool ParseDouble(const std::string& text, double* value) {
  if (text.empty()) return false;
  const char* begin = text.c_str();
  char* end = nullptr;
  *value = std::strtod(begin, &end);
  return end == begin + text.size() && std::isfinite(*value);
}

bool ParseNonNegativeInt(const std::string& text, long long* value) {
  if (text.empty() || text.size() > 18) return false;
  long long v = 0;
  for (char c : text) {
    if (c < '0' || c > '9') return false;
    v = v * 10 + (c - '0');
  }
  *value = v;
  return true;
}

enum class ChannelKind { kPosition, kRotation };

struct Channel {
  ChannelKind kind = ChannelKind::kRotation;
  int axis = 0;  // 0 = X, 1 = Y, 2 = Z.
  std::string name;
};

bool ParseChannel(const std::string& text, Channel* channel) {
  if (text.size() != 9) return false;
  const char a = text[0];
  if (a == 'X' || a == 'x') {
    channel->axis = 0;
  } else if (a == 'Y' || a == 'y') {
    channel->axis = 1;
  } else if (a == 'Z' || a == 'z') {
    channel->axis = 2;
  } else {
    return false;
  }
  std::string rest = text.substr(1);
  for (char& c : rest) {
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  if (rest == "rotation") {
    channel->kind = ChannelKind::kRotation;
  } else if (rest == "position") {
    channel->kind = ChannelKind::kPosition;
  } else {
    return false;
  }
  channel->name =
      std::string(1, "XYZ"[channel->axis]) +
      (channel->kind == ChannelKind::kRotation ? "rotation" : "position");
  return true;
}

struct BvhNode {
  std::string name;
  int parent = -1;
  bool end_site = false;
  bool has_offset = false;
  bool has_channels = false;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  std::vector<Channel> channels;
  int line = 0;
};

class Parser {
 public:
  Parser(const std::string& text, std::string source)
      : tokens_(Tokenize(text, &num_lines_)), source_(std::move(source)) {}

  bool Parse(const BvhImportOptions& options, Skeleton* skeleton,
             BvhMotion* motion, std::string* error);

 private:
  bool Fail(int line, const std::string& message) {
    if (error_.empty()) {
      error_ = source_ + ":" + std::to_string(line) + ": " + message;
    }
    return false;
  }
  int LastLine() const { return tokens_.empty() ? 1 : tokens_.back().line; }
  bool AtEnd() const { return pos_ >= tokens_.size(); }
  int Line() const { return AtEnd() ? LastLine() : tokens_[pos_].line; }
  bool Expect(const std::string& word) {
    if (AtEnd()) {
      return Fail(LastLine(),
                  "unexpected end of file, expected '" + word + "'");
    }
    if (tokens_[pos_].text != word) {
      return Fail(tokens_[pos_].line, "expected '" + word + "', found " +
                                          Quote(tokens_[pos_].text));
    }
    ++pos_;
    return true;
  }
  bool Number(const std::string& what, double* value) {
    if (AtEnd()) return Fail(LastLine(), "unexpected end of file in " + what);
    if (!ParseDouble(tokens_[pos_].text, value)) {
      return Fail(tokens_[pos_].line, "expected a finite number in " + what +
                                          ", found " +
                                          Quote(tokens_[pos_].text));
    }
    ++pos_;
    return true;
  }
  // The rest of the keyword's line up to a '{': a joint name (may contain
  // spaces).
  bool Name(int keyword_line, std::string* name) {
    name->clear();
    while (!AtEnd() && tokens_[pos_].line == keyword_line &&
           tokens_[pos_].text != "{") {
      if (!name->empty()) name->push_back(' ');
      *name += tokens_[pos_].text;
      ++pos_;
    }
    if (name->empty()) return Fail(keyword_line, "joint without a name");
    return true;
  }
  bool ParseHierarchy();
  bool ParseNodeBody(int node);
  bool ParseMotion(const Skeleton& skeleton, BvhMotion* motion);

  int num_lines_ = 1;  // Before tokens_: Tokenize sets it.
  std::vector<Token> tokens_;
  size_t pos_ = 0;
  std::string source_;
  std::string error_;
  std::vector<BvhNode> nodes_;
  double mm_per_unit_ = 1.0;
};

bool Parser::ParseHierarchy() {
  if (!Expect("HIERARCHY")) return false;
  if (!Expect("ROOT")) return false;
  BvhNode root;
  root.line = tokens_[pos_ - 1].line;
  if (!Name(root.line, &root.name)) return false;
  if (!Expect("{")) return false;
  nodes_.push_back(root);
  // Iterative descent (no recursion: deeply nested input cannot overflow the
  // stack).
  std::vector<int> open = {0};
  while (!open.empty()) {
    if (AtEnd()) {
      return Fail(LastLine(), "unexpected end of file inside " +
                                  Quote(nodes_[open.back()].name) +
                                  " (missing '}')");
    }
    const Token& token = tokens_[pos_++];
    BvhNode& node = nodes_[open.back()];
    if (token.text == "OFFSET") {
      if (node.has_offset) return Fail(token.line, "second OFFSET");
      for (int k = 0; k < 3; ++k) {
        if (!Number("OFFSET", &node.offset[k])) return false;
      }
      nodes_[open.back()].has_offset = true;
    } else if (token.text == "CHANNELS") {
      if (node.end_site) {
        return Fail(token.line, "an End Site has no CHANNELS");
      }
      if (node.has_channels) return Fail(token.line, "second CHANNELS");
      long long n = 0;
      if (AtEnd() || !ParseNonNegativeInt(tokens_[pos_].text, &n) ||
          n > kMaxChannels) {
        return Fail(token.line, "CHANNELS needs a count from 0 to 6");
      }
      ++pos_;
      std::set<std::string> seen;
      for (long long k = 0; k < n; ++k) {
        Channel channel;
        if (AtEnd() || !ParseChannel(tokens_[pos_].text, &channel)) {
          return Fail(Line(),
                      "expected a channel name (Xposition, Yposition, "
                      "Zposition, Xrotation, Yrotation, Zrotation)" +
                          (AtEnd() ? std::string()
                                   : ", found " + Quote(tokens_[pos_].text)));
        }
        if (!seen.insert(channel.name).second) {
          return Fail(Line(), "duplicate channel '" + channel.name + "'");
        }
        if (open.back() != 0 && channel.kind == ChannelKind::kPosition) {
          return Fail(Line(),
                      "joint " + Quote(node.name) + " has position channel '" +
                          channel.name +
                          "': only the ROOT may translate (the skeleton "
                          "model has rotational DOF only below the root)");
        }
        ++pos_;
        node.channels.push_back(channel);
      }
      if (open.back() != 0) {
        int rotations = 0;
        for (const Channel& c : node.channels) {
          rotations += c.kind == ChannelKind::kRotation;
        }
        if (rotations > 3) {
          return Fail(token.line, "more than 3 rotation channels");
        }
      }
      nodes_[open.back()].has_channels = true;
    } else if (token.text == "JOINT" || token.text == "End") {
      if (node.end_site) {
        return Fail(token.line, "an End Site cannot have children");
      }
      BvhNode child;
      child.parent = open.back();
      child.line = token.line;
      if (token.text == "JOINT") {
        if (!Name(token.line, &child.name)) return false;
      } else {
        if (!Expect("Site")) return false;
        child.end_site = true;
      }
      if (!Expect("{")) return false;
      nodes_.push_back(child);
      open.push_back(static_cast<int>(nodes_.size()) - 1);
    } else if (token.text == "}") {
      if (!node.has_offset) {
        return Fail(token.line, (node.end_site ? std::string("End Site")
                                               : "joint " + Quote(node.name)) +
                                    " has no OFFSET");
      }
      open.pop_back();
    } else if (token.text == "ROOT") {
      return Fail(token.line,
                  "a second ROOT (only one skeleton per file is supported)");
    } else {
      return Fail(token.line, "unexpected " + Quote(token.text) +
                                  " (expected OFFSET, CHANNELS, JOINT, "
                                  "End Site or '}')");
    }
  }
  return true;
}

bool Parser::ParseMotion(const Skeleton& skeleton, BvhMotion* motion) {
  BvhMotion result;
  if (AtEnd()) {
    if (motion != nullptr) *motion = std::move(result);
    return true;  // Hierarchy only.
  }
  if (tokens_[pos_].text == "ROOT") {
    return Fail(Line(),
                "a second ROOT (only one skeleton per file is supported)");
  }
  if (!Expect("MOTION")) return false;
  // "Frames:" N, also "Frames" ":" N.
  if (AtEnd())
    return Fail(LastLine(),
                "unexpected end of file, expected "
                "'Frames:'");
  const int frames_line = Line();
  if (tokens_[pos_].text == "Frames:") {
    ++pos_;
  } else if (tokens_[pos_].text == "Frames") {
    ++pos_;
    if (!Expect(":")) return false;
  } else {
    return Fail(frames_line,
                "expected 'Frames:', found " + Quote(tokens_[pos_].text));
  }
  long long num_frames = 0;
  if (AtEnd() || !ParseNonNegativeInt(tokens_[pos_].text, &num_frames)) {
    return Fail(frames_line, "'Frames:' needs a non-negative integer");
  }
  ++pos_;
  if (!Expect("Frame")) return false;
  if (AtEnd()) return Fail(LastLine(), "expected 'Time:'");
  if (tokens_[pos_].text == "Time:") {
    ++pos_;
  } else {
    if (!Expect("Time")) return false;
    if (!Expect(":")) return false;
  }
  if (!Number("Frame Time", &result.frame_time_s)) return false;
  if (result.frame_time_s < 0.0) {
    return Fail(tokens_[pos_ - 1].line, "negative Frame Time");
  }

  // Where each channel's value goes, in file order.
  struct Target {
    int node = 0;
    Channel channel;
    int dof = -1;  // Flat DOF index for a non-root rotation.
  };
  std::vector<Target> targets;
  for (int n = 0; n < static_cast<int>(nodes_.size()); ++n) {
    const BvhNode& node = nodes_[n];
    int k = 0;
    const int joint = skeleton.FindJoint(node.name);
    for (const Channel& channel : node.channels) {
      Target target;
      target.node = n;
      target.channel = channel;
      if (n != 0) target.dof = skeleton.first_dof(joint) + k++;
      targets.push_back(target);
    }
  }
  const size_t values_left = tokens_.size() - pos_;
  if (!targets.empty() && static_cast<unsigned long long>(num_frames) >
                              values_left / targets.size()) {
    return Fail(frames_line, "'Frames: " + std::to_string(num_frames) +
                                 "' but the file has values for only " +
                                 std::to_string(values_left / targets.size()) +
                                 " frames");
  }
  // Without channels a frame is an empty line: bound the count by the lines
  // left, so that 'Frames: 30000000' in a 69-byte file allocates nothing.
  const int frame_time_line = tokens_[pos_ - 1].line;
  const long long lines_left = num_lines_ - frame_time_line;
  if (targets.empty() && num_frames > lines_left) {
    return Fail(frames_line,
                "'Frames: " + std::to_string(num_frames) +
                    "' but the hierarchy has no channels and the file has "
                    "only " +
                    std::to_string(lines_left) +
                    " (empty) frame lines after 'Frame Time'");
  }
  result.poses.reserve(num_frames);
  for (long long f = 0; f < num_frames; ++f) {
    Pose pose = Pose::Zero(skeleton);
    pose.world_t_root = nodes_[0].offset * mm_per_unit_;
    Eigen::Matrix3d world_R_root = Eigen::Matrix3d::Identity();
    for (const Target& target : targets) {
      double value = 0.0;
      if (!Number("frame " + std::to_string(f), &value)) return false;
      const Eigen::Vector3d axis = Eigen::Vector3d::Unit(target.channel.axis);
      if (target.channel.kind == ChannelKind::kPosition) {
        pose.world_t_root[target.channel.axis] += value * mm_per_unit_;
      } else if (target.dof < 0) {
        world_R_root =
            world_R_root * Eigen::AngleAxisd(value * kDegToRad, axis).matrix();
      } else {
        pose.angles[target.dof] = std::remainder(value * kDegToRad, 2.0 * M_PI);
      }
    }
    // A finite but huge OFFSET plus position channel overflows; keep the
    // range observations have (skeleton.h).
    if (!(pose.world_t_root.cwiseAbs().maxCoeff() <= kMaxLengthMm)) {
      return Fail(tokens_[pos_ - 1].line,
                  "frame " + std::to_string(f) +
                      ": the root position (ROOT OFFSET plus position "
                      "channels) is out of range (|coordinate| <= 1e9 mm)");
    }
    pose.world_R_root = Eigen::Quaterniond(world_R_root).normalized();
    result.poses.push_back(std::move(pose));
  }
  if (!AtEnd()) {
    return Fail(Line(),
                "more values than 'Frames: " + std::to_string(num_frames) +
                    "' needs, found " + Quote(tokens_[pos_].text));
  }
  if (motion != nullptr) *motion = std::move(result);
  return true;
}

bool Parser::Parse(const BvhImportOptions& options, Skeleton* skeleton,
                   BvhMotion* motion, std::string* error) {
  if (!(options.mm_per_unit > 0.0) || !std::isfinite(options.mm_per_unit)) {
    *error = source_ + ": BvhImportOptions::mm_per_unit must be > 0";
    return false;
  }
  mm_per_unit_ = options.mm_per_unit;
  if (!ParseHierarchy()) {
    *error = error_;
    return false;
  }
  // Names: JOINT names must be unique; End Sites take "<parent>_end".
  std::set<std::string> names;
  for (const BvhNode& node : nodes_) {
    if (node.end_site) continue;
    if (!names.insert(node.name).second) {
      Fail(node.line, "duplicate joint name " + Quote(node.name));
      *error = error_;
      return false;
    }
  }
  // The next suffix to try per base, so that many End Sites under one joint
  // stay linear.
  std::map<std::string, int> next_suffix;
  for (BvhNode& node : nodes_) {
    if (!node.end_site) continue;
    const std::string base = nodes_[node.parent].name + "_end";
    std::string name = base;
    int& k = next_suffix.emplace(base, 2).first->second;
    while (names.count(name) > 0) name = base + std::to_string(k++);
    node.name = name;
    names.insert(name);
  }
  std::vector<JointSpec> joints;
  joints.reserve(nodes_.size());
  for (int n = 0; n < static_cast<int>(nodes_.size()); ++n) {
    const BvhNode& node = nodes_[n];
    JointSpec joint;
    joint.name = node.name;
    if (n != 0) {
      joint.parent = nodes_[node.parent].name;
      joint.offset = node.offset * mm_per_unit_;
      for (const Channel& channel : node.channels) {
        DofSpec dof;
        dof.name = channel.name;
        dof.axis = Eigen::Vector3d::Unit(channel.axis);
        dof.lower = -M_PI;
        dof.upper = M_PI;
        joint.dofs.push_back(dof);
      }
    }
    joints.push_back(joint);
  }
  const std::string name =
      options.skeleton_name.empty() ? nodes_[0].name : options.skeleton_name;
  Skeleton result;
  std::string create_error;
  if (!Skeleton::Create(name, joints, &result, &create_error)) {
    *error = source_ + ": " + create_error;
    return false;
  }
  if (!ParseMotion(result, motion)) {
    *error = error_;
    return false;
  }
  if (!options.limits_path.empty()) {
    Skeleton limited;
    if (!ApplyLimitsFile(options.limits_path, result, &limited, error)) {
      return false;
    }
    result = std::move(limited);
  }
  *skeleton = std::move(result);
  return true;
}

// ---- Export ---------------------------------------------------------------

std::string FormatNumber(double value) {
  if (value == 0.0) return "0";  // Also turns -0 into 0.
  char buffer[64];
  const std::to_chars_result r =
      std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, r.ptr);
}

enum class ExportMode {
  kRoot,     // 6 channels: position + ZXY.
  kDirect,   // One rotation channel per DOF.
  kEuler,    // ZXY decomposition of the local rotation.
  kFixed,    // CHANNELS 0.
  kEndSite,  // Leaf without DOF.
};

struct ExportPlan {
  ExportMode mode = ExportMode::kFixed;
  std::vector<int> axis;     // kDirect: 0, 1, 2 per DOF.
  std::vector<double> sign;  // kDirect: +1 or -1 per DOF.
};

// Index of the coordinate axis `a` is (+-), or -1.
int CoordinateAxis(const Eigen::Vector3d& a, double* sign) {
  for (int k = 0; k < 3; ++k) {
    if ((a[k] == 1.0 || a[k] == -1.0) && a[(k + 1) % 3] == 0.0 &&
        a[(k + 2) % 3] == 0.0) {
      *sign = a[k];
      return k;
    }
  }
  return -1;
}

ExportPlan PlanJoint(const Skeleton& skeleton, int j) {
  ExportPlan plan;
  if (j == Skeleton::kRoot) {
    plan.mode = ExportMode::kRoot;
    return plan;
  }
  const JointSpec& joint = skeleton.joint(j);
  const bool has_rest =
      skeleton.frame(skeleton.position_frame(j)).has_rest_rotation;
  if (skeleton.IsEndEffector(j) && joint.dofs.empty()) {
    plan.mode = ExportMode::kEndSite;
    return plan;
  }
  if (!has_rest) {
    plan.mode = joint.dofs.empty() ? ExportMode::kFixed : ExportMode::kDirect;
    for (const DofSpec& dof : joint.dofs) {
      double sign = 1.0;
      const int axis = CoordinateAxis(dof.axis, &sign);
      if (axis < 0) {
        plan.mode = ExportMode::kEuler;
        break;
      }
      plan.axis.push_back(axis);
      plan.sign.push_back(sign);
    }
    if (plan.mode != ExportMode::kEuler) return plan;
  }
  plan.mode = ExportMode::kEuler;
  plan.axis.clear();
  plan.sign.clear();
  return plan;
}

// `angle` + 2 pi k nearest `reference` (rad): the same rotation angle, no
// jump of a turn between frames.
double UnwrapNear(double angle, double reference) {
  const double two_pi = 2.0 * M_PI;
  return angle + two_pi * std::round((reference - angle) / two_pi);
}

// Z, X, Y angles (rad) with R = Rz(z) Rx(x) Ry(y). Every rotation has two
// such triples, (z, x, y) with x in [-pi/2, pi/2] and (z + pi, pi - x,
// y + pi), each up to 2 pi per angle (at x = +-pi/2 a whole family: only
// z -+ y is fixed). Without `previous`: the first, angles in (-pi, pi].
// With the previous frame's triple: of the two, each angle moved by 2 pi
// nearest it, the one nearer it (sum of squared steps), and at the
// singularity z kept from it. So channels move as the rotation does: a
// decomposition per frame flipped the root's (179.9, -176.9, 170.1) to
// (0.7, -3.2, -9.7) deg for a rotation of 0.88 deg (CMU 02_01).
Eigen::Vector3d EulerZxy(const Eigen::Matrix3d& r,
                         const Eigen::Vector3d* previous) {
  const double cos_x = std::hypot(r(2, 0), r(2, 2));
  const double x = std::atan2(r(2, 1), cos_x);
  // Exactly singular only: near it the formula is still exact, a kept z
  // would not be.
  constexpr double kSingularCos = 1e-14;
  double z = 0.0;
  if (cos_x > kSingularCos) {
    z = std::atan2(-r(0, 1), r(1, 1));
  } else if (previous != nullptr) {
    z = (*previous)[0];
  }
  // y from what is left, Ry(y) = (Rz(z) Rx(x))^T R, as Eigen's eulerAngles
  // does: exact also where z above is ill-conditioned.
  const Eigen::Matrix3d rest = (Eigen::AngleAxisd(z, Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(x, Eigen::Vector3d::UnitX()))
                                   .toRotationMatrix()
                                   .transpose() *
                               r;
  const double y = std::atan2(rest(0, 2), rest(0, 0));
  const Eigen::Vector3d first(z, x, y);
  if (previous == nullptr) return first;
  const Eigen::Vector3d second(z + M_PI, M_PI - x, y + M_PI);
  Eigen::Vector3d best = first;
  double best_step = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& candidate : {first, second}) {
    Eigen::Vector3d unwrapped;
    for (int k = 0; k < 3; ++k) {
      unwrapped[k] = UnwrapNear(candidate[k], (*previous)[k]);
    }
    const double step = (unwrapped - *previous).squaredNorm();
    if (step < best_step) {
      best_step = step;
      best = unwrapped;
    }
  }
  return best;
}

void WriteIndent(int depth, std::ostringstream* out) {
  for (int k = 0; k < depth; ++k) *out << "  ";
}

void WriteOffset(const Eigen::Vector3d& offset_mm, double mm_per_unit,
                 int depth, std::ostringstream* out) {
  WriteIndent(depth, out);
  *out << "OFFSET " << FormatNumber(offset_mm.x() / mm_per_unit) << " "
       << FormatNumber(offset_mm.y() / mm_per_unit) << " "
       << FormatNumber(offset_mm.z() / mm_per_unit) << "\n";
}

void WriteJoint(const Skeleton& skeleton, const std::vector<ExportPlan>& plans,
                int j, int depth, double mm_per_unit, std::ostringstream* out) {
  const ExportPlan& plan = plans[j];
  const JointSpec& joint = skeleton.joint(j);
  if (plan.mode == ExportMode::kEndSite) {
    WriteIndent(depth, out);
    *out << "End Site\n";
    WriteIndent(depth, out);
    *out << "{\n";
    WriteOffset(joint.offset, mm_per_unit, depth + 1, out);
    WriteIndent(depth, out);
    *out << "}\n";
    return;
  }
  WriteIndent(depth, out);
  *out << (j == Skeleton::kRoot ? "ROOT " : "JOINT ") << joint.name << "\n";
  WriteIndent(depth, out);
  *out << "{\n";
  WriteOffset(j == Skeleton::kRoot ? Eigen::Vector3d::Zero() : joint.offset,
              mm_per_unit, depth + 1, out);
  WriteIndent(depth + 1, out);
  switch (plan.mode) {
    case ExportMode::kRoot:
      *out << "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation "
              "Yrotation\n";
      break;
    case ExportMode::kDirect:
      *out << "CHANNELS " << plan.axis.size();
      for (int axis : plan.axis)
        *out << " "
             << "XYZ"[axis] << "rotation";
      *out << "\n";
      break;
    case ExportMode::kEuler:
      *out << "CHANNELS 3 Zrotation Xrotation Yrotation\n";
      break;
    default:
      *out << "CHANNELS 0\n";
      break;
  }
  const std::vector<int>& children = skeleton.children(j);
  for (int c : children) {
    WriteJoint(skeleton, plans, c, depth + 1, mm_per_unit, out);
  }
  if (children.empty()) {
    // A leaf with DOF: BVH tools expect a JOINT to end in something.
    WriteIndent(depth + 1, out);
    *out << "End Site\n";
    WriteIndent(depth + 1, out);
    *out << "{\n";
    WriteOffset(Eigen::Vector3d::Zero(), mm_per_unit, depth + 2, out);
    WriteIndent(depth + 1, out);
    *out << "}\n";
  }
  WriteIndent(depth, out);
  *out << "}\n";
}

// The joints in the order WriteJoint visits them (depth first, children in
// order): the order of the values in a frame line.
void VisitOrder(const Skeleton& skeleton, int j, std::vector<int>* order) {
  order->push_back(j);
  for (int c : skeleton.children(j)) VisitOrder(skeleton, c, order);
}

}  // namespace

bool ParseBvh(const std::string& text, const std::string& source,
              const BvhImportOptions& options, Skeleton* skeleton,
              BvhMotion* motion, std::string* error) {
  Parser parser(text, source);
  return parser.Parse(options, skeleton, motion, error);
}

bool LoadBvh(const std::string& path, const BvhImportOptions& options,
             Skeleton* skeleton, BvhMotion* motion, std::string* error) {
  std::string text;
  if (!io_internal::ReadFile(path, &text, error)) return false;
  return ParseBvh(text, path, options, skeleton, motion, error);
}

bool FormatBvh(const Skeleton& skeleton, const std::vector<Pose>& poses,
               double frame_time_s, const BvhExportOptions& options,
               std::string* text, std::string* error) {
  if (!(frame_time_s > 0.0) || !std::isfinite(frame_time_s)) {
    *error = "BVH export: frame time must be > 0 seconds";
    return false;
  }
  if (!(options.mm_per_unit > 0.0) || !std::isfinite(options.mm_per_unit)) {
    *error = "BVH export: BvhExportOptions::mm_per_unit must be > 0";
    return false;
  }
  if (skeleton.num_joints() == 0) {
    *error = "BVH export: empty skeleton";
    return false;
  }
  for (size_t f = 0; f < poses.size(); ++f) {
    if (!poses[f].IsValidFor(skeleton)) {
      *error = "BVH export: pose of frame " + std::to_string(f) +
               " is not valid for skeleton " + Quote(skeleton.name()) +
               " (angle count or non-finite value)";
      return false;
    }
  }
  for (int j = 0; j < skeleton.num_joints(); ++j) {
    const std::string& name = skeleton.joint(j).name;
    if (name.find_first_of("{}\n\r") != std::string::npos) {
      *error = "BVH export: joint name " + Quote(name) +
               " contains a brace or a line break";
      return false;
    }
  }
  std::vector<ExportPlan> plans(skeleton.num_joints());
  for (int j = 0; j < skeleton.num_joints(); ++j) {
    plans[j] = PlanJoint(skeleton, j);
  }
  std::ostringstream out;
  out << "HIERARCHY\n";
  WriteJoint(skeleton, plans, Skeleton::kRoot, 0, options.mm_per_unit, &out);
  out << "MOTION\n";
  out << "Frames: " << poses.size() << "\n";
  out << "Frame Time: " << FormatNumber(frame_time_s) << "\n";
  std::vector<int> order;
  VisitOrder(skeleton, Skeleton::kRoot, &order);
  // Per joint, the rotation channels written for the previous frame (rad,
  // unwrapped): each frame's values are chosen nearest them.
  std::vector<Eigen::Vector3d> previous(skeleton.num_joints(),
                                        Eigen::Vector3d::Zero());
  for (size_t f = 0; f < poses.size(); ++f) {
    const Pose& pose = poses[f];
    const bool have_previous = f > 0;
    bool first = true;
    auto put = [&](double value) {
      if (!first) out << " ";
      out << FormatNumber(value);
      first = false;
    };
    for (int j : order) {
      const ExportPlan& plan = plans[j];
      const int first_dof = skeleton.first_dof(j);
      switch (plan.mode) {
        case ExportMode::kRoot: {
          for (int k = 0; k < 3; ++k) {
            put(pose.world_t_root[k] / options.mm_per_unit);
          }
          previous[j] =
              EulerZxy(pose.world_R_root.normalized().toRotationMatrix(),
                       have_previous ? &previous[j] : nullptr);
          for (int k = 0; k < 3; ++k) put(previous[j][k] * kRadToDeg);
          break;
        }
        case ExportMode::kDirect:
          for (size_t k = 0; k < plan.axis.size(); ++k) {
            // A full-turn DOF wraps at its interval's ends; the channel
            // does not have to.
            double value = plan.sign[k] * pose.angles[first_dof + k];
            if (have_previous) value = UnwrapNear(value, previous[j][k]);
            previous[j][k] = value;
            put(value * kRadToDeg);
          }
          break;
        case ExportMode::kEuler: {
          Eigen::Matrix3d local =
              skeleton.joint(j).rest_rotation.toRotationMatrix();
          const JointSpec& joint = skeleton.joint(j);
          for (size_t k = 0; k < joint.dofs.size(); ++k) {
            local = local * Eigen::AngleAxisd(pose.angles[first_dof + k],
                                              joint.dofs[k].axis)
                                .matrix();
          }
          previous[j] = EulerZxy(local, have_previous ? &previous[j] : nullptr);
          for (int k = 0; k < 3; ++k) put(previous[j][k] * kRadToDeg);
          break;
        }
        default:
          break;
      }
    }
    out << "\n";
  }
  *text = out.str();
  return true;
}

bool WriteBvh(const Skeleton& skeleton, const std::vector<Pose>& poses,
              double frame_time_s, const BvhExportOptions& options,
              const std::string& path, std::string* error) {
  std::string text;
  if (!FormatBvh(skeleton, poses, frame_time_s, options, &text, error)) {
    return false;
  }
  return io_internal::WriteFile(path, text, error);
}

bool WriteBvh(const Skeleton& skeleton, const std::vector<Pose>& poses,
              double frame_time_s, const std::string& path,
              std::string* error) {
  return WriteBvh(skeleton, poses, frame_time_s, BvhExportOptions(), path,
                  error);
}

}  // namespace ceres_ik
