#include "ceres_ik/io/asf_amc.h"

#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "ceres_ik/forward_kinematics.h"
#include "ceres_ik/io/limits_file.h"
#include "fuzz_util.h"
#include "gtest/gtest.h"
#include "tests/temp_file.h"

namespace ceres_ik {
namespace {

constexpr double kDeg = M_PI / 180.0;
// Hand-computed positions: exact up to the round-off of cos(90 deg) etc.
constexpr double kHandToleranceMm = 1e-9;
// Library FK against the independent Acclaim evaluation on CMU data: both in
// double, chains of ~8 bones of ~500 mm; the brief asks for 1e-6 mm.
constexpr double kCmuToleranceMm = 1e-6;

// Two bones; units of 1 inch (length 1.0), degrees.
constexpr char kSmallAsf[] = R"(# A hand-written test skeleton.
:version 1.10
:name test
:units
  mass 1.0
  length 1.0
  angle deg
:documentation
  free text
:root
  order TX TY TZ RX RY RZ
  axis XYZ
  position 0 0 0
  orientation 0 0 0
:bonedata
  begin
    id 1
    name upper
    direction 1 0 0
    length 2
    axis 0 0 90 XYZ
    dof rx ry rz
    limits (-90.0 90.0)
           (-90.0 90.0)
           (-90.0 90.0)
  end
  begin
    id 2
    name lower
    direction 0 1 0
    length 1
    axis 0 0 0 XYZ
    dof rx
    limits (0 150)
  end
:hierarchy
  begin
    root upper
    upper lower
  end
)";

constexpr char kSmallAmc[] = R"(:FULLY-SPECIFIED
:DEGREES
1
root 1 2 3 0 0 90
upper 90 0 0
lower 90
2
root 0 0 0 0 0 0
upper 0 0 0
lower 0
)";

TEST(AsfAmc, HandComputedBoneEnds) {
  AsfSkeleton asf;
  std::string error;
  ASSERT_TRUE(
      ParseAsf(kSmallAsf, "small.asf", AsfImportOptions(), &asf, &error))
      << error;
  const Skeleton& s = asf.skeleton;
  // root, upper, lower, lower_end.
  ASSERT_EQ(s.num_joints(), 4);
  EXPECT_EQ(s.num_dofs(), 4);
  EXPECT_DOUBLE_EQ(asf.mm_per_unit, 25.4);
  // Stored reversed: intrinsic rz, ry, rx == fixed-axis rx, ry, rz.
  const int upper = s.FindJoint("upper");
  EXPECT_EQ(s.DofName(s.first_dof(upper)), "upper.rz");
  EXPECT_EQ(s.DofName(s.first_dof(upper) + 2), "upper.rx");
  EXPECT_DOUBLE_EQ(s.dof(s.first_dof(s.FindJoint("lower"))).upper, 150 * kDeg);
  EXPECT_EQ(asf.bones[0].amc_value_dof,
            (std::vector<int>{s.first_dof(upper) + 2, s.first_dof(upper) + 1,
                              s.first_dof(upper)}));

  AmcMotion motion;
  ASSERT_TRUE(ParseAmc(kSmallAmc, "small.amc", asf, &motion, &error)) << error;
  ASSERT_EQ(motion.poses.size(), 2u);
  EXPECT_EQ(motion.frame_numbers, (std::vector<int>{1, 2}));

  // Frame 1 by hand (inches), R_a(t) = rotation by t about axis a:
  //   G_root = Rz(90), root at T = (1, 2, 3).
  //   upper: C = Rz(90), M = Rx(90), C M C^-1 = rotation by 90 about
  //   C x = y, so G_upper = Rz(90) Ry(90).
  //   end_upper = T + 2 G_upper (1, 0, 0); Ry(90) (1,0,0) = (0,0,-1),
  //   Rz(90) (0,0,-1) = (0,0,-1), so end_upper = (1, 2, 1).
  //   lower: C = I, M = Rx(90), G_lower = G_upper Rx(90);
  //   Rx(90) (0,1,0) = (0,0,1), Ry(90) (0,0,1) = (1,0,0),
  //   Rz(90) (1,0,0) = (0,1,0), so end_lower = (1, 2, 1) + (0, 1, 0)
  //   = (1, 3, 1).
  // Joints sit at bone starts: root (1,2,3), upper (1,2,3), lower (1,2,1),
  // lower_end (1,3,1); times 25.4 mm.
  const std::vector<Eigen::Vector3d> p = JointPositions(s, motion.poses[0]);
  const double in = 25.4;
  EXPECT_LT((p[s.FindJoint("root")] - Eigen::Vector3d(1, 2, 3) * in).norm(),
            kHandToleranceMm);
  EXPECT_LT((p[upper] - Eigen::Vector3d(1, 2, 3) * in).norm(),
            kHandToleranceMm);
  EXPECT_LT((p[s.FindJoint("lower")] - Eigen::Vector3d(1, 2, 1) * in).norm(),
            kHandToleranceMm);
  EXPECT_LT(
      (p[s.FindJoint("lower_end")] - Eigen::Vector3d(1, 3, 1) * in).norm(),
      kHandToleranceMm);
  // Frame 2, the rest pose: directions times lengths.
  const std::vector<Eigen::Vector3d> q = JointPositions(s, motion.poses[1]);
  EXPECT_LT((q[s.FindJoint("lower")] - Eigen::Vector3d(2, 0, 0) * in).norm(),
            kHandToleranceMm);
  EXPECT_LT(
      (q[s.FindJoint("lower_end")] - Eigen::Vector3d(2, 1, 0) * in).norm(),
      kHandToleranceMm);

  // CMU length scaling: length 0.45 means 1 unit = 1/0.45 inch.
  std::string scaled = kSmallAsf;
  scaled.replace(scaled.find("length 1.0"), 10, "length 0.45");
  ASSERT_TRUE(ParseAsf(scaled, "scaled.asf", AsfImportOptions(), &asf, &error))
      << error;
  ASSERT_TRUE(ParseAmc(kSmallAmc, "small.amc", asf, &motion, &error)) << error;
  const std::vector<Eigen::Vector3d> r =
      JointPositions(asf.skeleton, motion.poses[0]);
  EXPECT_LT((r[asf.skeleton.FindJoint("lower_end")] -
             Eigen::Vector3d(1, 3, 1) * in / 0.45)
                .norm(),
            kHandToleranceMm);
}

TEST(AsfAmc, RejectsMalformedInputWithFileAndLine) {
  struct Case {
    std::string from, to;  // Replace `from` in kSmallAsf by `to`.
    std::string expected;
  };
  const std::vector<Case> cases = {
      {"dof rx\n    limits (0 150)", "dof rx tx\n    limits (0 150) (0 1)",
       "small.asf:27: bone 'lower' has the "
       "translation dof 'tx'"},
      {"limits (0 150)", "limits (0 150) (1 2)",
       "small.asf:34: bone 'lower': 4 "
       "limit values"},
      {"direction 0 1 0", "direction 0 1 x",
       "small.asf:30: 'direction': "
       "expected a finite number"},
      {"upper lower", "upper lowr",
       "small.asf:39: ':hierarchy': unknown bone "
       "'lowr'"},
      {"upper lower", "upper", "small.asf:27: bone 'lower' is not in"},
      {"root upper", "root upper lower", "already has a parent"},
      {"axis 0 0 0 XYZ", "axis 0 0 0 XYW", "permutation of XYZ"},
      {"limits (0 150)", "limits (150 0)", "lower > upper"},
      {"angle deg", "angle grad", "small.asf:7: ':units angle'"},
      {"    name lower\n", "    name upper\n", "duplicate bone name 'upper'"},
      {"root upper\n    upper lower", "root upper\n    lower upper",
       "already has a parent"},
      {"order TX TY TZ RX RY RZ", "order TX TY TZ RX RY RQ", "unknown channel"},
      {":hierarchy", ":hierarchyy", "no ':hierarchy' section"},
      {"    dof rx\n", "    dof rx\n    mass 3\n", "unknown bone entry 'mass'"},
  };
  for (const Case& c : cases) {
    std::string text = kSmallAsf;
    const size_t at = text.find(c.from);
    ASSERT_NE(at, std::string::npos) << c.from;
    text.replace(at, c.from.size(), c.to);
    AsfSkeleton asf;
    std::string error;
    EXPECT_FALSE(ParseAsf(text, "small.asf", AsfImportOptions(), &asf, &error))
        << c.to;
    EXPECT_NE(error.find(c.expected), std::string::npos)
        << "error: " << error << "\nexpected: " << c.expected;
  }
  // Translation dofs can be dropped instead.
  std::string text = kSmallAsf;
  text.replace(text.find("dof rx\n"), 7, "dof tx rx\n");
  text.replace(text.find("limits (0 150)"), 14, "limits (-1 1) (0 150)");
  AsfImportOptions options;
  options.ignore_translation_dofs = true;
  AsfSkeleton asf;
  std::string error;
  ASSERT_TRUE(ParseAsf(text, "t.asf", options, &asf, &error)) << error;
  EXPECT_EQ(asf.skeleton.num_dofs(), 4);
  AmcMotion motion;
  ASSERT_TRUE(ParseAmc("1\nlower 5 90\n", "t.amc", asf, &motion, &error))
      << error;
  EXPECT_DOUBLE_EQ(motion.poses[0].angles[3], 90 * kDeg);

  ASSERT_TRUE(
      ParseAsf(kSmallAsf, "small.asf", AsfImportOptions(), &asf, &error));
  const std::vector<Case> amc_cases = {
      {"", "upper 1 2 3\n", "t.amc:1: 'upper' before the first frame"},
      {"", "1\nupper 1 2\n",
       "t.amc:2: bone 'upper' has 3 dofs in the ASF, "
       "found 2"},
      {"", "1\nfoo 1 2\n", "t.amc:2: unknown bone 'foo'"},
      {"", "1\nroot 1 2 3\n", "t.amc:2: 'root' needs 6 values"},
      {"", "1\nlower 1\nlower 2\n", "t.amc:3: second line for bone"},
      {"", "1\nlower inf\n", "expected a finite number"},
  };
  for (const Case& c : amc_cases) {
    std::string amc_error;
    EXPECT_FALSE(ParseAmc(c.to, "t.amc", asf, &motion, &amc_error)) << c.to;
    EXPECT_NE(amc_error.find(c.expected), std::string::npos)
        << "error: " << amc_error << "\nexpected: " << c.expected;
  }
  EXPECT_FALSE(LoadAsf("/nonexistent.asf", AsfImportOptions(), &asf, &error));
  EXPECT_NE(error.find("/nonexistent.asf"), std::string::npos);
}

// Issue 19: ASF `position 1e308` overflowed to inf and ik_tool --motion
// aborted on Check failed: pose.IsValidFor(skeleton).
TEST(AsfAmc, HugeRootPositionIsAnErrorWithItsLine) {
  std::string text = kSmallAsf;
  text.replace(text.find("position 0 0 0"), 14, "position 1e308 0 0");
  const std::string path = testing_io::WriteTestFile("huge_root.asf", text);
  AsfSkeleton asf;
  std::string error;
  EXPECT_FALSE(LoadAsf(path, AsfImportOptions(), &asf, &error));
  EXPECT_NE(error.find(path + ":13: root 'position' is out of range"),
            std::string::npos)
      << error;
  // And the AMC translation that overflows the sum.
  ASSERT_TRUE(
      ParseAsf(kSmallAsf, "small.asf", AsfImportOptions(), &asf, &error));
  const std::string amc = testing_io::WriteTestFile(
      "huge_root.amc", "1\nroot 1e308 0 0 0 0 0\nupper 0 0 0\nlower 0\n");
  AmcMotion motion;
  EXPECT_FALSE(LoadAmc(amc, asf, &motion, &error));
  EXPECT_NE(error.find(amc + ":1: frame 1: the root position"),
            std::string::npos)
      << error;
}

// Issue 19: `:units length 1e-320` gave "field 'offset' is not finite" with
// no line, although every number in the file is finite.
TEST(AsfAmc, TinyUnitsLengthNamesItsLine) {
  std::string text = kSmallAsf;
  text.replace(text.find("length 1.0"), 10, "length 1e-320");
  const std::string path = testing_io::WriteTestFile("tiny_units.asf", text);
  AsfSkeleton asf;
  std::string error;
  EXPECT_FALSE(LoadAsf(path, AsfImportOptions(), &asf, &error));
  EXPECT_NE(error.find(path + ":6: ':units length' '1e-320'"),
            std::string::npos)
      << error;
  // A long bone that overflows only after the units names the bone.
  text = kSmallAsf;
  text.replace(text.find("length 2"), 8, "length 1e300");
  EXPECT_FALSE(ParseAsf(text, "t.asf", AsfImportOptions(), &asf, &error));
  EXPECT_NE(error.find("t.asf:16: bone 'upper': direction * length is out of "
                       "range"),
            std::string::npos)
      << error;
}

// Issue 19: 2 MB of bare frame numbers made 1.1 GB of poses (one full pose
// per 2 bytes). A frame needs a value line.
TEST(AsfAmc, FrameWithoutValuesIsAnError) {
  AsfSkeleton asf;
  std::string error;
  ASSERT_TRUE(
      ParseAsf(kSmallAsf, "small.asf", AsfImportOptions(), &asf, &error));
  std::string bare;
  for (int f = 1; f <= 1000; ++f) bare += std::to_string(f) + "\n";
  const std::string path = testing_io::WriteTestFile("bare_frames.amc", bare);
  AmcMotion motion;
  EXPECT_FALSE(LoadAmc(path, asf, &motion, &error));
  EXPECT_NE(error.find(path + ":1: frame 1 has no values"), std::string::npos)
      << error;
  EXPECT_FALSE(ParseAmc("1\nlower 5\n2\n", "t.amc", asf, &motion, &error));
  EXPECT_NE(error.find("t.amc:3: frame 2 has no values"), std::string::npos)
      << error;
}

// Issue 19: errors quote at most ~80 bytes of the token, escaped.
TEST(AsfAmc, ErrorsQuoteAShortPrintableExcerpt) {
  AsfSkeleton asf;
  std::string error;
  ASSERT_TRUE(
      ParseAsf(kSmallAsf, "small.asf", AsfImportOptions(), &asf, &error));
  const std::string token = "\x7f" + std::string(500000, 'b');
  AmcMotion motion;
  EXPECT_FALSE(ParseAmc("1\n" + token + " 1\n", "t.amc", asf, &motion, &error));
  EXPECT_LT(error.size(), 200u) << error.substr(0, 300);
  EXPECT_NE(error.find("t.amc:2: unknown bone '\\x7fbbb"), std::string::npos)
      << error;
  EXPECT_NE(error.find("...' (500001 bytes)"), std::string::npos) << error;
}

TEST(AsfAmc, FuzzedInputNeverCrashes) {
  AsfSkeleton asf;
  std::string error;
  ASSERT_TRUE(
      ParseAsf(kSmallAsf, "small.asf", AsfImportOptions(), &asf, &error));
  const testing_io::FuzzCounts asf_counts = testing_io::FuzzText(
      kSmallAsf, 77, 300, 1500, [](const std::string& text) {
        AsfSkeleton fuzzed;
        std::string e;
        const bool ok =
            ParseAsf(text, "fuzz.asf", AsfImportOptions(), &fuzzed, &e);
        if (!ok) EXPECT_FALSE(e.empty());
        return ok;
      });
  const testing_io::FuzzCounts amc_counts = testing_io::FuzzText(
      kSmallAmc, 78, 300, 1500, [&asf](const std::string& text) {
        AmcMotion motion;
        std::string e;
        const bool ok = ParseAmc(text, "fuzz.amc", asf, &motion, &e);
        if (ok) {
          for (const Pose& pose : motion.poses) {
            EXPECT_TRUE(pose.IsValidFor(asf.skeleton));
          }
        }
        return ok;
      });
  std::printf(
      "ASF fuzz: %d cases, %d accepted; AMC fuzz: %d cases, %d "
      "accepted\n",
      asf_counts.num_cases, asf_counts.num_accepted, amc_counts.num_cases,
      amc_counts.num_accepted);
}

// ---- CMU data against an independent Acclaim FK ---------------------------

// A minimal reader for the regular CMU files, written apart from the library
// parser so that a shared misreading cannot hide.
struct RefBone {
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();
  double length = 0.0;
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();  // Degrees.
  std::string order;
  std::vector<std::string> dofs;
  std::string parent;
};
struct RefAsf {
  double length_unit = 1.0;
  std::vector<std::string> root_order;
  std::map<std::string, RefBone> bones;
  std::vector<std::string> order;  // Parents before children.
};

RefAsf ReadRefAsf(const std::string& path) {
  std::ifstream in(path);
  RefAsf asf;
  std::string line, section, current;
  std::map<std::string, std::vector<std::string>> children;
  while (std::getline(in, line)) {
    for (char& c : line) {
      if (c == '(' || c == ')' || c == ',') c = ' ';
    }
    std::istringstream words(line);
    std::string key;
    if (!(words >> key) || key[0] == '#') continue;
    if (key[0] == ':') {
      section = key;
      continue;
    }
    if (section == ":units" && key == "length") words >> asf.length_unit;
    if (section == ":root" && key == "order") {
      std::string w;
      while (words >> w) asf.root_order.push_back(w);
    }
    if (section == ":bonedata") {
      if (key == "name") words >> current;
      RefBone& b = asf.bones[current];
      if (key == "direction") {
        words >> b.direction.x() >> b.direction.y() >> b.direction.z();
      } else if (key == "length") {
        words >> b.length;
      } else if (key == "axis") {
        words >> b.axis.x() >> b.axis.y() >> b.axis.z() >> b.order;
      } else if (key == "dof") {
        std::string w;
        while (words >> w) b.dofs.push_back(w);
      }
    }
    if (section == ":hierarchy" && key != "begin" && key != "end") {
      std::string child;
      while (words >> child) {
        asf.bones[child].parent = key;
        children[key].push_back(child);
      }
    }
  }
  asf.bones.erase("");
  std::vector<std::string> queue = {"root"};
  for (size_t i = 0; i < queue.size(); ++i) {
    for (const std::string& c : children[queue[i]]) {
      queue.push_back(c);
      asf.order.push_back(c);
    }
  }
  return asf;
}

// Frames of name -> values (raw degrees / length units).
std::vector<std::map<std::string, std::vector<double>>> ReadRefAmc(
    const std::string& path) {
  std::ifstream in(path);
  std::vector<std::map<std::string, std::vector<double>>> frames;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::string name;
    if (!(words >> name) || name[0] == ':' || name[0] == '#') continue;
    if (std::isdigit(static_cast<unsigned char>(name[0]))) {
      frames.emplace_back();
      continue;
    }
    double v;
    while (words >> v) frames.back()[name].push_back(v);
  }
  return frames;
}

Eigen::Matrix3d Rot(char axis, double degrees) {
  const double t = degrees * M_PI / 180.0;
  const double c = std::cos(t), s = std::sin(t);
  Eigen::Matrix3d r;
  switch (axis) {
    case 'x':
    case 'X':
      r << 1, 0, 0, 0, c, -s, 0, s, c;
      break;
    case 'y':
    case 'Y':
      r << c, 0, s, 0, 1, 0, -s, 0, c;
      break;
    default:
      r << c, -s, 0, s, c, 0, 0, 0, 1;
      break;
  }
  return r;
}

// Acclaim FK: world positions of bone starts and ends (length units).
struct RefFk {
  std::map<std::string, Eigen::Vector3d> start, end;
  Eigen::Vector3d root;
};
RefFk AcclaimFk(const RefAsf& asf,
                const std::map<std::string, std::vector<double>>& frame) {
  RefFk fk;
  std::map<std::string, Eigen::Matrix3d> global;
  const std::vector<double>& root = frame.at("root");
  Eigen::Matrix3d root_rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  for (size_t k = 0; k < asf.root_order.size(); ++k) {
    const std::string& c = asf.root_order[k];
    if (c[0] == 'T' || c[0] == 't') {
      t[std::tolower(c[1]) - 'x'] += root[k];
    } else {
      root_rotation = Rot(c[1], root[k]) * root_rotation;  // Fixed axes.
    }
  }
  global["root"] = root_rotation;
  fk.root = t;
  fk.end["root"] = t;
  for (const std::string& name : asf.order) {
    const RefBone& b = asf.bones.at(name);
    Eigen::Matrix3d c = Eigen::Matrix3d::Identity();
    for (char a : b.order) c = Rot(a, b.axis[std::toupper(a) - 'X']) * c;
    Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
    auto values = frame.find(name);
    for (size_t k = 0; k < b.dofs.size(); ++k) {
      m = Rot(b.dofs[k][1], values->second[k]) * m;
    }
    global[name] = global.at(b.parent) * c * m * c.transpose();
    fk.start[name] = fk.end.at(b.parent);
    fk.end[name] = fk.start[name] + global[name] * b.direction * b.length;
  }
  return fk;
}

void CheckCmuPair(const std::string& asf_name, const std::string& amc_name) {
  const std::string dir = std::string(CERES_IK_SHARED_DIR) + "/data/cmu/";
  const std::string asf_path = dir + asf_name, amc_path = dir + amc_name;
  if (!std::ifstream(asf_path) || !std::ifstream(amc_path)) {
    GTEST_SKIP() << "CMU data not found at " << dir
                 << " (../shared is absent); skipping";
  }
  AsfSkeleton asf;
  AmcMotion motion;
  std::string error;
  ASSERT_TRUE(LoadAsf(asf_path, AsfImportOptions(), &asf, &error)) << error;
  ASSERT_TRUE(LoadAmc(amc_path, asf, &motion, &error)) << error;
  const Skeleton& s = asf.skeleton;
  const RefAsf ref = ReadRefAsf(asf_path);
  const auto frames = ReadRefAmc(amc_path);
  ASSERT_EQ(motion.poses.size(), frames.size());
  const double mm = 25.4 / ref.length_unit;
  double worst = 0.0;
  for (size_t f = 0; f < frames.size(); ++f) {
    const RefFk fk = AcclaimFk(ref, frames[f]);
    const std::vector<Eigen::Vector3d> p = JointPositions(s, motion.poses[f]);
    worst = std::max(worst, (p[0] - fk.root * mm).norm());
    for (const std::string& name : ref.order) {
      const int j = s.FindJoint(name);
      ASSERT_GE(j, 0) << name;
      worst = std::max(worst, (p[j] - fk.start.at(name) * mm).norm());
      const int e = s.FindJoint(name + "_end");
      if (e >= 0) worst = std::max(worst, (p[e] - fk.end.at(name) * mm).norm());
    }
  }
  EXPECT_LT(worst, kCmuToleranceMm);
  int moving = 0;
  for (int j = 0; j < s.num_joints(); ++j) moving += s.num_dofs_of(j) > 0;
  LimitClampReport report;
  CountLimitViolations(s, motion.poses, &report);
  std::printf(
      "%s + %s: %d joints (%zu bones, %d moving), %d DOF + 6 root, %zu "
      "frames; max FK diff vs Acclaim FK %.3g mm; outside ASF limits: %d of "
      "%d values (%.2f%%), %d fixable by 2 pi, %d need clamping (max %.1f "
      "deg)\n",
      asf_name.c_str(), amc_name.c_str(), s.num_joints(), asf.bones.size(),
      moving, s.num_dofs(), motion.poses.size(), worst, report.num_outside,
      report.num_values, 100.0 * report.fraction_outside(), report.num_wrapped,
      report.num_clamped, report.max_violation_rad / kDeg);
  // Clamping leaves every value inside, and the counts agree.
  std::vector<Pose> clamped = motion.poses;
  LimitClampReport clamp_report;
  ClampPosesToLimits(s, &clamped, &clamp_report);
  EXPECT_EQ(clamp_report.num_outside, report.num_outside);
  LimitClampReport after;
  CountLimitViolations(s, clamped, &after);
  EXPECT_EQ(after.num_outside, 0);
}

TEST(AsfAmcCmu, Subject12With02_01MatchesAcclaimFk) {
  CheckCmuPair("12.asf", "02_01.amc");
}

TEST(AsfAmcCmu, CharlestonMatchesAcclaimFk) {
  CheckCmuPair("charleston.asf", "charleston1.amc");
}

}  // namespace
}  // namespace ceres_ik
