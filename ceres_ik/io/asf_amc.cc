#include "ceres_ik/io/asf_amc.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <set>

#include "Eigen/Geometry"
#include "ceres_ik/io/internal/json_reader.h"
#include "sdp/internal/quote.h"

namespace ceres_ik {
namespace {

using sdp::internal::Quote;

constexpr double kTwoPi = 2.0 * M_PI;
constexpr double kMmPerInch = 25.4;
// Interval widths up to 360 degrees plus the round-off of a conversion.
constexpr double kFullCircleSlack = 1e-9;

struct Line {
  int number = 0;
  std::vector<std::string> tokens;
};

// Reads the non-empty lines of `text` one at a time (tokens as
// SplitLines), so that a reader that needs no look-back holds one line.
class LineReader {
 public:
  explicit LineReader(const std::string& text) : text_(text) {}
  // The next line with a token; false at the end.
  bool Next(Line* line) {
    line->tokens.clear();
    std::string token;
    bool comment = false;
    while (pos_ < text_.size()) {
      const char c = text_[pos_++];
      if (c == '\n') {
        if (!token.empty()) line->tokens.push_back(token);
        token.clear();
        const int number = number_++;
        if (!line->tokens.empty()) {
          line->number = number;
          return true;
        }
        comment = false;
        continue;
      }
      if (comment) continue;
      if (c == '#') {
        if (!token.empty()) line->tokens.push_back(token);
        token.clear();
        comment = true;
      } else if (c == ' ' || c == '\t' || c == '\r' || c == ',' || c == '(' ||
                 c == ')' || c == '\f' || c == '\v') {
        if (!token.empty()) line->tokens.push_back(token);
        token.clear();
      } else {
        token.push_back(c);
      }
    }
    if (!token.empty()) line->tokens.push_back(token);
    line->number = number_;
    return !line->tokens.empty();
  }

 private:
  const std::string& text_;
  size_t pos_ = 0;
  int number_ = 1;
};

// Non-empty lines split into tokens; '#' starts a comment, commas and
// parentheses are whitespace (ASF spec).
std::vector<Line> SplitLines(const std::string& text) {
  std::vector<Line> lines;
  Line line;
  line.number = 1;
  std::string token;
  bool comment = false;
  auto flush_token = [&]() {
    if (!token.empty()) line.tokens.push_back(token);
    token.clear();
  };
  for (char c : text) {
    if (c == '\n') {
      flush_token();
      if (!line.tokens.empty()) lines.push_back(line);
      line.tokens.clear();
      ++line.number;
      comment = false;
      continue;
    }
    if (comment) continue;
    if (c == '#') {
      flush_token();
      comment = true;
    } else if (c == ' ' || c == '\t' || c == '\r' || c == ',' || c == '(' ||
               c == ')' || c == '\f' || c == '\v') {
      flush_token();
    } else {
      token.push_back(c);
    }
  }
  flush_token();
  if (!line.tokens.empty()) lines.push_back(line);
  return lines;
}

// Shortest round-trip-ish text of a number, e.g. 1e-320 (std::to_string
// prints 0.000000).
std::string FormatG(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.6g", value);
  return buffer;
}

std::string Lower(std::string s) {
  for (char& c : s) {
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  return s;
}

bool ParseDouble(const std::string& text, double* value) {
  if (text.empty()) return false;
  const char* begin = text.c_str();
  char* end = nullptr;
  *value = std::strtod(begin, &end);
  return end == begin + text.size() && std::isfinite(*value);
}

// A limit: a finite number or +-inf.
bool ParseLimit(const std::string& text, double* value) {
  const std::string t = Lower(text);
  if (t == "inf" || t == "+inf") {
    *value = HUGE_VAL;
    return true;
  }
  if (t == "-inf") {
    *value = -HUGE_VAL;
    return true;
  }
  return ParseDouble(text, value);
}

bool IsLimitToken(const std::string& text) {
  double v = 0.0;
  return ParseLimit(text, &v);
}

bool ParseChannel(const std::string& text, AcclaimChannel* channel) {
  const std::string t = Lower(text);
  if (t == "tx") {
    *channel = AcclaimChannel::kTx;
  } else if (t == "ty") {
    *channel = AcclaimChannel::kTy;
  } else if (t == "tz") {
    *channel = AcclaimChannel::kTz;
  } else if (t == "rx") {
    *channel = AcclaimChannel::kRx;
  } else if (t == "ry") {
    *channel = AcclaimChannel::kRy;
  } else if (t == "rz") {
    *channel = AcclaimChannel::kRz;
  } else if (t == "l") {
    *channel = AcclaimChannel::kLength;
  } else {
    return false;
  }
  return true;
}

bool IsRotation(AcclaimChannel c) {
  return c == AcclaimChannel::kRx || c == AcclaimChannel::kRy ||
         c == AcclaimChannel::kRz;
}

int ChannelAxis(AcclaimChannel c) {
  switch (c) {
    case AcclaimChannel::kTx:
    case AcclaimChannel::kRx:
      return 0;
    case AcclaimChannel::kTy:
    case AcclaimChannel::kRy:
      return 1;
    case AcclaimChannel::kTz:
    case AcclaimChannel::kRz:
      return 2;
    default:
      return -1;
  }
}

// "XYZ" (any case, any permutation) -> itself in upper case.
bool ParseOrder(const std::string& text, std::string* order) {
  std::string t = text;
  for (char& c : t) {
    c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  }
  if (t.size() != 3) return false;
  std::string sorted = t;
  std::sort(sorted.begin(), sorted.end());
  if (sorted != "XYZ") return false;
  *order = t;
  return true;
}

class AsfParser {
 public:
  AsfParser(const std::string& text, std::string source)
      : lines_(SplitLines(text)), source_(std::move(source)) {}
  bool Parse(const AsfImportOptions& options, AsfSkeleton* asf,
             std::string* error);

 private:
  bool Fail(int line, const std::string& message) {
    if (error_.empty()) {
      error_ = source_ + ":" + std::to_string(line) + ": " + message;
    }
    return false;
  }
  bool AtSection() const {
    return i_ < lines_.size() && lines_[i_].tokens[0][0] == ':';
  }
  bool Numbers(const Line& line, size_t first, int n, double* values,
               const std::string& what) {
    if (line.tokens.size() < first + n) {
      return Fail(line.number, "" + Quote(what) + " needs " +
                                   std::to_string(n) + " numbers");
    }
    for (int k = 0; k < n; ++k) {
      if (!ParseDouble(line.tokens[first + k], &values[k])) {
        return Fail(line.number, "" + Quote(what) +
                                     ": expected a finite number, "
                                     "found " +
                                     Quote(line.tokens[first + k]));
      }
    }
    return true;
  }
  bool ParseUnits();
  bool ParseRoot();
  bool ParseBone();
  bool ParseHierarchy();
  bool Build(const AsfImportOptions& options, AsfSkeleton* asf);

  struct RawBone {
    AsfBone bone;
    bool has_direction = false, has_length = false;
    std::vector<double> limits;  // Pairs, raw units.
    int limits_line = 0;
  };

  std::vector<Line> lines_;
  size_t i_ = 0;
  std::string source_;
  std::string error_;
  double length_multiplier_ = 1.0;
  int length_line_ = 0;      // Line of ':units length', 0 if none.
  std::string length_text_;  // Its value as written.
  int position_line_ = 0;    // Line of the root 'position', 0 if none.
  double rad_per_unit_ = M_PI / 180.0;
  std::vector<AcclaimChannel> root_order_;
  std::string root_axis_order_ = "XYZ";
  Eigen::Vector3d root_position_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d root_orientation_ = Eigen::Vector3d::Zero();
  bool has_order_ = false;
  std::vector<RawBone> bones_;
  std::map<std::string, int> bone_index_;
  // Hierarchy: parent name -> children (bone indices), in file order.
  std::map<std::string, std::vector<int>> children_;
  std::vector<int> parent_line_;  // Per bone: line where it became a child.
  bool has_hierarchy_ = false;
  bool has_bonedata_ = false;
};

bool AsfParser::ParseUnits() {
  while (i_ < lines_.size() && !AtSection()) {
    const Line& line = lines_[i_++];
    const std::string key = Lower(line.tokens[0]);
    if (line.tokens.size() < 2) {
      return Fail(line.number,
                  "':units' entry " + Quote(key) + " has no value");
    }
    if (key == "length") {
      double v = 0.0;
      if (!Numbers(line, 1, 1, &v, "length")) return false;
      if (!(v > 0.0)) return Fail(line.number, "':units length' must be > 0");
      length_multiplier_ = v;
      length_line_ = line.number;
      length_text_ = line.tokens[1];
    } else if (key == "angle") {
      const std::string unit = Lower(line.tokens[1]);
      if (unit == "deg") {
        rad_per_unit_ = M_PI / 180.0;
      } else if (unit == "rad") {
        rad_per_unit_ = 1.0;
      } else {
        return Fail(line.number, "':units angle' must be deg or rad, found " +
                                     Quote(line.tokens[1]));
      }
    }
    // mass and others do not affect kinematics.
  }
  return true;
}

bool AsfParser::ParseRoot() {
  while (i_ < lines_.size() && !AtSection()) {
    const Line& line = lines_[i_++];
    const std::string key = Lower(line.tokens[0]);
    if (key == "order") {
      root_order_.clear();
      std::set<AcclaimChannel> seen;
      for (size_t k = 1; k < line.tokens.size(); ++k) {
        AcclaimChannel c;
        if (!ParseChannel(line.tokens[k], &c) || c == AcclaimChannel::kLength) {
          return Fail(line.number, "root 'order': unknown channel " +
                                       Quote(line.tokens[k]) +
                                       " (use TX TY TZ RX RY RZ)");
        }
        if (!seen.insert(c).second) {
          return Fail(line.number, "root 'order': duplicate channel " +
                                       Quote(line.tokens[k]));
        }
        root_order_.push_back(c);
      }
      has_order_ = true;
    } else if (key == "axis") {
      if (line.tokens.size() != 2 ||
          !ParseOrder(line.tokens[1], &root_axis_order_)) {
        return Fail(line.number, "root 'axis' must be an order such as XYZ");
      }
    } else if (key == "position") {
      if (!Numbers(line, 1, 3, root_position_.data(), "position")) {
        return false;
      }
      position_line_ = line.number;
    } else if (key == "orientation") {
      if (!Numbers(line, 1, 3, root_orientation_.data(), "orientation")) {
        return false;
      }
    } else {
      return Fail(line.number, "unknown ':root' entry " +
                                   Quote(line.tokens[0]) +
                                   " (expected order, axis, position, "
                                   "orientation)");
    }
  }
  return true;
}

bool AsfParser::ParseBone() {
  const Line& begin = lines_[i_++];
  RawBone raw;
  raw.bone.line = begin.number;
  while (true) {
    if (i_ >= lines_.size() || AtSection()) {
      return Fail(begin.number, "bone 'begin' without 'end'");
    }
    const Line& line = lines_[i_++];
    const std::string key = Lower(line.tokens[0]);
    if (key == "end") break;
    if (key == "id" || key == "bodymass" || key == "cofmass") {
      continue;  // No kinematic meaning.
    } else if (key == "name") {
      if (line.tokens.size() != 2) {
        return Fail(line.number, "'name' needs exactly one word");
      }
      raw.bone.name = line.tokens[1];
    } else if (key == "direction") {
      if (!Numbers(line, 1, 3, raw.bone.direction.data(), "direction")) {
        return false;
      }
      raw.has_direction = true;
    } else if (key == "length") {
      double v = 0.0;
      if (!Numbers(line, 1, 1, &v, "length")) return false;
      if (v < 0.0) return Fail(line.number, "negative 'length'");
      raw.bone.length_mm = v;  // Converted in Build.
      raw.has_length = true;
    } else if (key == "axis") {
      if (!Numbers(line, 1, 3, raw.bone.axis_rad.data(), "axis")) return false;
      if (line.tokens.size() > 5) {
        return Fail(line.number, "'axis' has extra values");
      }
      if (line.tokens.size() == 5 &&
          !ParseOrder(line.tokens[4], &raw.bone.axis_order)) {
        return Fail(line.number,
                    "'axis' order must be a permutation of XYZ, "
                    "found " +
                        Quote(line.tokens[4]));
      }
    } else if (key == "dof") {
      std::set<AcclaimChannel> seen;
      raw.bone.dofs.clear();
      for (size_t k = 1; k < line.tokens.size(); ++k) {
        AcclaimChannel c;
        if (!ParseChannel(line.tokens[k], &c)) {
          return Fail(line.number, "unknown dof " + Quote(line.tokens[k]) +
                                       " (use rx ry rz, tx ty tz, l)");
        }
        if (!seen.insert(c).second) {
          return Fail(line.number, "duplicate dof " + Quote(line.tokens[k]));
        }
        raw.bone.dofs.push_back(c);
      }
    } else if (key == "limits") {
      raw.limits_line = line.number;
      raw.limits.clear();
      auto take = [&](const Line& l, size_t first) {
        for (size_t k = first; k < l.tokens.size(); ++k) {
          double v = 0.0;
          if (!ParseLimit(l.tokens[k], &v)) {
            return Fail(l.number,
                        "'limits': expected a number or inf, found "
                        "" + Quote(l.tokens[k]));
          }
          raw.limits.push_back(v);
        }
        return true;
      };
      if (!take(line, 1)) return false;
      while (i_ < lines_.size() && IsLimitToken(lines_[i_].tokens[0])) {
        if (!take(lines_[i_], 0)) return false;
        ++i_;
      }
    } else {
      return Fail(line.number, "unknown bone entry " + Quote(line.tokens[0]) +
                                   " (expected id, name, direction, length, "
                                   "axis, dof, limits, end)");
    }
  }
  const int n = raw.bone.line;
  if (raw.bone.name.empty()) return Fail(n, "bone without 'name'");
  if (Lower(raw.bone.name) == "root") {
    return Fail(n, "a bone may not be called 'root'");
  }
  if (!raw.has_direction) {
    return Fail(n, "bone " + Quote(raw.bone.name) + " has no 'direction'");
  }
  if (!raw.has_length) {
    return Fail(n, "bone " + Quote(raw.bone.name) + " has no 'length'");
  }
  if (!raw.limits.empty() && raw.limits.size() != 2 * raw.bone.dofs.size()) {
    return Fail(raw.limits_line,
                "bone " + Quote(raw.bone.name) + ": " +
                    std::to_string(raw.limits.size()) + " limit values for " +
                    std::to_string(raw.bone.dofs.size()) +
                    " dofs (expected one (lower upper) pair per dof)");
  }
  if (!bone_index_.emplace(raw.bone.name, static_cast<int>(bones_.size()))
           .second) {
    return Fail(n, "duplicate bone name " + Quote(raw.bone.name));
  }
  bones_.push_back(std::move(raw));
  return true;
}

bool AsfParser::ParseHierarchy() {
  if (i_ >= lines_.size() || Lower(lines_[i_].tokens[0]) != "begin") {
    return Fail(i_ < lines_.size() ? lines_[i_].number : lines_.back().number,
                "':hierarchy' must start with 'begin'");
  }
  const int begin_line = lines_[i_++].number;
  parent_line_.assign(bones_.size(), 0);
  while (true) {
    if (i_ >= lines_.size() || AtSection()) {
      return Fail(begin_line, "':hierarchy' without 'end'");
    }
    const Line& line = lines_[i_++];
    if (Lower(line.tokens[0]) == "end") break;
    const std::string& parent = line.tokens[0];
    if (parent != "root" && bone_index_.count(parent) == 0) {
      return Fail(line.number, "':hierarchy': unknown bone " + Quote(parent));
    }
    for (size_t k = 1; k < line.tokens.size(); ++k) {
      auto it = bone_index_.find(line.tokens[k]);
      if (it == bone_index_.end()) {
        return Fail(line.number,
                    "':hierarchy': unknown bone " + Quote(line.tokens[k]));
      }
      if (parent_line_[it->second] != 0) {
        return Fail(line.number, "':hierarchy': bone " + Quote(line.tokens[k]) +
                                     " already has a parent (line " +
                                     std::to_string(parent_line_[it->second]) +
                                     ")");
      }
      if (line.tokens[k] == parent) {
        return Fail(line.number, "':hierarchy': bone " + Quote(parent) +
                                     " is its own parent");
      }
      parent_line_[it->second] = line.number;
      bones_[it->second].bone.parent = parent;
      children_[parent].push_back(it->second);
    }
  }
  has_hierarchy_ = true;
  return true;
}

bool AsfParser::Parse(const AsfImportOptions& options, AsfSkeleton* asf,
                      std::string* error) {
  if (!(options.mm_per_unit >= 0.0) || !std::isfinite(options.mm_per_unit)) {
    *error = source_ + ": AsfImportOptions::mm_per_unit must be >= 0";
    return false;
  }
  bool ok = true;
  while (ok && i_ < lines_.size()) {
    const Line& line = lines_[i_];
    const std::string key = Lower(line.tokens[0]);
    if (key[0] != ':') {
      ok = Fail(line.number, "unexpected " + Quote(line.tokens[0]) +
                                 " outside a section (':units', ':root', "
                                 "':bonedata', ':hierarchy', ...)");
      break;
    }
    ++i_;
    if (key == ":units") {
      ok = ParseUnits();
    } else if (key == ":root") {
      ok = ParseRoot();
    } else if (key == ":bonedata") {
      if (has_bonedata_) {
        ok = Fail(line.number, "second ':bonedata'");
        break;
      }
      has_bonedata_ = true;
      while (ok && i_ < lines_.size() && !AtSection()) {
        if (Lower(lines_[i_].tokens[0]) != "begin") {
          ok = Fail(lines_[i_].number, "expected 'begin' of a bone, found " +
                                           Quote(lines_[i_].tokens[0]));
        } else {
          ok = ParseBone();
        }
      }
    } else if (key == ":hierarchy") {
      if (!has_bonedata_) {
        ok = Fail(line.number, "':hierarchy' before ':bonedata'");
      } else if (has_hierarchy_) {
        ok = Fail(line.number, "second ':hierarchy'");
      } else {
        ok = ParseHierarchy();
      }
    } else {
      // :version, :name, :documentation, :skin and others: skip the
      // section's lines (the keyword's own line holds its value).
      while (i_ < lines_.size() && !AtSection()) ++i_;
    }
  }
  if (ok && !has_hierarchy_) {
    ok = Fail(lines_.empty() ? 1 : lines_.back().number,
              "no ':hierarchy' section");
  }
  if (ok) ok = Build(options, asf);
  if (!ok) *error = error_;
  return ok;
}

bool AsfParser::Build(const AsfImportOptions& options, AsfSkeleton* asf) {
  AsfSkeleton result;
  result.mm_per_unit = options.mm_per_unit > 0.0
                           ? options.mm_per_unit
                           : kMmPerInch / length_multiplier_;
  result.rad_per_unit = rad_per_unit_;
  result.root_order =
      has_order_
          ? root_order_
          : std::vector<AcclaimChannel>{
                AcclaimChannel::kTx, AcclaimChannel::kTy, AcclaimChannel::kTz,
                AcclaimChannel::kRx, AcclaimChannel::kRy, AcclaimChannel::kRz};
  result.root_axis_order = root_axis_order_;
  // 25.4 / 1e-320 is inf: every length would be, with no line to blame.
  if (!std::isfinite(result.mm_per_unit) || result.mm_per_unit > kMaxLengthMm) {
    return Fail(length_line_,
                "':units length' " + Quote(length_text_) +
                    " gives 25.4 / length = " + FormatG(result.mm_per_unit) +
                    " mm per unit, out of range (<= 1e9)");
  }
  result.root_position_mm = root_position_ * result.mm_per_unit;
  if (!(result.root_position_mm.cwiseAbs().maxCoeff() <= kMaxLengthMm)) {
    return Fail(position_line_,
                "root 'position' is out of range (|coordinate| <= 1e9 mm "
                "after units)");
  }
  result.root_orientation_rad = root_orientation_ * rad_per_unit_;

  for (size_t b = 0; b < bones_.size(); ++b) {
    if (parent_line_[b] == 0) {
      return Fail(bones_[b].bone.line, "bone " + Quote(bones_[b].bone.name) +
                                           " is not in ':hierarchy'");
    }
  }
  // Per bone: C_b, and whether it has children.
  std::vector<Eigen::Matrix3d> c(bones_.size());
  for (size_t b = 0; b < bones_.size(); ++b) {
    AsfBone& bone = bones_[b].bone;
    bone.length_mm *= result.mm_per_unit;
    bone.axis_rad *= rad_per_unit_;
    c[b] = AcclaimAxisRotation(bone.axis_rad, bone.axis_order);
    for (AcclaimChannel ch : bone.dofs) {
      if (!IsRotation(ch) && !options.ignore_translation_dofs) {
        return Fail(bone.line,
                    "bone " + Quote(bone.name) + " has the translation dof '" +
                        AcclaimChannelToString(ch) +
                        "': the skeleton model has rotational DOF only "
                        "below the root (set "
                        "AsfImportOptions::ignore_translation_dofs to drop "
                        "it)");
      }
    }
  }
  std::set<std::string> names = {"root"};
  for (const RawBone& raw : bones_) names.insert(raw.bone.name);

  // Depth-first from the root, children in :hierarchy order, each bone's
  // end joint right after it. Iterative: a long chain cannot overflow.
  std::vector<JointSpec> joints;
  JointSpec root;
  root.name = "root";
  joints.push_back(root);
  std::vector<int> stack;
  auto push_children = [&](const std::string& parent) {
    auto it = children_.find(parent);
    if (it == children_.end()) return;
    for (auto k = it->second.rbegin(); k != it->second.rend(); ++k) {
      stack.push_back(*k);
    }
  };
  push_children("root");
  std::vector<bool> visited(bones_.size(), false);
  std::map<int, std::string> end_names;
  while (!stack.empty()) {
    const int b = stack.back();
    stack.pop_back();
    visited[b] = true;
    AsfBone& bone = bones_[b].bone;
    JointSpec joint;
    joint.name = bone.name;
    joint.parent = bone.parent;
    Eigen::Matrix3d parent_c = Eigen::Matrix3d::Identity();
    if (bone.parent != "root") {
      const int p = bone_index_.at(bone.parent);
      parent_c = c[p];
      const AsfBone& parent = bones_[p].bone;
      joint.offset = c[p].transpose() * (parent.direction * parent.length_mm);
      if (!(joint.offset.cwiseAbs().maxCoeff() <= kMaxLengthMm)) {
        return Fail(parent.line, "bone " + Quote(parent.name) +
                                     ": direction * length is out of range "
                                     "(|coordinate| <= 1e9 mm after units)");
      }
    }
    joint.rest_rotation = Eigen::Quaterniond(parent_c.transpose() * c[b]);
    joint.rest_rotation.normalize();
    // Rotation dofs, reversed (fixed-axis d1..dk == intrinsic dk..d1).
    const std::vector<double>& limits = bones_[b].limits;
    for (int k = static_cast<int>(bone.dofs.size()) - 1; k >= 0; --k) {
      const AcclaimChannel ch = bone.dofs[k];
      if (!IsRotation(ch)) continue;
      DofSpec dof;
      dof.name = AcclaimChannelToString(ch);
      dof.axis = Eigen::Vector3d::Unit(ChannelAxis(ch));
      dof.lower = -M_PI;
      dof.upper = M_PI;
      if (!limits.empty()) {
        const double lower = limits[2 * k] * rad_per_unit_;
        const double upper = limits[2 * k + 1] * rad_per_unit_;
        if (lower > upper) {
          return Fail(bones_[b].limits_line,
                      "bone " + Quote(bone.name) + ": limits of " +
                          Quote(dof.name) + " have lower > upper");
        }
        if (std::isfinite(lower) && std::isfinite(upper) &&
            upper - lower <= kTwoPi + kFullCircleSlack) {
          dof.lower = lower;
          dof.upper = upper;
        }
      }
      joint.dofs.push_back(dof);
    }
    joints.push_back(joint);
    if (children_.count(bone.name) == 0) {
      JointSpec end;
      std::string name = bone.name + "_end";
      for (int k = 2; names.count(name) > 0; ++k) {
        name = bone.name + "_end" + std::to_string(k);
      }
      names.insert(name);
      end_names[b] = name;
      end.name = name;
      end.parent = bone.name;
      end.offset = c[b].transpose() * (bone.direction * bone.length_mm);
      if (!(end.offset.cwiseAbs().maxCoeff() <= kMaxLengthMm)) {
        return Fail(bone.line, "bone " + Quote(bone.name) +
                                   ": direction * length is out of range "
                                   "(|coordinate| <= 1e9 mm after units)");
      }
      joints.push_back(end);
    } else {
      push_children(bone.name);
    }
  }
  for (size_t b = 0; b < bones_.size(); ++b) {
    if (!visited[b]) {
      return Fail(parent_line_[b], "':hierarchy': bone " +
                                       Quote(bones_[b].bone.name) +
                                       " is not connected to the root "
                                       "(cycle)");
    }
  }
  std::string create_error;
  if (!Skeleton::Create("asf", joints, &result.skeleton, &create_error)) {
    error_ = source_ + ": " + create_error;
    return false;
  }
  const Skeleton& s = result.skeleton;
  for (size_t b = 0; b < bones_.size(); ++b) {
    AsfBone& bone = bones_[b].bone;
    bone.joint = s.FindJoint(bone.name);
    auto end = end_names.find(static_cast<int>(b));
    bone.end_joint = end == end_names.end() ? -1 : s.FindJoint(end->second);
    // AMC value k -> DOF: rotations were stored reversed.
    const int n = static_cast<int>(bone.dofs.size());
    bone.amc_value_dof.assign(n, -1);
    int rotation_rank = 0;  // Among rotations, from the last one.
    std::vector<int> rotation_index(n, -1);
    for (int k = n - 1; k >= 0; --k) {
      if (IsRotation(bone.dofs[k])) rotation_index[k] = rotation_rank++;
    }
    for (int k = 0; k < n; ++k) {
      if (rotation_index[k] >= 0) {
        bone.amc_value_dof[k] = s.first_dof(bone.joint) + rotation_index[k];
      }
    }
    result.bones.push_back(bone);
  }
  *asf = std::move(result);
  return true;
}

}  // namespace

const char* AcclaimChannelToString(AcclaimChannel channel) {
  switch (channel) {
    case AcclaimChannel::kTx:
      return "tx";
    case AcclaimChannel::kTy:
      return "ty";
    case AcclaimChannel::kTz:
      return "tz";
    case AcclaimChannel::kRx:
      return "rx";
    case AcclaimChannel::kRy:
      return "ry";
    case AcclaimChannel::kRz:
      return "rz";
    case AcclaimChannel::kLength:
      return "l";
  }
  return "?";
}

Eigen::Matrix3d AcclaimAxisRotation(const Eigen::Vector3d& values_rad,
                                    const std::string& order) {
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  for (char c : order) {
    const int axis = std::toupper(static_cast<unsigned char>(c)) - 'X';
    if (axis < 0 || axis > 2) continue;
    r = Eigen::AngleAxisd(values_rad[axis], Eigen::Vector3d::Unit(axis))
            .matrix() *
        r;
  }
  return r;
}

bool ParseAsf(const std::string& text, const std::string& source,
              const AsfImportOptions& options, AsfSkeleton* asf,
              std::string* error) {
  AsfParser parser(text, source);
  return parser.Parse(options, asf, error);
}

bool LoadAsf(const std::string& path, const AsfImportOptions& options,
             AsfSkeleton* asf, std::string* error) {
  std::string text;
  if (!io_internal::ReadFile(path, &text, error)) return false;
  return ParseAsf(text, path, options, asf, error);
}

bool ParseAmc(const std::string& text, const std::string& source,
              const AsfSkeleton& asf, AmcMotion* motion, std::string* error) {
  LineReader lines(text);
  auto fail = [&](int line, const std::string& message) {
    *error = source + ":" + std::to_string(line) + ": " + message;
    return false;
  };
  const Skeleton& skeleton = asf.skeleton;
  std::map<std::string, int> bone_index;
  for (size_t b = 0; b < asf.bones.size(); ++b) {
    bone_index[asf.bones[b].name] = static_cast<int>(b);
  }
  const Eigen::Matrix3d orientation =
      AcclaimAxisRotation(asf.root_orientation_rad, asf.root_axis_order);
  double rad_per_unit = asf.rad_per_unit;
  AmcMotion result;
  // The frame being read: its pose parts and which bones it has seen.
  bool in_frame = false;
  int frame_line = 0;
  int frame_values = 0;  // Value lines of the frame being read.
  Pose pose;
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Matrix3d root_rotation = Eigen::Matrix3d::Identity();
  std::vector<bool> seen;
  bool seen_root = false;
  // Each frame needs at least one value line, so that memory (a Pose per
  // frame) stays proportional to the input: a file of bare frame numbers
  // would otherwise make a full pose of every 2 bytes.
  auto finish_frame = [&]() {
    if (!in_frame) return true;
    if (frame_values == 0) {
      return fail(frame_line, "frame " +
                                  std::to_string(result.frame_numbers.back()) +
                                  " has no values (no 'root' or bone line)");
    }
    pose.world_t_root = asf.root_position_mm + translation;
    if (!(pose.world_t_root.cwiseAbs().maxCoeff() <= kMaxLengthMm)) {
      return fail(frame_line,
                  "frame " + std::to_string(result.frame_numbers.back()) +
                      ": the root position (ASF position plus AMC "
                      "translation) is out of range (|coordinate| <= 1e9 mm)");
    }
    pose.world_R_root = Eigen::Quaterniond(orientation * root_rotation);
    pose.world_R_root.normalize();
    result.poses.push_back(pose);
    return true;
  };
  Line line;
  while (lines.Next(&line)) {
    const std::string& first = line.tokens[0];
    if (first[0] == ':') {
      const std::string key = Lower(first);
      if (key == ":degrees") {
        rad_per_unit = M_PI / 180.0;
      } else if (key == ":radians") {
        rad_per_unit = 1.0;
      }
      continue;  // :FULLY-SPECIFIED and others.
    }
    if (line.tokens.size() == 1 &&
        first.find_first_not_of("0123456789") == std::string::npos &&
        first.size() <= 9) {
      if (!finish_frame()) return false;
      in_frame = true;
      frame_line = line.number;
      frame_values = 0;
      pose = Pose::Zero(skeleton);
      translation.setZero();
      root_rotation.setIdentity();
      seen.assign(asf.bones.size(), false);
      seen_root = false;
      result.frame_numbers.push_back(std::atoi(first.c_str()));
      continue;
    }
    ++frame_values;
    if (!in_frame) {
      return fail(line.number,
                  "" + Quote(first) + " before the first frame number");
    }
    std::vector<double> values(line.tokens.size() - 1);
    for (size_t k = 1; k < line.tokens.size(); ++k) {
      if (!ParseDouble(line.tokens[k], &values[k - 1])) {
        return fail(line.number, "" + Quote(first) +
                                     ": expected a finite number, "
                                     "found " +
                                     Quote(line.tokens[k]));
      }
    }
    if (first == "root") {
      if (seen_root) return fail(line.number, "second 'root' line in frame");
      seen_root = true;
      if (values.size() != asf.root_order.size()) {
        return fail(line.number, "'root' needs " +
                                     std::to_string(asf.root_order.size()) +
                                     " values (the ASF :root order), found " +
                                     std::to_string(values.size()));
      }
      for (size_t k = 0; k < values.size(); ++k) {
        const AcclaimChannel ch = asf.root_order[k];
        const int axis = ChannelAxis(ch);
        if (IsRotation(ch)) {
          root_rotation = Eigen::AngleAxisd(values[k] * rad_per_unit,
                                            Eigen::Vector3d::Unit(axis))
                              .matrix() *
                          root_rotation;
        } else {
          translation[axis] += values[k] * asf.mm_per_unit;
        }
      }
      continue;
    }
    auto it = bone_index.find(first);
    if (it == bone_index.end()) {
      return fail(line.number, "unknown bone " + Quote(first));
    }
    const AsfBone& bone = asf.bones[it->second];
    if (seen[it->second]) {
      return fail(line.number,
                  "second line for bone " + Quote(first) + " in frame");
    }
    seen[it->second] = true;
    if (values.size() != bone.dofs.size()) {
      return fail(line.number, "bone " + Quote(first) + " has " +
                                   std::to_string(bone.dofs.size()) +
                                   " dofs in the ASF, found " +
                                   std::to_string(values.size()) + " values");
    }
    for (size_t k = 0; k < values.size(); ++k) {
      const int dof =
          k < bone.amc_value_dof.size() ? bone.amc_value_dof[k] : -1;
      if (dof >= 0 && dof < skeleton.num_dofs()) {
        pose.angles[dof] = values[k] * rad_per_unit;
      }
    }
  }
  if (!finish_frame()) return false;
  *motion = std::move(result);
  return true;
}

bool LoadAmc(const std::string& path, const AsfSkeleton& asf, AmcMotion* motion,
             std::string* error) {
  std::string text;
  if (!io_internal::ReadFile(path, &text, error)) return false;
  return ParseAmc(text, path, asf, motion, error);
}

}  // namespace ceres_ik
