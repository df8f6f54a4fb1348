#include "ceres_ik/io/urdf.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "ceres_ik/forward_kinematics.h"
#include "ceres_ik/local_ik.h"
#include "ceres_ik/observations.h"
#include "ceres_ik/sdp_ik_problem.h"
#include "ceres_ik/synthetic.h"
#include "fuzz_util.h"
#include "gtest/gtest.h"
#include "tests/temp_file.h"

#ifdef CERES_IK_TEST_HAVE_URDFDOM
#include "urdf_parser/urdf_parser.h"
#endif

namespace ceres_ik {
namespace {

// FK of a few links in double: round-off of a handful of rotations.
constexpr double kFkToleranceMm = 1e-9;

#define SKIP_WITHOUT_URDFDOM()                                      \
  if (!HaveUrdfSupport()) {                                         \
    GTEST_SKIP() << "ceres_ik was built without urdfdom; skipping"; \
  }

// Revolute, continuous (oblique axis), fixed (rpy) and revolute again.
constexpr char kArmUrdf[] = R"(<?xml version="1.0"?>
<robot name="test_arm">
  <link name="base"/>
  <link name="l1"/>
  <link name="l2"/>
  <link name="l3"/>
  <link name="tip"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0.3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="continuous">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0.2 0 0" rpy="0.5 -0.4 0.2"/>
    <axis xyz="0 1 1"/>
  </joint>
  <joint name="j3" type="fixed">
    <parent link="l2"/><child link="l3"/>
    <origin xyz="0 0.15 0.05" rpy="1.5707963267948966 0 0"/>
  </joint>
  <joint name="j4" type="revolute">
    <parent link="l3"/><child link="tip"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
)";

constexpr char kPrismaticJoint[] = R"(  <link name="slider"/>
  <joint name="j5" type="prismatic">
    <parent link="tip"/><child link="slider"/>
    <origin xyz="0 0 0.02" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.04" effort="1" velocity="1"/>
  </joint>
</robot>)";

std::string WithPrismatic() {
  std::string text = kArmUrdf;
  text.replace(text.find("</robot>"), 8, kPrismaticJoint);
  return text;
}

// URDF's rpy: fixed axes X, Y, Z: R = Rz(y) Ry(p) Rx(r).
Eigen::Isometry3d Origin(double x, double y, double z, double roll,
                         double pitch, double yaw) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(x, y, z);
  t.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return t;
}

Eigen::Isometry3d Rotation(const Eigen::Vector3d& axis, double q) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(q, axis.normalized()).toRotationMatrix();
  return t;
}

TEST(Urdf, RevoluteContinuousFixedMatchTheUrdfChain) {
  SKIP_WITHOUT_URDFDOM();
  Skeleton s;
  std::vector<std::string> warnings;
  std::string error;
  ASSERT_TRUE(ParseUrdf(kArmUrdf, "arm.urdf", UrdfImportOptions(), &s,
                        &warnings, &error))
      << error;
  EXPECT_TRUE(warnings.empty());
  EXPECT_EQ(s.name(), "test_arm");
  ASSERT_EQ(s.num_joints(), 5);
  ASSERT_EQ(s.num_dofs(), 3);
  EXPECT_EQ(s.joint(0).name, "base");
  const int l1 = s.FindJoint("l1"), l2 = s.FindJoint("l2");
  const int l3 = s.FindJoint("l3"), tip = s.FindJoint("tip");
  EXPECT_EQ(s.DofName(s.first_dof(l1)), "l1.j1");
  EXPECT_DOUBLE_EQ(s.dof(s.first_dof(l1)).lower, -2.0);
  EXPECT_DOUBLE_EQ(s.dof(s.first_dof(l2)).lower, -M_PI);  // Continuous.
  EXPECT_DOUBLE_EQ(s.dof(s.first_dof(l2)).upper, M_PI);
  EXPECT_EQ(s.num_dofs_of(l3), 0);
  for (const std::vector<double>& q :
       {std::vector<double>{0, 0, 0}, std::vector<double>{0.7, -2.5, 0.4},
        std::vector<double>{-1.9, 3.0, -1.0}}) {
    Pose pose = Pose::Zero(s);
    pose.angles = q;
    // The URDF chain composed here from the numbers in kArmUrdf.
    const Eigen::Isometry3d t1 =
        Origin(0, 0, 0.1, 0, 0, 0.3) * Rotation({0, 0, 1}, q[0]);
    const Eigen::Isometry3d t2 =
        t1 * Origin(0.2, 0, 0, 0.5, -0.4, 0.2) * Rotation({0, 1, 1}, q[1]);
    const Eigen::Isometry3d t3 = t2 * Origin(0, 0.15, 0.05, M_PI / 2, 0, 0);
    const Eigen::Isometry3d t4 =
        t3 * Origin(0.1, 0, 0, 0, 0, 0) * Rotation({1, 0, 0}, q[2]);
    const std::vector<Eigen::Vector3d> p = JointPositions(s, pose);
    EXPECT_LT((p[l1] - 1000 * t1.translation()).norm(), kFkToleranceMm);
    EXPECT_LT((p[l2] - 1000 * t2.translation()).norm(), kFkToleranceMm);
    EXPECT_LT((p[l3] - 1000 * t3.translation()).norm(), kFkToleranceMm);
    EXPECT_LT((p[tip] - 1000 * t4.translation()).norm(), kFkToleranceMm);
    // And the frame orientation of the last link.
    ForwardKinematicsData<double> data;
    ComputeForwardKinematics(s, pose, &data);
    EXPECT_LT((data.world_R_frame[s.rotation_frame(tip)] - t4.linear()).norm(),
              1e-12);
  }
}

TEST(Urdf, PrismaticRejectedOrSkippedWithAWarning) {
  SKIP_WITHOUT_URDFDOM();
  const std::string text = WithPrismatic();
  Skeleton s;
  std::vector<std::string> warnings;
  std::string error;
  EXPECT_FALSE(
      ParseUrdf(text, "p.urdf", UrdfImportOptions(), &s, &warnings, &error));
  // The <joint name="j5"> line.
  EXPECT_NE(error.find("p.urdf:30: prismatic joint 'j5' is not supported"),
            std::string::npos)
      << error;
  UrdfImportOptions options;
  options.skip_unsupported_joints = true;
  ASSERT_TRUE(ParseUrdf(text, "p.urdf", options, &s, &warnings, &error))
      << error;
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("j5"), std::string::npos) << warnings[0];
  EXPECT_EQ(s.num_dofs(), 3);
  const int slider = s.FindJoint("slider");
  ASSERT_GE(slider, 0);
  EXPECT_EQ(s.num_dofs_of(slider), 0);
  EXPECT_LT((s.joint(slider).offset - Eigen::Vector3d(0, 0, 20)).norm(),
            kFkToleranceMm);
}

TEST(Urdf, MalformedInputNamesFileAndLine) {
  SKIP_WITHOUT_URDFDOM();
  Skeleton s;
  std::string error;
  EXPECT_FALSE(ParseUrdf("<robot name='x'><link name='a'></robot>", "bad.urdf",
                         UrdfImportOptions(), &s, nullptr, &error));
  EXPECT_NE(error.find("bad.urdf:1:"), std::string::npos) << error;
  EXPECT_FALSE(ParseUrdf("<notrobot/>", "bad.urdf", UrdfImportOptions(), &s,
                         nullptr, &error));
  EXPECT_NE(error.find("no <robot>"), std::string::npos) << error;
  std::string no_limit = kArmUrdf;
  const size_t limit = no_limit.find("<limit lower=\"-1\"");
  no_limit.erase(limit, no_limit.find("/>", limit) + 2 - limit);
  EXPECT_FALSE(ParseUrdf(no_limit, "nolimit.urdf", UrdfImportOptions(), &s,
                         nullptr, &error));
  EXPECT_NE(error.find("nolimit.urdf"), std::string::npos) << error;
  std::printf("urdfdom error example: %s\n", error.c_str());
  EXPECT_FALSE(
      LoadUrdf("/nonexistent.urdf", UrdfImportOptions(), &s, nullptr, &error));
  EXPECT_NE(error.find("/nonexistent.urdf"), std::string::npos);
}

// Issue 19: 40,000 nested elements (280 KB) overflowed the stack in
// TinyXML's recursive parser; 20,000 took 12.5 s. The depth is checked
// before TinyXML parses.
TEST(Urdf, DeepNestingIsRejectedBeforeParsing) {
  SKIP_WITHOUT_URDFDOM();
  std::string xml = "<robot name='r'>\n<link name='a'/>\n";
  constexpr int kDepth = 40000;
  for (int k = 0; k < kDepth; ++k) xml += "<x>";
  for (int k = 0; k < kDepth; ++k) xml += "</x>";
  xml += "\n</robot>\n";
  const std::string path = testing_io::WriteTestFile("deep.urdf", xml);
  Skeleton s;
  std::string error;
  EXPECT_FALSE(LoadUrdf(path, UrdfImportOptions(), &s, nullptr, &error));
  EXPECT_NE(error.find(path + ":3: XML error: elements nested deeper than"),
            std::string::npos)
      << error;
  // Comments, CDATA, quoted '>' and self-closing tags do not nest.
  std::string flat = "<robot name='r'><!-- <a><b><c> -->";
  for (int k = 0; k < 1000; ++k) {
    flat += "<link name='l" + std::to_string(k) + "'><![CDATA[<<<]]></link>";
  }
  flat += "<link name='z' a='>>' /></robot>";
  EXPECT_FALSE(ParseUrdf(flat, "flat.urdf", UrdfImportOptions(), &s, nullptr,
                         &error));  // Not a tree, but not too deep.
  EXPECT_EQ(error.find("nested deeper"), std::string::npos) << error;
}

// Issue 19: a joint whose parent and child are the same link leaked inside
// urdfdom, and the message did not name the joint.
TEST(Urdf, SameParentAndChildNamesTheJoint) {
  SKIP_WITHOUT_URDFDOM();
  const std::string path = testing_io::WriteTestFile(
      "self_joint.urdf",
      "<robot name='r'>\n  <link name='a'/>\n  <joint name='loop' "
      "type='fixed'>\n    <parent link='a'/>\n    <child link='a'/>\n"
      "  </joint>\n</robot>\n");
  Skeleton s;
  std::string error;
  EXPECT_FALSE(LoadUrdf(path, UrdfImportOptions(), &s, nullptr, &error));
  EXPECT_EQ(error, path +
                       ":3: joint 'loop': parent and child are the same "
                       "link 'a'");
  // Found by fuzz_urdf: a longer cycle leaked inside urdfdom too, and a
  // link that is the child of two joints.
  const std::string links =
      "<robot name='r'>\n<link name='a'/><link name='b'/><link name='c'/>\n";
  EXPECT_FALSE(
      ParseUrdf(links + "<joint name='ab' type='fixed'><parent link='a'/>"
                        "<child link='b'/></joint>\n"
                        "<joint name='bc' type='fixed'><parent link='b'/>"
                        "<child link='c'/></joint>\n"
                        "<joint name='cb' type='fixed'><parent link='c'/>"
                        "<child link='b'/></joint>\n</robot>\n",
                "cycle.urdf", UrdfImportOptions(), &s, nullptr, &error));
  EXPECT_EQ(error,
            "cycle.urdf:5: joint 'cb': link 'b' is already the child of joint "
            "'ab' (line 3)");
  EXPECT_FALSE(
      ParseUrdf(links + "<joint name='bc' type='fixed'><parent link='b'/>"
                        "<child link='c'/></joint>\n"
                        "<joint name='cb' type='fixed'><parent link='c'/>"
                        "<child link='b'/></joint>\n</robot>\n",
                "cycle.urdf", UrdfImportOptions(), &s, nullptr, &error));
  EXPECT_NE(error.find("the joints form a cycle through link"),
            std::string::npos)
      << error;
  // Found by fuzz_urdf: TinyXML read past the end of a text ending in a
  // truncated UTF-8 sequence (heap-buffer-overflow under ASan).
  EXPECT_FALSE(ParseUrdf(std::string("<robot name='r'>\n<link name='a") +
                             "\xc5\xc5",
                         "utf8.urdf", UrdfImportOptions(), &s, nullptr,
                         &error));
  EXPECT_EQ(error,
            "utf8.urdf:2: XML error: the text is not UTF-8 (a byte sequence "
            "that is not a character)");
}

// Issue 19: an axis [1e200, 1e200, 0] overflowed its norm and became the
// zero vector, exit 0.
TEST(Urdf, HugeAxisIsNormalisedWithoutOverflow) {
  SKIP_WITHOUT_URDFDOM();
  const std::string path = testing_io::WriteTestFile(
      "huge_axis.urdf",
      "<robot name='r'><link name='a'/><link name='b'/>"
      "<joint name='j' type='continuous'><parent link='a'/>"
      "<child link='b'/><axis xyz='1e200 1e200 0'/></joint></robot>");
  Skeleton s;
  std::string error;
  ASSERT_TRUE(LoadUrdf(path, UrdfImportOptions(), &s, nullptr, &error))
      << error;
  ASSERT_EQ(s.num_dofs(), 1);
  const Eigen::Vector3d axis = s.frame(s.dof(0).frame).axis;
  EXPECT_NEAR(axis.x(), M_SQRT1_2, 1e-15);
  EXPECT_NEAR(axis.y(), M_SQRT1_2, 1e-15);
  EXPECT_EQ(axis.z(), 0.0);
}

TEST(Urdf, FuzzedInputNeverCrashes) {
  SKIP_WITHOUT_URDFDOM();
  const testing_io::FuzzCounts counts = testing_io::FuzzText(
      WithPrismatic(), 99, 200, 800, [](const std::string& text) {
        Skeleton s;
        std::vector<std::string> warnings;
        std::string error;
        UrdfImportOptions options;
        options.skip_unsupported_joints = true;
        const bool ok =
            ParseUrdf(text, "fuzz.urdf", options, &s, &warnings, &error);
        if (!ok) EXPECT_FALSE(error.empty());
        return ok;
      });
  std::printf("URDF fuzz: %d cases, %d accepted\n", counts.num_cases,
              counts.num_accepted);
}

// ---- Shared robot files -----------------------------------------------------

std::string UrdfPath(const std::string& file) {
  return std::string(CERES_IK_SHARED_DIR) + "/data/urdf/" + file;
}

#define SKIP_WITHOUT_FILE(path)                                           \
  if (!std::ifstream(path)) {                                             \
    GTEST_SKIP() << path << " not found (../shared is absent); skipping"; \
  }

#ifdef CERES_IK_TEST_HAVE_URDFDOM
// FK of every link by walking urdfdom's model directly (the library's
// conversion and FK are not used): T_child = T_parent * origin * R(axis, q).
std::map<std::string, Eigen::Vector3d> UrdfdomFk(const std::string& path,
                                                 const Skeleton& s,
                                                 const Pose& pose) {
  std::map<std::string, Eigen::Vector3d> positions;
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDFFile(path);
  if (model == nullptr) return positions;
  std::vector<std::pair<urdf::LinkConstSharedPtr, Eigen::Isometry3d>> stack = {
      {model->getRoot(), Eigen::Isometry3d::Identity()}};
  while (!stack.empty()) {
    auto [link, world_T_link] = stack.back();
    stack.pop_back();
    positions[link->name] = 1000 * world_T_link.translation();
    for (const urdf::JointSharedPtr& j : link->child_joints) {
      const urdf::Pose& o = j->parent_to_joint_origin_transform;
      Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
      t.translation() =
          Eigen::Vector3d(o.position.x, o.position.y, o.position.z);
      t.linear() = Eigen::Quaterniond(o.rotation.w, o.rotation.x, o.rotation.y,
                                      o.rotation.z)
                       .toRotationMatrix();
      double q = 0.0;
      const int joint = s.FindJoint(j->child_link_name);
      if (j->type == urdf::Joint::REVOLUTE ||
          j->type == urdf::Joint::CONTINUOUS) {
        if (j->mimic == nullptr && s.num_dofs_of(joint) == 1) {
          q = pose.angles[s.first_dof(joint)];
        } else if (j->mimic != nullptr) {
          q = j->mimic->offset;
        }
        t = t * Rotation({j->axis.x, j->axis.y, j->axis.z}, q);
      }
      stack.push_back({model->getLink(j->child_link_name), world_T_link * t});
    }
  }
  return positions;
}
#endif

struct RobotCase {
  const char* file;
  int expected_dofs;
  int expected_warnings;
};

TEST(UrdfRobots, ImportAndFkMatchesTheUrdfChain) {
  SKIP_WITHOUT_URDFDOM();
  for (const RobotCase& c :
       {RobotCase{"panda.urdf", 7, 2}, RobotCase{"leap_hand_right.urdf", 16, 0},
        RobotCase{"allegro_right_hand.urdf", 16, 0}}) {
    const std::string path = UrdfPath(c.file);
    SKIP_WITHOUT_FILE(path);
    UrdfImportOptions options;
    options.skip_unsupported_joints = true;  // Panda fingers: prismatic.
    Skeleton s;
    std::vector<std::string> warnings;
    std::string error;
    ASSERT_TRUE(LoadUrdf(path, options, &s, &warnings, &error)) << error;
    EXPECT_EQ(s.num_dofs(), c.expected_dofs) << c.file;
    EXPECT_EQ(static_cast<int>(warnings.size()), c.expected_warnings);
    for (const std::string& w : warnings)
      std::printf("  warning: %s\n", w.c_str());
    std::printf("%s: %d links -> %d joints, %d DOF, %zu warnings\n", c.file,
                s.num_joints(), s.num_joints(), s.num_dofs(), warnings.size());
#ifdef CERES_IK_TEST_HAVE_URDFDOM
    Random random(17);
    RandomPoseOptions pose_options;
    pose_options.root_translation_range_mm = 0.0;
    pose_options.random_root_rotation = false;
    double worst = 0.0;
    for (int trial = 0; trial < 20; ++trial) {
      const Pose pose =
          trial == 0 ? Pose::Zero(s) : RandomPose(s, pose_options, &random);
      const auto expected = UrdfdomFk(path, s, pose);
      const std::vector<Eigen::Vector3d> p = JointPositions(s, pose);
      ASSERT_EQ(static_cast<int>(expected.size()), s.num_joints());
      for (const auto& [name, position] : expected) {
        const int j = s.FindJoint(name);
        ASSERT_GE(j, 0) << name;
        worst = std::max(worst, (p[j] - position).norm());
      }
    }
    EXPECT_LT(worst, kFkToleranceMm) << c.file;
    std::printf("  FK vs urdfdom-model chain, 20 poses: max diff %.3g mm\n",
                worst);
#endif
  }
}

TEST(UrdfRobots, PandaZeroPoseFlangeAndHand) {
  SKIP_WITHOUT_URDFDOM();
  const std::string path = UrdfPath("panda.urdf");
  SKIP_WITHOUT_FILE(path);
  UrdfImportOptions options;
  options.skip_unsupported_joints = true;
  Skeleton s;
  std::string error;
  ASSERT_TRUE(LoadUrdf(path, options, &s, nullptr, &error)) << error;
  // The origins of panda.urdf's joints 1-8, hand and tcp (xyz in m, rpy),
  // composed by hand at q = 0.
  const double h = M_PI / 2;
  const Eigen::Isometry3d link7 =
      Origin(0, 0, 0.333, 0, 0, 0) * Origin(0, 0, 0, -h, 0, 0) *
      Origin(0, -0.316, 0, h, 0, 0) * Origin(0.0825, 0, 0, h, 0, 0) *
      Origin(-0.0825, 0.384, 0, -h, 0, 0) * Origin(0, 0, 0, h, 0, 0) *
      Origin(0.088, 0, 0, h, 0, 0);
  const Eigen::Isometry3d link8 = link7 * Origin(0, 0, 0.107, 0, 0, 0);
  const Eigen::Isometry3d hand = link8 * Origin(0, 0, 0, 0, 0, -M_PI / 4);
  const Eigen::Isometry3d tcp = hand * Origin(0, 0, 0.1034, 0, 0, 0);
  // The file's documented value.
  EXPECT_LT((link8.translation() - Eigen::Vector3d(0.088, 0, 0.926)).norm(),
            1e-12);
  const std::vector<Eigen::Vector3d> p = JointPositions(s, Pose::Zero(s));
  const Eigen::Vector3d flange = p[s.FindJoint("panda_link8")];
  EXPECT_LT((flange - 1000 * link8.translation()).norm(), kFkToleranceMm);
  EXPECT_LT((p[s.FindJoint("panda_hand")] - 1000 * hand.translation()).norm(),
            kFkToleranceMm);
  const Eigen::Vector3d tcp_mm = p[s.FindJoint("panda_hand_tcp")];
  EXPECT_LT((tcp_mm - 1000 * tcp.translation()).norm(), kFkToleranceMm);
  std::printf(
      "Panda zero pose: link8 (flange) = (%.6f, %.6f, %.6f) m, "
      "hand_tcp = (%.6f, %.6f, %.6f) m\n",
      flange.x() / 1000, flange.y() / 1000, flange.z() / 1000,
      tcp_mm.x() / 1000, tcp_mm.y() / 1000, tcp_mm.z() / 1000);
}

// IK to random reachable targets: a random pose within the limits (base
// fixed), its FK as exact observations; LocalIkSolver from 10 random starts
// and SDP-IK on the same targets.
TEST(UrdfRobots, IkReachesRandomReachableTargets) {
  SKIP_WITHOUT_URDFDOM();
  constexpr int kTargets = 30;
  for (const char* file :
       {"panda.urdf", "leap_hand_right.urdf", "allegro_right_hand.urdf"}) {
    const std::string path = UrdfPath(file);
    SKIP_WITHOUT_FILE(path);
    UrdfImportOptions import_options;
    import_options.skip_unsupported_joints = true;
    Skeleton s;
    std::string error;
    ASSERT_TRUE(LoadUrdf(path, import_options, &s, nullptr, &error)) << error;
    for (ObservedSet set : {ObservedSet::kEnd, ObservedSet::kAll}) {
      const std::vector<int> observed = SelectObservedJoints(s, set);
      Random random(2024);
      RandomPoseOptions pose_options;
      pose_options.root_translation_range_mm = 0.0;
      pose_options.random_root_rotation = false;
      LocalIkSolver::Options local_options;
      local_options.num_starts = 10;
      SdpIkProblem::Options sdp_options;
      // Deterministic: the SDP stops on its tolerances or an exact fit,
      // not on a loaded machine's clock.
      sdp_options.sdp.max_time_seconds =
          std::numeric_limits<double>::infinity();
      sdp_options.warm_start = false;
      SdpIkProblem sdp_ik(&s, sdp_options);
      const double exact_mm = local_options.exact_fit_tolerance_mm;
      int local_exact = 0, sdp_exact = 0, sdp_certified = 0;
      double local_worst = 0.0, sdp_worst = 0.0;
      for (int t = 0; t < kTargets; ++t) {
        const Pose target = RandomPose(s, pose_options, &random);
        const Observations observations =
            SyntheticObservations(s, target, observed, 0.0, &random);
        local_options.seed = 100 + t;
        Pose pose;
        LocalIkSolver::Summary local;
        LocalIkSolver::SolveFromRandomStarts(local_options, s, observations,
                                             &pose, &local);
        ASSERT_TRUE(local.IsSolutionUsable()) << local.message;
        local_exact += local.cost_mm <= exact_mm;
        local_worst = std::max(local_worst, local.cost_mm);
        SdpIkProblem::Summary sdp;
        ASSERT_TRUE(sdp_ik.Solve(observations, &pose, &sdp)) << sdp.message;
        EXPECT_EQ(sdp.max_limit_violation_rad, 0.0);
        sdp_exact += sdp.cost_mm <= exact_mm;
        sdp_certified += sdp.certified;
        sdp_worst = std::max(sdp_worst, sdp.cost_mm);
      }
      std::printf(
          "IK %s, observed %s (%zu joints), %d targets, exact = cost <= %.2g "
          "mm: local (10 starts) %d exact, worst %.3g mm; SDP-IK %d exact, "
          "%d certified, worst %.3g mm\n",
          file, ObservedSetToString(set), observed.size(), kTargets, exact_mm,
          local_exact, local_worst, sdp_exact, sdp_certified, sdp_worst);
      // Local: a regression floor, not a target (local IK from random
      // starts is not global, paper Sec. 5). SDP-IK: every target.
      EXPECT_GE(local_exact, kTargets / 3) << file;
      EXPECT_EQ(sdp_exact, kTargets) << file;
      EXPECT_EQ(sdp_certified, sdp_exact) << file;
    }
  }
}

}  // namespace
}  // namespace ceres_ik
