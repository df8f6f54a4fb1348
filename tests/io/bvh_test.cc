#include "ceres_ik/io/bvh.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "ceres_ik/forward_kinematics.h"
#include "ceres_ik/io/skeleton_json.h"
#include "ceres_ik/synthetic.h"
#include "fuzz_util.h"
#include "gtest/gtest.h"
#include "tests/temp_file.h"
#include "tests/test_data.h"
#include "tests/test_skeletons.h"

namespace ceres_ik {
namespace {

// Positions agree to round-off: a few hundred mm times a few 1e-16 relative
// per rotation, over chains of a dozen rotations.
constexpr double kFkToleranceMm = 1e-9;

// A BVH hierarchy written by the test, with an FK computed here directly
// from the BVH definition (world_T_j = world_T_p * T(OFFSET) * R(c1) R(c2)..)
// without the library's skeleton model.
struct TestNode {
  std::string name;  // For End Sites: the name the importer must give.
  int parent = -1;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  std::vector<std::string> channels;
  bool end_site = false;
};

std::vector<TestNode> TestHierarchy() {
  std::vector<TestNode> n(11);
  n[0] = {"Hips",
          -1,
          {1, 2, 3},
          {"Xposition", "Yposition", "Zposition", "Zrotation", "Yrotation",
           "Xrotation"}};
  n[1] = {"Spine", 0, {0, 10, 0}, {"Zrotation", "Xrotation", "Yrotation"}};
  n[2] = {"Head", 1, {0, 20, 1}, {"Xrotation", "Zrotation", "Yrotation"}};
  n[3] = {"Head_end", 2, {0, 5, 0}, {}, true};
  n[4] = {"LeftLeg", 0, {5, -3, 0}, {"Yrotation"}};
  n[5] = {"LeftKnee", 4, {0, -40, 2}, {}};
  n[6] = {"LeftFoot", 5, {0, -40, 0}, {"Xrotation", "Yrotation"}};
  n[7] = {"LeftFoot_end", 6, {0, 0, 10}, {}, true};
  n[8] = {"RightLeg", 0, {-5, -3, 0}, {"Xrotation", "Zrotation"}};
  n[9] = {"RightLeg_end", 8, {0, -80, 0}, {}, true};
  n[10] = {"RightLeg_end2", 8, {0, -80, 5}, {}, true};
  return n;
}

std::string Num(double v) {
  char buffer[40];
  std::snprintf(buffer, sizeof(buffer), "%.17g", v);
  return buffer;
}

void WriteNode(const std::vector<TestNode>& nodes, int i, int depth,
               std::string* out) {
  const std::string indent(2 * depth, ' ');
  const TestNode& node = nodes[i];
  if (node.end_site) {
    *out += indent + "End Site\n" + indent + "{\n";
  } else {
    *out += indent + (i == 0 ? "ROOT " : "JOINT ") + node.name + "\n" + indent +
            "{\n";
  }
  *out += indent + "  OFFSET " + Num(node.offset.x()) + " " +
          Num(node.offset.y()) + " " + Num(node.offset.z()) + "\n";
  if (!node.end_site) {
    *out += indent + "  CHANNELS " + std::to_string(node.channels.size());
    for (const std::string& c : node.channels) *out += " " + c;
    *out += "\n";
  }
  for (int c = 0; c < static_cast<int>(nodes.size()); ++c) {
    if (nodes[c].parent == i) WriteNode(nodes, c, depth + 1, out);
  }
  *out += indent + "}\n";
}

int NumChannels(const std::vector<TestNode>& nodes) {
  int n = 0;
  for (const TestNode& node : nodes) n += node.channels.size();
  return n;
}

// Channel values in hierarchy (depth-first) order, which for TestHierarchy
// is the order the file lists the joints.
std::vector<int> DepthFirst(const std::vector<TestNode>& nodes, int i) {
  std::vector<int> order = {i};
  for (int c = 0; c < static_cast<int>(nodes.size()); ++c) {
    if (nodes[c].parent == i) {
      std::vector<int> sub = DepthFirst(nodes, c);
      order.insert(order.end(), sub.begin(), sub.end());
    }
  }
  return order;
}

std::string BvhText(const std::vector<TestNode>& nodes,
                    const std::vector<std::vector<double>>& frames) {
  std::string text = "HIERARCHY\n";
  WriteNode(nodes, 0, 0, &text);
  text += "MOTION\nFrames: " + std::to_string(frames.size()) +
          "\nFrame Time: 0.0083333\n";
  for (const std::vector<double>& values : frames) {
    for (size_t k = 0; k < values.size(); ++k) {
      text += (k ? " " : "") + Num(values[k]);
    }
    text += "\n";
  }
  return text;
}

std::vector<std::vector<double>> RandomFrames(const std::vector<TestNode>& n,
                                              int num_frames, uint64_t seed) {
  Random random(seed);
  std::vector<std::vector<double>> frames(num_frames);
  for (auto& values : frames) {
    for (int i : DepthFirst(n, 0)) {
      for (const std::string& c : n[i].channels) {
        values.push_back(c.find("position") != std::string::npos
                             ? random.Uniform(-100, 100)
                             : random.Uniform(-200, 200));
      }
    }
  }
  return frames;
}

// World positions of every node by the BVH definition.
std::map<std::string, Eigen::Vector3d> BvhFk(const std::vector<TestNode>& n,
                                             const std::vector<double>& values,
                                             double mm_per_unit) {
  std::map<int, Eigen::Isometry3d> world_T;
  std::map<std::string, Eigen::Vector3d> positions;
  size_t v = 0;
  for (int i : DepthFirst(n, 0)) {
    Eigen::Isometry3d local = Eigen::Isometry3d::Identity();
    Eigen::Vector3d translation = n[i].offset;
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
    for (const std::string& c : n[i].channels) {
      const int axis = c[0] - 'X';
      const double value = values[v++];
      if (c.find("position") != std::string::npos) {
        translation[axis] += value;
      } else {
        rotation = rotation * Eigen::AngleAxisd(value * M_PI / 180.0,
                                                Eigen::Vector3d::Unit(axis))
                                  .matrix();
      }
    }
    local.translation() = translation * mm_per_unit;
    local.linear() = rotation;
    world_T[i] = n[i].parent < 0 ? local : world_T[n[i].parent] * local;
    positions[n[i].name] = world_T[i].translation();
  }
  return positions;
}

double MaxFkDifference(const Skeleton& a, const Pose& pose_a, const Skeleton& b,
                       const Pose& pose_b,
                       const std::map<std::string, std::string>& rename = {}) {
  const std::vector<Eigen::Vector3d> pa = JointPositions(a, pose_a);
  const std::vector<Eigen::Vector3d> pb = JointPositions(b, pose_b);
  double worst = 0.0;
  for (int j = 0; j < a.num_joints(); ++j) {
    std::string name = a.joint(j).name;
    auto it = rename.find(name);
    if (it != rename.end()) name = it->second;
    const int k = b.FindJoint(name);
    EXPECT_GE(k, 0) << "joint " << name << " missing after the round trip";
    if (k < 0) continue;
    worst = std::max(worst, (pa[j] - pb[k]).norm());
  }
  return worst;
}

TEST(BvhImport, StructureNamesAndLimits) {
  const std::vector<TestNode> nodes = TestHierarchy();
  Skeleton skeleton;
  BvhMotion motion;
  std::string error;
  ASSERT_TRUE(ParseBvh(BvhText(nodes, RandomFrames(nodes, 2, 1)), "test.bvh",
                       BvhImportOptions(), &skeleton, &motion, &error))
      << error;
  EXPECT_EQ(skeleton.num_joints(), 11);
  EXPECT_EQ(skeleton.name(), "Hips");
  // 3 + 3 + 1 + 0 + 2 + 2 rotation channels below the root.
  EXPECT_EQ(skeleton.num_dofs(), 11);
  for (const TestNode& node : nodes) {
    EXPECT_GE(skeleton.FindJoint(node.name), 0) << node.name;
  }
  const int spine = skeleton.FindJoint("Spine");
  ASSERT_EQ(skeleton.num_dofs_of(spine), 3);
  EXPECT_EQ(skeleton.DofName(skeleton.first_dof(spine)), "Spine.Zrotation");
  EXPECT_EQ(skeleton.joint(spine).dofs[1].axis, Eigen::Vector3d::UnitX());
  for (int i = 0; i < skeleton.num_dofs(); ++i) {
    EXPECT_EQ(skeleton.dof(i).lower, -M_PI);
    EXPECT_EQ(skeleton.dof(i).upper, M_PI);
  }
  EXPECT_TRUE(skeleton.joint(0).dofs.empty());
  EXPECT_EQ(skeleton.joint(0).offset, Eigen::Vector3d::Zero());
  EXPECT_EQ(motion.poses.size(), 2u);
  EXPECT_DOUBLE_EQ(motion.frame_time_s, 0.0083333);
  for (const Pose& pose : motion.poses) {
    EXPECT_TRUE(pose.IsValidFor(skeleton));
    for (double a : pose.angles) {
      EXPECT_LE(std::abs(a), M_PI);  // Wrapped into the default limits.
    }
  }
}

TEST(BvhImport, FkMatchesTheFilesOwnFk) {
  const std::vector<TestNode> nodes = TestHierarchy();
  const auto frames = RandomFrames(nodes, 20, 7);
  for (double mm_per_unit : {1.0, 10.0}) {
    BvhImportOptions options;
    options.mm_per_unit = mm_per_unit;
    Skeleton skeleton;
    BvhMotion motion;
    std::string error;
    ASSERT_TRUE(ParseBvh(BvhText(nodes, frames), "test.bvh", options, &skeleton,
                         &motion, &error))
        << error;
    ASSERT_EQ(motion.poses.size(), frames.size());
    for (size_t f = 0; f < frames.size(); ++f) {
      const auto expected = BvhFk(nodes, frames[f], mm_per_unit);
      const std::vector<Eigen::Vector3d> actual =
          JointPositions(skeleton, motion.poses[f]);
      for (const auto& [name, position] : expected) {
        const int j = skeleton.FindJoint(name);
        ASSERT_GE(j, 0) << name;
        EXPECT_LT((actual[j] - position).norm(), kFkToleranceMm * mm_per_unit)
            << "frame " << f << " joint " << name;
      }
    }
  }
}

TEST(BvhImport, RejectsPositionChannelBelowRoot) {
  const std::string text =
      "HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n CHANNELS 3 Xrotation Yrotation "
      "Zrotation\n JOINT b\n {\n  OFFSET 0 1 0\n  CHANNELS 4 Xposition "
      "Zrotation Xrotation Yrotation\n  End Site\n  {\n   OFFSET 0 1 0\n  "
      "}\n }\n}\nMOTION\nFrames: 0\nFrame Time: 0.1\n";
  Skeleton skeleton;
  std::string error;
  EXPECT_FALSE(ParseBvh(text, "pos.bvh", BvhImportOptions(), &skeleton, nullptr,
                        &error));
  EXPECT_NE(error.find("pos.bvh:9:"), std::string::npos) << error;
  EXPECT_NE(error.find("Xposition"), std::string::npos) << error;
  EXPECT_NE(error.find("only the ROOT may translate"), std::string::npos)
      << error;
}

TEST(BvhImport, ErrorsNameFileAndLine) {
  const std::vector<TestNode> nodes = TestHierarchy();
  const std::string valid = BvhText(nodes, RandomFrames(nodes, 2, 3));
  struct Case {
    std::string text;
    std::string expected;  // Substring of the error.
  };
  std::vector<Case> cases = {
      {"", "expected 'HIERARCHY'"},
      {"HIERARCHY\nROOT r\n{\n OFFSET 0 0 x\n}\n",
       "t.bvh:4: expected a finite"},
      {"HIERARCHY\nROOT r\n{\n CHANNELS 0\n}\n",
       "t.bvh:5: joint 'r' has no "
       "OFFSET"},
      {"HIERARCHY\nROOT r\n{\n OFFSET 0 0 0\n CHANNELS 1 Wrotation\n}\n",
       "t.bvh:5: expected a channel name"},
      {"HIERARCHY\nROOT r\n{\n OFFSET 0 0 0\n", "missing '}'"},
      {"HIERARCHY\nROOT r\n{\n OFFSET 0 0 0\n CHANNELS 2 Xrotation Xrotation\n"
       "}\n",
       "duplicate channel"},
      {"HIERARCHY\nROOT r\n{\n OFFSET 0 0 0\n JOINT a\n {\n OFFSET 1 0 0\n }\n"
       " JOINT a\n {\n OFFSET 1 0 0\n }\n}\n",
       "t.bvh:9: duplicate joint name 'a'"},
      {"HIERARCHY\nROOT r\n{\n OFFSET 0 0 0\n CHANNELS 1 Xrotation\n}\nMOTION\n"
       "Frames: 2\nFrame Time: 0.1\n1\n",
       "t.bvh:8: 'Frames: 2' but the file has values for only 1"},
      {"HIERARCHY\nROOT r\n{\n OFFSET 0 0 0\n CHANNELS 1 Xrotation\n}\nMOTION\n"
       "Frames: 1\nFrame Time: 0.1\n1 2\n",
       "t.bvh:10: more values than"},
      {"HIERARCHY\nROOT r\n{\n OFFSET 0 0 0\n CHANNELS 1 Xrotation\n}\nMOTION\n"
       "Frames: 1\nFrame Time: 0.1\nnan\n",
       "t.bvh:10: expected a finite number in frame 0"},
      {"HIERARCHY\nROOT r\n{\n OFFSET 0 0 0\n}\nROOT s\n{\n OFFSET 0 0 0\n}\n",
       "t.bvh:6: a second ROOT"},
  };
  for (const Case& c : cases) {
    Skeleton skeleton;
    BvhMotion motion;
    std::string error;
    EXPECT_FALSE(ParseBvh(c.text, "t.bvh", BvhImportOptions(), &skeleton,
                          &motion, &error))
        << c.text;
    EXPECT_NE(error.find(c.expected), std::string::npos)
        << "error: " << error << "\nexpected: " << c.expected;
  }
  std::string error;
  Skeleton skeleton;
  EXPECT_FALSE(LoadBvh("/nonexistent/x.bvh", BvhImportOptions(), &skeleton,
                       nullptr, &error));
  EXPECT_NE(error.find("/nonexistent/x.bvh"), std::string::npos);
  EXPECT_TRUE(
      ParseBvh(valid, "t.bvh", BvhImportOptions(), &skeleton, nullptr, &error))
      << error;
}

// Issue 19: a 69-byte file without channels and 'Frames: 30000000' reserved
// 30 M poses (length_error / bad_alloc, 2.8 GB first).
TEST(BvhImport, NoChannelsAndHugeFrameCountIsAnError) {
  for (const char* frames : {"30000000", "999999999999999999"}) {
    const std::string path = testing_io::WriteTestFile(
        "no_channels.bvh",
        std::string("HIERARCHY\nROOT r\n{\n OFFSET 0 0 0\n}\nMOTION\n"
                    "Frames: ") +
            frames + "\nFrame Time: 0.1\n");
    Skeleton skeleton;
    BvhMotion motion;
    std::string error;
    EXPECT_FALSE(LoadBvh(path, BvhImportOptions(), &skeleton, &motion, &error));
    EXPECT_NE(error.find(path + ":7: 'Frames: "), std::string::npos) << error;
    EXPECT_NE(error.find("has no channels"), std::string::npos) << error;
    // --skeleton=x.bvh reads the hierarchy and the motion too.
    EXPECT_FALSE(LoadBvh(path, BvhImportOptions(), &skeleton, nullptr, &error));
  }
  // Frames without values, one empty line each, still read.
  Skeleton skeleton;
  BvhMotion motion;
  std::string error;
  ASSERT_TRUE(
      ParseBvh("HIERARCHY\nROOT r\n{\n OFFSET 0 0 0\n}\nMOTION\nFrames: 2\n"
               "Frame Time: 0.1\n\n\n",
               "t.bvh", BvhImportOptions(), &skeleton, &motion, &error))
      << error;
  EXPECT_EQ(motion.poses.size(), 2u);
}

// Issue 19: OFFSET 1e308 plus Xposition 1e308 overflowed to inf and
// ik_tool --motion aborted on Check failed: pose.IsValidFor(skeleton).
TEST(BvhImport, HugeRootPositionIsAnErrorWithItsLine) {
  const std::string path = testing_io::WriteTestFile(
      "huge_root.bvh",
      "HIERARCHY\nROOT r\n{\n OFFSET 1e308 0 0\n CHANNELS 3 Xposition "
      "Yposition Zposition\n JOINT a\n {\n  OFFSET 1 0 0\n  CHANNELS 1 "
      "Xrotation\n  End Site\n  {\n   OFFSET 1 0 0\n  }\n }\n}\nMOTION\n"
      "Frames: 2\nFrame Time: 0.1\n0 0 0 0\n1e308 0 0 0\n");
  Skeleton skeleton;
  BvhMotion motion;
  std::string error;
  EXPECT_FALSE(LoadBvh(path, BvhImportOptions(), &skeleton, &motion, &error));
  EXPECT_NE(error.find(path + ":19: frame 0: the root position"),
            std::string::npos)
      << error;
  EXPECT_NE(error.find("out of range"), std::string::npos) << error;
}

// Issue 19: a 1 MB token was echoed whole, garbage bytes raw.
TEST(BvhImport, ErrorsQuoteAShortPrintableExcerpt) {
  const std::string token = "\x01\xff" + std::string(1000000, '7') + "x";
  const std::string path = testing_io::WriteTestFile(
      "long_token.bvh", "HIERARCHY\nROOT r\n{\n OFFSET 0 0 " + token + "\n}\n");
  Skeleton skeleton;
  std::string error;
  EXPECT_FALSE(LoadBvh(path, BvhImportOptions(), &skeleton, nullptr, &error));
  EXPECT_LT(error.size(), path.size() + 200) << error.substr(0, 300);
  EXPECT_NE(error.find("found '\\x01\\xff777"), std::string::npos) << error;
  EXPECT_NE(error.find("...' (1000003 bytes)"), std::string::npos) << error;
}

TEST(BvhImport, LimitsFileOverridesTheFullCircle) {
  const std::string limits_path =
      ::testing::TempDir() + "/ceres_ik_bvh_limits.json";
  {
    std::ofstream out(limits_path);
    out << R"({"units": {"angle": "deg"},
               "limits": {"Spine": [-30, 30], "Spine.Xrotation": [-10, 45]}})";
  }
  const std::vector<TestNode> nodes = TestHierarchy();
  BvhImportOptions options;
  options.limits_path = limits_path;
  Skeleton skeleton;
  std::string error;
  ASSERT_TRUE(ParseBvh(BvhText(nodes, {}), "t.bvh", options, &skeleton, nullptr,
                       &error))
      << error;
  const int spine = skeleton.first_dof(skeleton.FindJoint("Spine"));
  EXPECT_DOUBLE_EQ(skeleton.dof(spine).lower, -30 * M_PI / 180);
  EXPECT_DOUBLE_EQ(skeleton.dof(spine + 1).lower, -10 * M_PI / 180);
  EXPECT_DOUBLE_EQ(skeleton.dof(spine + 1).upper, 45 * M_PI / 180);
  EXPECT_DOUBLE_EQ(skeleton.dof(spine + 2).upper, 30 * M_PI / 180);
  const int head = skeleton.first_dof(skeleton.FindJoint("Head"));
  EXPECT_EQ(skeleton.dof(head).upper, M_PI);
  std::remove(limits_path.c_str());
}

TEST(BvhRoundTrip, ImportExportImportKeepsJointsDofsAndFk) {
  const std::vector<TestNode> nodes = TestHierarchy();
  const auto frames = RandomFrames(nodes, 30, 11);
  Skeleton first;
  BvhMotion motion;
  std::string error;
  ASSERT_TRUE(ParseBvh(BvhText(nodes, frames), "t.bvh", BvhImportOptions(),
                       &first, &motion, &error))
      << error;
  const std::string path = ::testing::TempDir() + "/ceres_ik_roundtrip.bvh";
  ASSERT_TRUE(WriteBvh(first, motion.poses, motion.frame_time_s, path, &error))
      << error;
  Skeleton second;
  BvhMotion motion2;
  ASSERT_TRUE(LoadBvh(path, BvhImportOptions(), &second, &motion2, &error))
      << error;
  std::remove(path.c_str());
  EXPECT_EQ(second.num_joints(), first.num_joints());
  EXPECT_EQ(second.num_dofs(), first.num_dofs());
  for (int i = 0; i < first.num_dofs(); ++i) {
    EXPECT_EQ(second.DofName(i), first.DofName(i));
  }
  EXPECT_DOUBLE_EQ(motion2.frame_time_s, motion.frame_time_s);
  ASSERT_EQ(motion2.poses.size(), motion.poses.size());
  double worst = 0.0;
  for (size_t f = 0; f < motion.poses.size(); ++f) {
    worst = std::max(worst, MaxFkDifference(first, motion.poses[f], second,
                                            motion2.poses[f]));
  }
  EXPECT_LT(worst, kFkToleranceMm);
  std::printf(
      "BVH round trip (BVH skeleton): %zu frames, max FK diff %.3g mm\n",
      motion.poses.size(), worst);
}

// A skeleton BVH cannot hold directly: rest rotations, oblique axes, a
// 0-DOF inner joint with a rest rotation, a leaf with DOF.
Skeleton GeneralSkeleton() {
  std::vector<JointSpec> joints(6);
  joints[0].name = "base";
  joints[1] = {
      "a",
      "base",
      {10, 20, 30},
      Eigen::Quaterniond(
          Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized())),
      {{"flex", {0.3, -0.4, 0.866}, -2.0, 2.5}, {"abd", {1, 0, 0}, -1.0, 1.0}}};
  joints[2] = {
      "b",
      "a",
      {0, 100, 0},
      Eigen::Quaterniond(Eigen::AngleAxisd(-1.2, Eigen::Vector3d::UnitZ())),
      {}};
  joints[3] = {"c",
               "b",
               {5, 80, -3},
               Eigen::Quaterniond::Identity(),
               {{"x", {1, 0, 0}, -3, 3},
                {"y", {0, -1, 0}, -3, 3},
                {"z", {0, 0, 1}, -3, 3}}};
  joints[4] = {"tip", "c", {0, 50, 0}, Eigen::Quaterniond::Identity(), {}};
  joints[5] = {"side",
               "a",
               {30, 0, 0},
               Eigen::Quaterniond::Identity(),
               {{"s", {0, 1, 1}, -1, 1}}};
  return CreateTestSkeleton(joints, "general");
}

void RoundTripRandomPoses(const Skeleton& skeleton, int num_poses,
                          uint64_t seed, double mm_per_unit) {
  Random random(seed);
  std::vector<Pose> poses;
  RandomPoseOptions pose_options;
  for (int i = 0; i < num_poses; ++i) {
    poses.push_back(RandomPose(skeleton, pose_options, &random));
  }
  // Gimbal-lock poses for the Euler conversion: 90 degrees about x.
  Pose locked = Pose::Zero(skeleton);
  locked.world_R_root = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX());
  poses.push_back(locked);
  BvhExportOptions export_options;
  export_options.mm_per_unit = mm_per_unit;
  std::string text, error;
  ASSERT_TRUE(
      FormatBvh(skeleton, poses, 1.0 / 30, export_options, &text, &error))
      << error;
  BvhImportOptions import_options;
  import_options.mm_per_unit = mm_per_unit;
  Skeleton imported;
  BvhMotion motion;
  ASSERT_TRUE(
      ParseBvh(text, "export.bvh", import_options, &imported, &motion, &error))
      << error;
  // Leaves without DOF come back as "<parent>_end".
  std::map<std::string, std::string> rename;
  for (int j = 1; j < skeleton.num_joints(); ++j) {
    if (skeleton.IsEndEffector(j) && skeleton.num_dofs_of(j) == 0) {
      rename[skeleton.joint(j).name] =
          skeleton.joint(skeleton.parent(j)).name + "_end";
    }
  }
  ASSERT_EQ(motion.poses.size(), poses.size());
  double worst = 0.0;
  for (size_t f = 0; f < poses.size(); ++f) {
    worst = std::max(worst, MaxFkDifference(skeleton, poses[f], imported,
                                            motion.poses[f], rename));
  }
  EXPECT_LT(worst, kFkToleranceMm) << skeleton.name();
  std::printf(
      "BVH round trip (%s, %d joints): %zu poses, max FK diff %.3g mm\n",
      skeleton.name().c_str(), skeleton.num_joints(), poses.size(), worst);
}

TEST(BvhRoundTrip, GeneralSkeletonThroughEulerChannels) {
  RoundTripRandomPoses(GeneralSkeleton(), 50, 5, 1.0);
  RoundTripRandomPoses(GeneralSkeleton(), 10, 6, 10.0);
}

TEST(BvhRoundTrip, ProjectHandAndBodySkeletons) {
  for (const char* file : {"hand.json", "body.json"}) {
    Skeleton skeleton;
    std::string error;
    ASSERT_TRUE(LoadSkeletonJson(ProjectDataPath(file), &skeleton, &error))
        << error;
    RoundTripRandomPoses(skeleton, 30, 9, 1.0);
  }
}

// The frame lines of an exported BVH as numbers.
std::vector<std::vector<double>> MotionValues(const std::string& text) {
  std::vector<std::vector<double>> rows;
  std::istringstream in(text.substr(text.find("Frame Time:")));
  std::string line;
  std::getline(in, line);  // "Frame Time: ..."
  while (std::getline(in, line)) {
    std::istringstream values(line);
    std::vector<double> row;
    for (double v; values >> v;) row.push_back(v);
    if (!row.empty()) rows.push_back(row);
  }
  return rows;
}

// Largest change of columns [first, end) between consecutive rows (deg).
double LargestStep(const std::vector<std::vector<double>>& rows, int first,
                   int end) {
  double largest = 0.0;
  for (size_t f = 1; f < rows.size(); ++f) {
    for (int c = first; c < end; ++c) {
      largest = std::max(largest, std::fabs(rows[f][c] - rows[f - 1][c]));
    }
  }
  return largest;
}

// Rotations that move by 2 degrees a frame must give channels that move by
// about as much: a per-frame decomposition jumped 360 deg where z crosses
// 180 and flipped all three (z, x, y) -> (z + 180, 180 - x, y + 180) where x
// passes 90 (on main: steps of 360 and ~180 deg). The round trip stays exact.
TEST(BvhExport, NoEulerFlipsBetweenFrames) {
  const Skeleton skeleton = GeneralSkeleton();
  constexpr double kStepRad = 2.0 * M_PI / 180.0;
  const std::vector<Eigen::Vector3d> axes = {
      Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(),
      Eigen::Vector3d::UnitY(), Eigen::Vector3d(1, 2, 3).normalized()};
  for (const Eigen::Vector3d& axis : axes) {
    std::vector<Pose> poses;
    for (int f = 0; f <= 360; ++f) {
      Pose pose = Pose::Zero(skeleton);
      // A tilt, so that the sweep about x is not only through the
      // singularity at exactly x = 90 deg.
      pose.world_R_root =
          Eigen::AngleAxisd(f * kStepRad / 2, axis) *
          Eigen::AngleAxisd(0.1, Eigen::Vector3d(0, 1, 1).normalized());
      poses.push_back(pose);
    }
    std::string text, error;
    ASSERT_TRUE(
        FormatBvh(skeleton, poses, 1.0 / 30, BvhExportOptions(), &text, &error))
        << error;
    const std::vector<std::vector<double>> rows = MotionValues(text);
    ASSERT_EQ(rows.size(), poses.size());
    // Root channels 3..5 (Z, X, Y rotation). Each step moves the rotation
    // by 1 degree; Euler angles move faster near the singularity (the sweep
    // about x passes 0.1 rad from it: 14 deg steps), but a flip or a turn
    // is >= 180 deg.
    EXPECT_LT(LargestStep(rows, 3, 6), 45.0) << axis.transpose();
    Skeleton imported;
    BvhMotion motion;
    ASSERT_TRUE(ParseBvh(text, "export.bvh", BvhImportOptions(), &imported,
                         &motion, &error))
        << error;
    std::map<std::string, std::string> rename;
    for (int j = 1; j < skeleton.num_joints(); ++j) {
      if (skeleton.IsEndEffector(j) && skeleton.num_dofs_of(j) == 0) {
        rename[skeleton.joint(j).name] =
            skeleton.joint(skeleton.parent(j)).name + "_end";
      }
    }
    double worst = 0.0;
    for (size_t f = 0; f < poses.size(); ++f) {
      worst = std::max(worst, MaxFkDifference(skeleton, poses[f], imported,
                                              motion.poses[f], rename));
    }
    EXPECT_LT(worst, kFkToleranceMm);
  }
}

// A full-turn DOF written directly (one channel) crosses its interval's end
// (+-180 deg) without a 360 deg step.
TEST(BvhExport, FullTurnChannelIsUnwrapped) {
  const std::string hierarchy =
      "HIERARCHY\nROOT hips\n{\n  OFFSET 0 0 0\n"
      "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation "
      "Yrotation\n  JOINT knee\n  {\n    OFFSET 0 -40 0\n"
      "    CHANNELS 1 Xrotation\n    End Site\n    {\n"
      "      OFFSET 0 -40 0\n    }\n  }\n}\nMOTION\nFrames: 0\n"
      "Frame Time: 0.033333\n";
  Skeleton skeleton;
  std::string error;
  ASSERT_TRUE(ParseBvh(hierarchy, "knee.bvh", BvhImportOptions(), &skeleton,
                       nullptr, &error))
      << error;
  ASSERT_EQ(skeleton.num_dofs(), 1);
  std::vector<Pose> poses;
  for (double deg = 170.0; deg <= 190.0; deg += 2.0) {
    Pose pose = Pose::Zero(skeleton);
    // As the solvers report it: wrapped into [-180, 180].
    pose.angles[0] = std::remainder(deg * M_PI / 180.0, 2.0 * M_PI);
    poses.push_back(pose);
  }
  std::string text;
  ASSERT_TRUE(
      FormatBvh(skeleton, poses, 1.0 / 30, BvhExportOptions(), &text, &error))
      << error;
  const std::vector<std::vector<double>> rows = MotionValues(text);
  ASSERT_EQ(rows.size(), poses.size());
  EXPECT_NEAR(LargestStep(rows, 6, 7), 2.0, 1e-9);
}

TEST(BvhExport, RejectsInvalidInput) {
  const Skeleton skeleton = GeneralSkeleton();
  std::string text, error;
  Pose bad = Pose::Zero(skeleton);
  bad.angles.pop_back();
  EXPECT_FALSE(
      FormatBvh(skeleton, {bad}, 0.1, BvhExportOptions(), &text, &error));
  EXPECT_NE(error.find("frame 0"), std::string::npos) << error;
  EXPECT_FALSE(FormatBvh(skeleton, {}, 0.0, BvhExportOptions(), &text, &error));
  EXPECT_FALSE(WriteBvh(skeleton, {}, 0.1, "/nonexistent/dir/x.bvh", &error));
}

TEST(BvhImport, FuzzedInputNeverCrashes) {
  const std::vector<TestNode> nodes = TestHierarchy();
  const std::string valid = BvhText(nodes, RandomFrames(nodes, 3, 2));
  const testing_io::FuzzCounts counts =
      testing_io::FuzzText(valid, 1234, 300, 1500, [](const std::string& text) {
        Skeleton skeleton;
        BvhMotion motion;
        std::string error;
        const bool ok = ParseBvh(text, "fuzz.bvh", BvhImportOptions(),
                                 &skeleton, &motion, &error);
        if (!ok) EXPECT_FALSE(error.empty());
        return ok;
      });
  std::printf("BVH fuzz: %d cases, %d accepted\n", counts.num_cases,
              counts.num_accepted);
  EXPECT_GT(counts.num_cases - counts.num_accepted, 0);
}

}  // namespace
}  // namespace ceres_ik
