#include "ceres_ik/io/skeleton_json.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "ceres_ik/forward_kinematics.h"
#include "ceres_ik/synthetic.h"
#include "gtest/gtest.h"
#include "tests/temp_file.h"
#include "tests/test_data.h"
#include "tests/test_skeletons.h"

namespace ceres_ik {
namespace {

// Round trip: mm are written exactly (shortest round-trip doubles), angles
// go rad -> deg -> rad and axes/quaternions are renormalised: a few ulps.
constexpr double kRoundTripTolerance = 1e-12;
// Unit conversions multiply by one constant: one rounding.
constexpr double kUnitTolerance = 1e-12;
constexpr double kDegree = M_PI / 180.0;
constexpr char kSource[] = "test.json";

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

Skeleton RandomTree(uint64_t seed, int num_joints) {
  Random random(seed);
  std::vector<JointSpec> joints(1);
  joints[0].name = "root";
  for (int k = 1; k < num_joints; ++k) {
    JointSpec joint;
    joint.name = "joint_" + std::to_string(k);
    joint.parent = k == 1
                       ? "root"
                       : "joint_" + std::to_string(1 + random.Next() % (k - 1));
    joint.offset = random.Uniform(1.0, 300.0) * random.UnitVector();
    if (random.Uniform() < 0.5) joint.rest_rotation = random.UnitQuaternion();
    const int num_dofs = static_cast<int>(random.Next() % 4);
    for (int d = 0; d < num_dofs; ++d) {
      DofSpec dof;
      if (random.Uniform() < 0.5) dof.name = "dof_" + std::to_string(d);
      dof.axis = random.UnitVector();
      dof.lower = random.Uniform(-M_PI, 0.0);
      dof.upper = random.Uniform(0.0, M_PI);
      joint.dofs.push_back(dof);
    }
    joints.push_back(joint);
  }
  return CreateTestSkeleton(joints, "random");
}

double QuaternionDistance(const Eigen::Quaterniond& a,
                          const Eigen::Quaterniond& b) {
  return std::min((a.coeffs() - b.coeffs()).norm(),
                  (a.coeffs() + b.coeffs()).norm());
}

void ExpectSameSkeleton(const Skeleton& a, const Skeleton& b,
                        double tolerance) {
  EXPECT_EQ(a.name(), b.name());
  ASSERT_EQ(a.num_joints(), b.num_joints());
  ASSERT_EQ(a.num_dofs(), b.num_dofs());
  for (int j = 0; j < a.num_joints(); ++j) {
    const JointSpec& ja = a.joint(j);
    const JointSpec& jb = b.joint(j);
    EXPECT_EQ(ja.name, jb.name);
    EXPECT_EQ(a.parent(j), b.parent(j)) << ja.name;
    EXPECT_EQ(ja.parent, jb.parent) << ja.name;
    EXPECT_LT((ja.offset - jb.offset).norm(), tolerance) << ja.name;
    EXPECT_LT(QuaternionDistance(ja.rest_rotation, jb.rest_rotation), tolerance)
        << ja.name;
    ASSERT_EQ(ja.dofs.size(), jb.dofs.size()) << ja.name;
    for (size_t k = 0; k < ja.dofs.size(); ++k) {
      EXPECT_EQ(ja.dofs[k].name, jb.dofs[k].name);
      EXPECT_LT((ja.dofs[k].axis - jb.dofs[k].axis).norm(), tolerance);
      EXPECT_NEAR(ja.dofs[k].lower, jb.dofs[k].lower, tolerance) << ja.name;
      EXPECT_NEAR(ja.dofs[k].upper, jb.dofs[k].upper, tolerance) << ja.name;
    }
  }
}

TEST(SkeletonJson, DataFilesLoad) {
  const Skeleton hand = LoadProjectSkeleton("hand.json");
  EXPECT_EQ(hand.name(), "hand");
  EXPECT_EQ(hand.joint(Skeleton::kRoot).name, "wrist");
  // data/hand.json: index_mcp abduction limits [-10, 25] degrees about -z.
  const JointSpec& mcp = hand.joint(hand.FindJoint("index_mcp"));
  ASSERT_EQ(mcp.dofs.size(), 2u);
  EXPECT_NEAR(mcp.dofs[0].lower, -10 * kDegree, kUnitTolerance);
  EXPECT_NEAR(mcp.dofs[0].upper, 25 * kDegree, kUnitTolerance);
  EXPECT_EQ(mcp.dofs[0].axis, Eigen::Vector3d(0, 0, -1));
  EXPECT_EQ(mcp.offset, Eigen::Vector3d(23.0, 84.4, 2.0));
  const Skeleton body = LoadProjectSkeleton("body.json");
  EXPECT_EQ(body.name(), "body");
  EXPECT_EQ(body.joint(Skeleton::kRoot).name, "pelvis");
}

TEST(SkeletonJson, RoundTripPreservesEverything) {
  for (const Skeleton& original :
       {LoadProjectSkeleton("hand.json"), LoadProjectSkeleton("body.json"),
        RandomTree(1, 30), RandomTree(2, 12)}) {
    const std::string text = SkeletonToJson(original);
    Skeleton parsed;
    std::string error;
    ASSERT_TRUE(ParseSkeletonJson(text, "round_trip", &parsed, &error))
        << error;
    ExpectSameSkeleton(original, parsed, kRoundTripTolerance);
    // And the same kinematics (FK of one random pose).
    Random random(3);
    const Pose pose = RandomPose(original, RandomPoseOptions(), &random);
    const std::vector<Eigen::Vector3d> xa = JointPositions(original, pose);
    const std::vector<Eigen::Vector3d> xb = JointPositions(parsed, pose);
    for (size_t j = 0; j < xa.size(); ++j) {
      EXPECT_LT((xa[j] - xb[j]).norm(), 1e-9);  // mm; ~1000 mm chains.
    }
  }
}

TEST(SkeletonJson, SaveAndLoad) {
  const Skeleton body = LoadProjectSkeleton("body.json");
  const std::string path = ::testing::TempDir() + "/skeleton_json_test.json";
  std::string error;
  ASSERT_TRUE(SaveSkeletonJson(body, path, &error)) << error;
  Skeleton loaded;
  ASSERT_TRUE(LoadSkeletonJson(path, &loaded, &error)) << error;
  ExpectSameSkeleton(body, loaded, kRoundTripTolerance);
  std::remove(path.c_str());

  EXPECT_FALSE(LoadSkeletonJson("/no/such/dir/x.json", &loaded, &error));
  EXPECT_NE(error.find("/no/such/dir/x.json"), std::string::npos) << error;
  EXPECT_FALSE(SaveSkeletonJson(body, "/no/such/dir/x.json", &error));
  EXPECT_NE(error.find("/no/such/dir/x.json"), std::string::npos) << error;
}

// A two-joint skeleton in `units` with an offset and limits to convert.
std::string UnitsText(const std::string& units, const std::string& offset,
                      const std::string& limits, const std::string& angle) {
  return "{\"units\": " + units +
         ", \"joints\": [{\"name\": \"root\"}, {\"name\": \"a\", \"parent\": "
         "\"root\", \"offset\": " +
         offset +
         ", \"rest_rotation\": {\"axis\": [0, 0, 1], \"angle\": " + angle +
         "}, \"dofs\": [{\"axis\": [1, 0, 0], \"limits\": " + limits + "}]}]}";
}

TEST(SkeletonJson, UnitsConvert) {
  struct Case {
    std::string units, offset, limits, angle;
    Eigen::Vector3d offset_mm;
    double lower_rad, upper_rad, angle_rad;
  };
  const std::vector<Case> cases = {
      {"{\"length\": \"m\", \"angle\": \"rad\"}",
       "[0.1, 0, 0.25]",
       "[-1, 0.5]",
       "0.5",
       {100, 0, 250},
       -1.0,
       0.5,
       0.5},
      {"{\"length\": \"cm\"}",
       "[10, 2, 0]",
       "[-90, 45]",
       "90",
       {100, 20, 0},
       -M_PI / 2,
       M_PI / 4,
       M_PI / 2},
      {"{\"length\": \"in\", \"angle\": \"deg\"}",
       "[1, 0, 2]",
       "[-30, 60]",
       "-45",
       {25.4, 0, 50.8},
       -M_PI / 6,
       M_PI / 3,
       -M_PI / 4},
      {"{\"length\": \"mm\"}",
       "[7, 8, 9]",
       "[0, 180]",
       "180",
       {7, 8, 9},
       0.0,
       M_PI,
       M_PI},
      {"{}", "[7, 8, 9]", "[-180, 180]", "0", {7, 8, 9}, -M_PI, M_PI, 0.0},
  };
  for (const Case& c : cases) {
    const std::string text = UnitsText(c.units, c.offset, c.limits, c.angle);
    Skeleton skeleton;
    std::string error;
    ASSERT_TRUE(ParseSkeletonJson(text, kSource, &skeleton, &error)) << error;
    const JointSpec& a = skeleton.joint(1);
    EXPECT_LT((a.offset - c.offset_mm).norm(), kUnitTolerance) << c.units;
    EXPECT_NEAR(a.dofs[0].lower, c.lower_rad, kUnitTolerance) << c.units;
    EXPECT_NEAR(a.dofs[0].upper, c.upper_rad, kUnitTolerance) << c.units;
    const Eigen::Quaterniond expected(
        Eigen::AngleAxisd(c.angle_rad, Eigen::Vector3d::UnitZ()));
    EXPECT_LT(QuaternionDistance(a.rest_rotation, expected), kUnitTolerance)
        << c.units;
  }
}

TEST(SkeletonJson, RestRotationForms) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, 2) / 3.0;
  const double r = 10 * kDegree, p = -20 * kDegree, y = 30 * kDegree;
  const Eigen::Quaterniond q(0.5, 0.5, -0.5, 0.5);
  struct Case {
    std::string form;
    Eigen::Quaterniond expected;
  };
  const std::vector<Case> cases = {
      {"{\"axis\": [1, 2, 2], \"angle\": 40}",
       Eigen::Quaterniond(Eigen::AngleAxisd(40 * kDegree, axis))},
      // URDF: fixed X, Y, Z, i.e. R = Rz(yaw) Ry(pitch) Rx(roll).
      {"{\"rpy\": [10, -20, 30]}",
       Eigen::Quaterniond(Eigen::AngleAxisd(y, Eigen::Vector3d::UnitZ()) *
                          Eigen::AngleAxisd(p, Eigen::Vector3d::UnitY()) *
                          Eigen::AngleAxisd(r, Eigen::Vector3d::UnitX()))},
      {"{\"quaternion_wxyz\": [0.5, 0.5, -0.5, 0.5]}", q},
      // Unnormalised quaternions are normalised.
      {"{\"quaternion_wxyz\": [2, 2, -2, 2]}", q},
  };
  for (const Case& c : cases) {
    const std::string text =
        "{\"joints\": [{\"name\": \"root\"}, {\"name\": \"a\", \"parent\": "
        "\"root\", \"offset\": [1, 0, 0], \"rest_rotation\": " +
        c.form + "}]}";
    Skeleton skeleton;
    std::string error;
    ASSERT_TRUE(ParseSkeletonJson(text, kSource, &skeleton, &error)) << error;
    EXPECT_LT(QuaternionDistance(skeleton.joint(1).rest_rotation, c.expected),
              kUnitTolerance)
        << c.form;
  }
}

TEST(SkeletonJson, SyntaxErrorReportsLineAndColumn) {
  // Line 4 lacks a comma between two members.
  const std::string text =
      "{\n"
      "  \"joints\": [\n"
      "    {\"name\": \"root\"},\n"
      "    {\"name\": \"a\" \"parent\": \"root\"}\n"
      "  ]\n"
      "}\n";
  Skeleton skeleton;
  std::string error;
  EXPECT_FALSE(ParseSkeletonJson(text, kSource, &skeleton, &error));
  EXPECT_EQ(error.rfind("test.json:4:", 0), 0u) << error;
  EXPECT_NE(error.find("syntax error"), std::string::npos) << error;
  // The column points into the offending token "parent" (columns 18-25).
  const size_t colon = error.find(':', std::string("test.json:4:").size());
  const int column = std::stoi(error.substr(12, colon - 12));
  EXPECT_GE(column, 18) << error;
  EXPECT_LE(column, 26) << error;

  // An unterminated file: the error is on the last line.
  EXPECT_FALSE(
      ParseSkeletonJson("{\n\"joints\": [\n", kSource, &skeleton, &error));
  EXPECT_TRUE(error.rfind("test.json:2:", 0) == 0 ||
              error.rfind("test.json:3:", 0) == 0)
      << error;
  // First line.
  EXPECT_FALSE(
      ParseSkeletonJson("{\"joints\": ]}", kSource, &skeleton, &error));
  EXPECT_EQ(error.rfind("test.json:1:", 0), 0u) << error;
  // Empty text.
  EXPECT_FALSE(ParseSkeletonJson("", kSource, &skeleton, &error));
  EXPECT_EQ(error.rfind("test.json:1:", 0), 0u) << error;
}

TEST(SkeletonJson, NumberOverflowIsRejectedWithItsLine) {
  // 1e999 does not fit a double; the parser must say where it is.
  const std::string text =
      "{\"joints\": [\n"
      "  {\"name\": \"root\"},\n"
      "  {\"name\": \"a\", \"parent\": \"root\", \"offset\": [1, 2, 1e999]}\n"
      "]}\n";
  Skeleton skeleton;
  std::string error;
  EXPECT_FALSE(ParseSkeletonJson(text, kSource, &skeleton, &error));
  EXPECT_EQ(error.rfind("test.json:3:", 0), 0u) << error;
  EXPECT_NE(error.find("1e999"), std::string::npos) << error;
}

std::string WithJoint(const std::string& joint);

// Issue 19: NaN gave "JSON syntax error: [N'"; a 100 MB token was echoed
// whole (and parsed twice); garbage bytes raw.
TEST(SkeletonJson, SyntaxErrorsQuoteAShortPrintableExcerpt) {
  Skeleton skeleton;
  std::string error;
  const std::string nan_path = testing_io::WriteTestFile(
      "nan.json",
      "{\"joints\": [{\"name\": \"root\"}, {\"name\": \"a\", "
      "\"parent\": \"root\",\n \"offset\": [NaN, 0, 0]}]}\n");
  EXPECT_FALSE(LoadSkeletonJson(nan_path, &skeleton, &error));
  EXPECT_EQ(error.rfind(nan_path + ":2:", 0), 0u) << error;
  EXPECT_NE(error.find("invalid literal; last read: '\"offset\": [N'"),
            std::string::npos)
      << error;
  EXPECT_NE(error.find("NaN and Infinity are not JSON numbers"),
            std::string::npos)
      << error;
  const std::string long_token =
      "{\"joints\": [1" + std::string(2000000, '9') + "x\x01]}";
  EXPECT_FALSE(ParseSkeletonJson(long_token, kSource, &skeleton, &error));
  EXPECT_LT(error.size(), 250u) << error.substr(0, 400);
  EXPECT_NE(error.find("number overflow parsing '1999"), std::string::npos)
      << error.substr(0, 400);
  EXPECT_NE(error.find("...' (2000001 bytes)"), std::string::npos)
      << error.substr(0, 400);
  EXPECT_FALSE(
      ParseSkeletonJson("{\"joints\": \x01\xfe}", kSource, &skeleton, &error));
  // nlohmann writes the control byte as <U+0001>; nothing raw is left.
  EXPECT_NE(error.find("<U+0001>"), std::string::npos) << error;
  for (char c : error) EXPECT_GE(static_cast<unsigned char>(c), 0x20) << error;
}

// Issue 19: a directory read as an empty file ("unexpected end of input").
TEST(SkeletonJson, DirectoryIsNotAFile) {
  Skeleton skeleton;
  std::string error;
  const std::string dir = ::testing::TempDir();
  EXPECT_FALSE(LoadSkeletonJson(dir, &skeleton, &error));
  EXPECT_NE(error.find("is a directory, not a file"), std::string::npos)
      << error;
}

// Issue 19: unknown top-level keys were ignored, so a "unit" typo read
// metres as millimetres; "version": 4294967297 was accepted as 1.
TEST(SkeletonJson, UnknownFieldsAndIntegerOverflowAreErrors) {
  Skeleton skeleton;
  std::string error;
  const std::string typo = testing_io::WriteTestFile(
      "unit_typo.json",
      "{\"unit\": {\"length\": \"m\"}, \"joints\": [{\"name\": "
      "\"root\"}]}");
  EXPECT_FALSE(LoadSkeletonJson(typo, &skeleton, &error));
  EXPECT_EQ(error, typo +
                       ": /: unknown field 'unit' (expected format, version, "
                       "name, description, units, joints, comment)");
  EXPECT_FALSE(ParseSkeletonJson(
      "{\"units\": {\"lenght\": \"m\"}, \"joints\": [{\"name\": "
      "\"root\"}]}",
      kSource, &skeleton, &error));
  EXPECT_NE(error.find("/units: unknown field 'lenght'"), std::string::npos)
      << error;
  EXPECT_FALSE(ParseSkeletonJson(
      WithJoint("{\"name\": \"a\", \"parent\": \"root\", \"dofs\": "
                "[{\"axis\": [1, 0, 0], \"limits\": [0, 1], \"limit\": "
                "[0, 2]}]}"),
      kSource, &skeleton, &error));
  EXPECT_NE(error.find("/joints/1/dofs/0: unknown field 'limit'"),
            std::string::npos)
      << error;
  // (18446744073709551617 does not fit uint64: nlohmann reads a double,
  // "expected an integer".)
  for (const char* version : {"4294967297", "-4294967295"}) {
    EXPECT_FALSE(ParseSkeletonJson(std::string("{\"version\": ") + version +
                                       ", \"joints\": [{\"name\": "
                                       "\"root\"}]}",
                                   kSource, &skeleton, &error))
        << version;
    EXPECT_NE(error.find("/version: integer out of range"), std::string::npos)
        << error;
  }
}

// Issue 19: an axis [1e200, 1e200, 0] overflowed its norm and became the
// zero vector, exit 0.
TEST(SkeletonJson, HugeAxesAreNormalisedWithoutOverflow) {
  Skeleton skeleton;
  std::string error;
  ASSERT_TRUE(ParseSkeletonJson(
      WithJoint("{\"name\": \"a\", \"parent\": \"root\", "
                "\"rest_rotation\": {\"axis\": [0, 0, 1e300], \"angle\": 90}, "
                "\"dofs\": [{\"axis\": [1e200, 1e200, 0], \"limits\": [0, "
                "1]}]}"),
      kSource, &skeleton, &error))
      << error;
  const Eigen::Vector3d axis = skeleton.joint(1).dofs[0].axis;
  EXPECT_NEAR(axis.x(), M_SQRT1_2, kRoundTripTolerance);
  EXPECT_NEAR(axis.y(), M_SQRT1_2, kRoundTripTolerance);
  EXPECT_NEAR(skeleton.joint(1).rest_rotation.z(), M_SQRT1_2,
              kRoundTripTolerance);
}

// A valid skeleton with `joint` as the second joint.
std::string WithJoint(const std::string& joint) {
  return "{\"joints\": [{\"name\": \"root\"}, " + joint + "]}";
}

struct BadCase {
  std::string text;
  std::vector<std::string> parts;  // Each must appear in the message.
};

TEST(SkeletonJson, MalformedContentNamesSourceAndPath) {
  const std::string dof = "{\"axis\": [1, 0, 0], \"limits\": [-10, 10]}";
  const std::vector<BadCase> cases = {
      // Top level.
      {"[1, 2]", {"/: expected a JSON object"}},
      {"{}", {"/: missing field 'joints'"}},
      {"{\"joints\": []}", {"/joints", "non-empty"}},
      {"{\"joints\": {}}", {"/joints", "array"}},
      {"{\"format\": \"ceres_ik/pose\", \"joints\": [{\"name\": \"r\"}]}",
       {"/format", "ceres_ik/skeleton"}},
      {"{\"version\": 2, \"joints\": [{\"name\": \"r\"}]}",
       {"/version", "unsupported version 2"}},
      {"{\"version\": \"1\", \"joints\": [{\"name\": \"r\"}]}",
       {"/version", "integer"}},
      {"{\"name\": 5, \"joints\": [{\"name\": \"r\"}]}",
       {"/name", "expected a string"}},
      // Units.
      {"{\"units\": \"mm\", \"joints\": [{\"name\": \"r\"}]}",
       {"/units", "object"}},
      {"{\"units\": {\"length\": \"km\"}, \"joints\": [{\"name\": \"r\"}]}",
       {"/units/length", "unknown length unit 'km'"}},
      {"{\"units\": {\"angle\": \"grad\"}, \"joints\": [{\"name\": \"r\"}]}",
       {"/units/angle", "unknown angle unit 'grad'"}},
      {"{\"units\": {\"length\": 1}, \"joints\": [{\"name\": \"r\"}]}",
       {"/units/length", "expected a string"}},
      // Missing fields and wrong types in a joint.
      {WithJoint("5"), {"/joints/1", "expected a JSON object"}},
      {WithJoint("{\"parent\": \"root\"}"),
       {"/joints/1", "missing field 'name'"}},
      {WithJoint("{\"name\": 3, \"parent\": \"root\"}"),
       {"/joints/1/name", "expected a string"}},
      {WithJoint("{\"name\": \"\", \"parent\": \"root\"}"),
       {"/joints/1/name", "empty"}},
      {WithJoint("{\"name\": \"a\", \"parent\": 0}"),
       {"/joints/1/parent", "joint name or null"}},
      {WithJoint("{\"name\": \"a\", \"parent\": \"\"}"),
       {"/joints/1/parent", "null"}},
      {WithJoint("{\"name\": \"a\", \"parent\": \"root\", \"offset\": \"1\"}"),
       {"/joints/1/offset", "3 numbers"}},
      {WithJoint("{\"name\": \"a\", \"parent\": \"root\", \"offset\": [1, 2]}"),
       {"/joints/1/offset", "3 numbers"}},
      {WithJoint("{\"name\": \"a\", \"parent\": \"root\", \"offset\": [1, "
                 "\"2\", 3]}"),
       {"/joints/1/offset/1", "expected a number"}},
      {WithJoint("{\"name\": \"a\", \"parent\": \"root\", \"dofs\": {}}"),
       {"/joints/1/dofs", "expected an array"}},
      {WithJoint("{\"name\": \"a\", \"parent\": \"root\", \"dofs\": [" + dof +
                 "," + dof + "," + dof + "," + dof + "]}"),
       {"/joints/1/dofs", "more than 3"}},
      {WithJoint("{\"name\": \"a\", \"parent\": \"root\", \"dofs\": "
                 "[{\"limits\": [0, 1]}]}"),
       {"/joints/1/dofs/0", "missing field 'axis'"}},
      {WithJoint("{\"name\": \"a\", \"parent\": \"root\", \"dofs\": "
                 "[{\"axis\": [1, 0, 0]}]}"),
       {"/joints/1/dofs/0", "missing field 'limits'"}},
      {WithJoint("{\"name\": \"a\", \"parent\": \"root\", \"dofs\": "
                 "[{\"axis\": [0, 0, 0], \"limits\": [0, 1]}]}"),
       {"/joints/1/dofs/0/axis", "zero"}},
      {WithJoint("{\"name\": \"a\", \"parent\": \"root\", \"dofs\": "
                 "[{\"axis\": [1, 0, 0], \"limits\": [0, 1, 2]}]}"),
       {"/joints/1/dofs/0/limits", "2 numbers"}},
      {WithJoint("{\"name\": \"a\", \"parent\": \"root\", \"dofs\": "
                 "[{\"axis\": [1, 0, 0], \"limits\": [5, 1]}]}"),
       {"/joints/1/dofs/0/limits", "lower limit > upper limit"}},
      {WithJoint("{\"name\": \"a\", \"parent\": \"root\", \"dofs\": "
                 "[{\"name\": 1, \"axis\": [1, 0, 0], \"limits\": [0, 1]}]}"),
       {"/joints/1/dofs/0/name", "expected a string"}},
      // Unknown fields.
      {WithJoint("{\"name\": \"a\", \"parent\": \"root\", \"offest\": [1, 0, "
                 "0]}"),
       {"/joints/1", "unknown field 'offest'"}},
      // Rest rotation forms.
      {WithJoint("{\"name\": \"a\", \"parent\": \"root\", \"rest_rotation\": "
                 "[1, 0, 0, 0]}"),
       {"/joints/1/rest_rotation", "expected a JSON object"}},
      {WithJoint("{\"name\": \"a\", \"parent\": \"root\", \"rest_rotation\": "
                 "{}}"),
       {"/joints/1/rest_rotation", "exactly one"}},
      {WithJoint("{\"name\": \"a\", \"parent\": \"root\", \"rest_rotation\": "
                 "{\"rpy\": [0, 0, 0], \"quaternion_wxyz\": [1, 0, 0, 0]}}"),
       {"/joints/1/rest_rotation", "exactly one"}},
      {WithJoint("{\"name\": \"a\", \"parent\": \"root\", \"rest_rotation\": "
                 "{\"euler\": [0, 0, 0]}}"),
       {"/joints/1/rest_rotation", "unknown rest rotation form"}},
      {WithJoint("{\"name\": \"a\", \"parent\": \"root\", \"rest_rotation\": "
                 "{\"axis\": [0, 0, 1]}}"),
       {"/joints/1/rest_rotation", "missing field 'angle'"}},
      {WithJoint("{\"name\": \"a\", \"parent\": \"root\", \"rest_rotation\": "
                 "{\"axis\": [0, 0, 0], \"angle\": 10}}"),
       {"/joints/1/rest_rotation/axis", "zero"}},
      {WithJoint("{\"name\": \"a\", \"parent\": \"root\", \"rest_rotation\": "
                 "{\"rpy\": [0, 0]}}"),
       {"/joints/1/rest_rotation/rpy", "3 numbers"}},
      {WithJoint("{\"name\": \"a\", \"parent\": \"root\", \"rest_rotation\": "
                 "{\"quaternion_wxyz\": [1, 0, 0]}}"),
       {"/joints/1/rest_rotation/quaternion_wxyz", "4 numbers"}},
      {WithJoint("{\"name\": \"a\", \"parent\": \"root\", \"rest_rotation\": "
                 "{\"quaternion_wxyz\": [0, 0, 0, 0]}}"),
       {"/joints/1/rest_rotation/quaternion_wxyz", "zero quaternion"}},
      // Skeleton::Create's rules, reported with the source.
      {WithJoint("{\"name\": \"root\", \"parent\": \"root\"}"),
       {"joint 'root'", "duplicate"}},
      {WithJoint("{\"name\": \"a\", \"parent\": \"hip\"}"),
       {"joint 'a'", "'parent'", "unknown joint 'hip'"}},
      {WithJoint("{\"name\": \"a\"}"), {"several root"}},
      {"{\"joints\": [{\"name\": \"root\", \"dofs\": [" + dof + "]}]}",
       {"joint 'root'", "'dofs'"}},
      {"{\"joints\": [{\"name\": \"root\", \"offset\": [0, 1, 0]}]}",
       {"joint 'root'", "'offset'"}},
      {WithJoint("{\"name\": \"a\", \"parent\": \"root\", \"dofs\": "
                 "[{\"axis\": [1, 0, 0], \"limits\": [-180, 181]}]}"),
       {"joint 'a'", "'limits'", "wider"}},
  };
  for (const BadCase& c : cases) {
    Skeleton skeleton;
    std::string error;
    EXPECT_FALSE(ParseSkeletonJson(c.text, kSource, &skeleton, &error))
        << c.text;
    EXPECT_EQ(error.rfind(std::string(kSource) + ":", 0), 0u)
        << "'" << error << "' does not start with the source";
    for (const std::string& part : c.parts) {
      EXPECT_NE(error.find(part), std::string::npos)
          << "'" << error << "' lacks '" << part << "' for " << c.text;
    }
  }
}

TEST(SkeletonJson, CommentFieldIsAccepted) {
  Skeleton skeleton;
  std::string error;
  EXPECT_TRUE(ParseSkeletonJson(
      WithJoint("{\"name\": \"a\", \"parent\": \"root\", \"comment\": \"x\"}"),
      kSource, &skeleton, &error))
      << error;
}

// Parses, and if that succeeds checks the result is a usable skeleton; if
// not, that the message names the source.
void ExpectNoCrash(const std::string& text) {
  Skeleton skeleton;
  std::string error;
  if (ParseSkeletonJson(text, "fuzz", &skeleton, &error)) {
    ASSERT_GE(skeleton.num_joints(), 1);
    ASSERT_EQ(skeleton.parent(Skeleton::kRoot), -1);
    Pose pose = Pose::Zero(skeleton);
    for (const Eigen::Vector3d& x : JointPositions(skeleton, pose)) {
      ASSERT_TRUE(x.allFinite());
    }
  } else {
    ASSERT_EQ(error.rfind("fuzz", 0), 0u) << error;
  }
}

TEST(SkeletonJson, TruncatedPrefixesDoNotCrash) {
  const std::string text = ReadText(ProjectDataPath("hand.json"));
  ASSERT_GT(text.size(), 100u);
  // Only prefixes that contain the closing brace parse.
  const size_t complete = text.find_last_of('}') + 1;
  for (size_t n = 0; n < text.size(); ++n) {
    ExpectNoCrash(text.substr(0, n));
    Skeleton skeleton;
    std::string error;
    EXPECT_EQ(ParseSkeletonJson(text.substr(0, n), "fuzz", &skeleton, &error),
              n >= complete)
        << n;
  }
}

TEST(SkeletonJson, RandomByteFlipsDoNotCrash) {
  constexpr int kMutations = 3000;
  const std::string original = ReadText(ProjectDataPath("body.json"));
  Random random(2024);
  int accepted = 0;
  for (int m = 0; m < kMutations; ++m) {
    std::string text = original;
    const int flips = 1 + static_cast<int>(random.Next() % 3);
    for (int f = 0; f < flips; ++f) {
      const size_t at = random.Next() % text.size();
      // Half random bytes, half characters that matter to JSON.
      static const char kJsonChars[] = "{}[]\",:-.0123456789eE \n";
      text[at] = random.Uniform() < 0.5
                     ? static_cast<char>(random.Next() & 0xFF)
                     : kJsonChars[random.Next() % (sizeof(kJsonChars) - 1)];
    }
    ExpectNoCrash(text);
    Skeleton skeleton;
    std::string error;
    accepted += ParseSkeletonJson(text, "fuzz", &skeleton, &error);
  }
  // Flips inside comments, names or digits still give valid files.
  EXPECT_GT(accepted, 0);
  EXPECT_LT(accepted, kMutations);
}

}  // namespace
}  // namespace ceres_ik
