#include "ceres_ik/skeleton.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "ceres_ik/io/skeleton_json.h"
#include "ceres_ik/synthetic.h"
#include "gtest/gtest.h"
#include "tests/test_data.h"
#include "tests/test_skeletons.h"

namespace ceres_ik {
namespace {

// Create normalises axes and rest quaternions: a few ulps of round-off.
constexpr double kNormalisationTolerance = 1e-15;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// root -> shoulder (3 DOF) -> elbow (1 DOF) -> hand (0 DOF), and
// root -> head (0 DOF). Every rule below breaks one field of this.
std::vector<JointSpec> ValidArm() {
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX();
  const Eigen::Vector3d y = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  return {Joint("root", ""),
          Joint("shoulder", "root", {0, 100, 0},
                {Dof(z, -1, 2, "flexion"), Dof(x, -0.5, 0.5, "abduction"),
                 Dof(y, -1, 1, "rotation")}),
          Joint("elbow", "shoulder", {0, -300, 0}, {Dof(z, 0, 2.5)}),
          Joint("hand", "elbow", {0, -250, 0}),
          Joint("head", "root", {0, 200, 0})};
}

// Expects Create to fail with a message containing every one of `parts`.
void ExpectRejected(const std::vector<JointSpec>& joints,
                    const std::vector<std::string>& parts) {
  Skeleton skeleton;
  std::string error;
  EXPECT_FALSE(Skeleton::Create("test", joints, &skeleton, &error));
  for (const std::string& part : parts) {
    EXPECT_NE(error.find(part), std::string::npos)
        << "message '" << error << "' does not contain '" << part << "'";
  }
}

TEST(Skeleton, ValidArmIsAccepted) {
  Skeleton skeleton;
  std::string error;
  ASSERT_TRUE(Skeleton::Create("arm", ValidArm(), &skeleton, &error)) << error;
  EXPECT_EQ(skeleton.name(), "arm");
  EXPECT_EQ(skeleton.num_joints(), 5);
  EXPECT_EQ(skeleton.num_dofs(), 4);
}

TEST(SkeletonValidation, NoJoints) { ExpectRejected({}, {"no joints"}); }

TEST(SkeletonValidation, EmptyName) {
  std::vector<JointSpec> joints = ValidArm();
  joints[2].name = "";  // Names are checked before parents.
  ExpectRejected(joints, {"joint #2", "'name'", "empty"});
}

TEST(SkeletonValidation, DuplicateNames) {
  std::vector<JointSpec> joints = ValidArm();
  joints[4].name = "elbow";
  ExpectRejected(joints, {"joint 'elbow'", "duplicate"});
}

TEST(SkeletonValidation, NoRoot) {
  std::vector<JointSpec> joints = ValidArm();
  joints[0].parent = "hand";
  ExpectRejected(joints, {"no root", "'parent'"});
}

TEST(SkeletonValidation, SeveralRoots) {
  std::vector<JointSpec> joints = ValidArm();
  joints[4].parent = "";
  joints[4].offset.setZero();
  ExpectRejected(joints, {"several root", "'root'", "'head'", "'parent'"});
}

TEST(SkeletonValidation, UnknownParent) {
  std::vector<JointSpec> joints = ValidArm();
  joints[3].parent = "wrist";
  ExpectRejected(joints, {"joint 'hand'", "'parent'", "unknown joint 'wrist'"});
}

TEST(SkeletonValidation, SelfParent) {
  std::vector<JointSpec> joints = ValidArm();
  joints[3].parent = "hand";
  ExpectRejected(joints, {"joint 'hand'", "'parent'", "itself"});
}

TEST(SkeletonValidation, Cycle) {
  // elbow -> hand -> elbow, detached from the root.
  std::vector<JointSpec> joints = ValidArm();
  joints[2].parent = "hand";
  ExpectRejected(joints, {"'parent'", "cycle", "joint 'elbow'"});
}

TEST(SkeletonValidation, NonFiniteOffset) {
  for (double bad : {kNaN, kInf, -kInf}) {
    std::vector<JointSpec> joints = ValidArm();
    joints[2].offset.y() = bad;
    ExpectRejected(joints, {"joint 'elbow'", "'offset'", "not finite"});
  }
}

TEST(SkeletonValidation, OffsetOutOfRange) {
  std::vector<JointSpec> joints = ValidArm();
  joints[2].offset.x() = -1e12;
  ExpectRejected(joints, {"joint 'elbow'", "'offset'", "out of range"});
}

TEST(SkeletonValidation, NonFiniteRestRotation) {
  std::vector<JointSpec> joints = ValidArm();
  joints[2].rest_rotation = Eigen::Quaterniond(kNaN, 0, 0, 0);
  ExpectRejected(joints, {"joint 'elbow'", "'rest_rotation'", "not finite"});
  joints[2].rest_rotation = Eigen::Quaterniond(1, kInf, 0, 0);
  ExpectRejected(joints, {"joint 'elbow'", "'rest_rotation'", "not finite"});
}

TEST(SkeletonValidation, ZeroRestRotation) {
  std::vector<JointSpec> joints = ValidArm();
  joints[2].rest_rotation = Eigen::Quaterniond(0, 0, 0, 0);
  ExpectRejected(joints, {"joint 'elbow'", "'rest_rotation'", "zero"});
}

TEST(SkeletonValidation, ZeroAxis) {
  std::vector<JointSpec> joints = ValidArm();
  joints[1].dofs[1].axis.setZero();
  ExpectRejected(
      joints, {"joint 'shoulder'", "dofs[1]", "abduction", "'axis'", "zero"});
}

TEST(SkeletonValidation, NonFiniteAxis) {
  std::vector<JointSpec> joints = ValidArm();
  joints[2].dofs[0].axis = Eigen::Vector3d(kNaN, 1, 0);
  ExpectRejected(joints, {"joint 'elbow'", "dofs[0]", "'axis'", "not finite"});
}

TEST(SkeletonValidation, NonFiniteLimits) {
  for (int side = 0; side < 2; ++side) {
    for (double bad : {kNaN, kInf}) {
      std::vector<JointSpec> joints = ValidArm();
      (side == 0 ? joints[2].dofs[0].lower : joints[2].dofs[0].upper) =
          side == 0 ? -bad : bad;
      ExpectRejected(joints,
                     {"joint 'elbow'", "dofs[0]", "'limits'", "not finite"});
    }
  }
}

TEST(SkeletonValidation, LowerAboveUpper) {
  std::vector<JointSpec> joints = ValidArm();
  joints[1].dofs[2].lower = 0.3;
  joints[1].dofs[2].upper = 0.2;
  ExpectRejected(joints,
                 {"joint 'shoulder'", "dofs[2]", "'limits'", "lower > upper"});
}

TEST(SkeletonValidation, MoreThanThreeDofs) {
  std::vector<JointSpec> joints = ValidArm();
  joints[1].dofs.push_back(Dof(Eigen::Vector3d::UnitX(), -1, 1));
  ExpectRejected(joints, {"joint 'shoulder'", "'dofs'", "4", "at most 3"});
}

TEST(SkeletonValidation, IntervalWiderThanFullCircle) {
  std::vector<JointSpec> joints = ValidArm();
  joints[2].dofs[0].lower = -M_PI;
  joints[2].dofs[0].upper = M_PI + 1e-6;
  ExpectRejected(joints, {"joint 'elbow'", "dofs[0]", "'limits'", "wider"});
}

TEST(SkeletonValidation, FullCircleIsAccepted) {
  // Exactly 2 pi, as a [-180, 180] degree interval converts.
  std::vector<JointSpec> joints = ValidArm();
  joints[2].dofs[0].lower = -180.0 * M_PI / 180.0;
  joints[2].dofs[0].upper = 180.0 * M_PI / 180.0;
  Skeleton skeleton;
  std::string error;
  EXPECT_TRUE(Skeleton::Create("arm", joints, &skeleton, &error)) << error;
}

TEST(SkeletonValidation, RootWithDofs) {
  std::vector<JointSpec> joints = ValidArm();
  joints[0].dofs.push_back(Dof(Eigen::Vector3d::UnitX(), -1, 1));
  ExpectRejected(joints, {"joint 'root'", "'dofs'"});
}

TEST(SkeletonValidation, RootWithOffset) {
  std::vector<JointSpec> joints = ValidArm();
  joints[0].offset = Eigen::Vector3d(0, 0, 1);
  ExpectRejected(joints, {"joint 'root'", "'offset'"});
}

TEST(SkeletonValidation, NullOutputsDoNotCrash) {
  std::string error;
  EXPECT_FALSE(Skeleton::Create("arm", ValidArm(), nullptr, &error));
  Skeleton skeleton;
  EXPECT_FALSE(Skeleton::Create("arm", {}, &skeleton, nullptr));
}

TEST(Skeleton, StoresParentsBeforeChildren) {
  // Children listed before their parents.
  std::vector<JointSpec> given = ValidArm();
  std::vector<JointSpec> shuffled = {given[3], given[2], given[4], given[1],
                                     given[0]};
  Skeleton skeleton;
  std::string error;
  ASSERT_TRUE(Skeleton::Create("arm", shuffled, &skeleton, &error)) << error;
  ASSERT_EQ(skeleton.num_joints(), 5);
  EXPECT_EQ(skeleton.joint(Skeleton::kRoot).name, "root");
  EXPECT_EQ(skeleton.parent(Skeleton::kRoot), -1);
  for (int j = 1; j < skeleton.num_joints(); ++j) {
    ASSERT_GE(skeleton.parent(j), 0);
    EXPECT_LT(skeleton.parent(j), j) << skeleton.joint(j).name;
    EXPECT_EQ(skeleton.joint(skeleton.parent(j)).name,
              skeleton.joint(j).parent);
  }
}

TEST(Skeleton, KeepsAnAlreadyTopologicalOrder) {
  Skeleton skeleton;
  std::string error;
  const std::vector<JointSpec> given = ValidArm();
  ASSERT_TRUE(Skeleton::Create("arm", given, &skeleton, &error)) << error;
  for (int j = 0; j < skeleton.num_joints(); ++j) {
    EXPECT_EQ(skeleton.joint(j).name, given[j].name);
    EXPECT_EQ(skeleton.FindJoint(given[j].name), j);
  }
  EXPECT_EQ(skeleton.FindJoint("nope"), -1);
}

TEST(Skeleton, TreeQueries) {
  Skeleton skeleton;
  std::string error;
  ASSERT_TRUE(Skeleton::Create("arm", ValidArm(), &skeleton, &error)) << error;
  const int root = skeleton.FindJoint("root");
  const int shoulder = skeleton.FindJoint("shoulder");
  const int elbow = skeleton.FindJoint("elbow");
  const int hand = skeleton.FindJoint("hand");
  const int head = skeleton.FindJoint("head");
  EXPECT_EQ(skeleton.children(root), (std::vector<int>{shoulder, head}));
  EXPECT_EQ(skeleton.children(elbow), (std::vector<int>{hand}));
  EXPECT_TRUE(skeleton.IsEndEffector(hand));
  EXPECT_TRUE(skeleton.IsEndEffector(head));
  EXPECT_FALSE(skeleton.IsEndEffector(elbow));
  EXPECT_FALSE(skeleton.IsEndEffector(root));
  EXPECT_EQ(skeleton.num_dofs_of(root), 0);
  EXPECT_EQ(skeleton.num_dofs_of(shoulder), 3);
  EXPECT_EQ(skeleton.num_dofs_of(elbow), 1);
  EXPECT_EQ(skeleton.first_dof(shoulder), 0);
  EXPECT_EQ(skeleton.first_dof(elbow), 3);
  EXPECT_EQ(skeleton.moving_ancestors(hand),
            (std::vector<int>{shoulder, elbow}));
  EXPECT_EQ(skeleton.moving_ancestors(elbow), (std::vector<int>{shoulder}));
  EXPECT_TRUE(skeleton.moving_ancestors(shoulder).empty());
  EXPECT_TRUE(skeleton.moving_ancestors(head).empty());
  EXPECT_EQ(skeleton.DofName(0), "shoulder.flexion");
  EXPECT_EQ(skeleton.DofName(3), "elbow.dof0");
}

TEST(Skeleton, OneDofFrames) {
  Skeleton skeleton;
  std::string error;
  ASSERT_TRUE(Skeleton::Create("arm", ValidArm(), &skeleton, &error)) << error;
  // root 1 + shoulder 3 + elbow 1 + hand 1 + head 1.
  ASSERT_EQ(skeleton.num_frames(), 7);
  const int shoulder = skeleton.FindJoint("shoulder");
  const int elbow = skeleton.FindJoint("elbow");
  const int hand = skeleton.FindJoint("hand");
  EXPECT_EQ(skeleton.position_frame(Skeleton::kRoot), 0);
  EXPECT_EQ(skeleton.frame(0).parent, -1);
  const int s0 = skeleton.position_frame(shoulder);
  EXPECT_EQ(skeleton.rotation_frame(shoulder), s0 + 2);
  // Auxiliary frames: same position (zero offset), chained parents, one DOF
  // each in order.
  for (int k = 0; k < 3; ++k) {
    const OneDofFrame& f = skeleton.frame(s0 + k);
    EXPECT_EQ(f.joint, shoulder);
    EXPECT_EQ(f.dof, k);
    EXPECT_EQ(skeleton.dof(k).frame, s0 + k);
    EXPECT_EQ(skeleton.dof(k).joint, shoulder);
    EXPECT_EQ(skeleton.dof(k).index_in_joint, k);
    if (k > 0) {
      EXPECT_EQ(f.parent, s0 + k - 1);
      EXPECT_EQ(f.offset, Eigen::Vector3d::Zero());
    }
  }
  EXPECT_EQ(skeleton.frame(s0).offset, Eigen::Vector3d(0, 100, 0));
  EXPECT_EQ(skeleton.frame(skeleton.position_frame(elbow)).parent, s0 + 2);
  const OneDofFrame& hand_frame = skeleton.frame(skeleton.position_frame(hand));
  EXPECT_EQ(hand_frame.dof, -1);
  EXPECT_EQ(skeleton.position_frame(hand), skeleton.rotation_frame(hand));
  // The chain of the hand: shoulder's three frames, elbow, hand.
  EXPECT_EQ(
      skeleton.position_chain(hand),
      (std::vector<int>{s0, s0 + 1, s0 + 2, skeleton.position_frame(elbow),
                        skeleton.position_frame(hand)}));
}

TEST(Skeleton, NormalisesAxesAndRestRotations) {
  std::vector<JointSpec> joints = ValidArm();
  joints[2].dofs[0].axis = Eigen::Vector3d(0, 0, 7);
  joints[2].rest_rotation = Eigen::Quaterniond(2, 0, 0, 2);  // 90 deg about z.
  Skeleton skeleton;
  std::string error;
  ASSERT_TRUE(Skeleton::Create("arm", joints, &skeleton, &error)) << error;
  const int elbow = skeleton.FindJoint("elbow");
  EXPECT_NEAR(skeleton.joint(elbow).dofs[0].axis.z(), 1.0,
              kNormalisationTolerance);
  EXPECT_NEAR(skeleton.joint(elbow).rest_rotation.norm(), 1.0,
              kNormalisationTolerance);
  const OneDofFrame& f = skeleton.frame(skeleton.position_frame(elbow));
  EXPECT_TRUE(f.has_rest_rotation);
  const Eigen::Matrix3d expected =
      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_LT((f.parent_R_rest - expected).cwiseAbs().maxCoeff(),
            kNormalisationTolerance);
  EXPECT_FALSE(
      skeleton.frame(skeleton.position_frame(skeleton.FindJoint("hand")))
          .has_rest_rotation);
}

// Issue 19: an axis [1e200, 1e200, 0] overflowed its norm and became the
// zero vector; a tiny one underflowed to zero.
TEST(Skeleton, NormalisesHugeAndTinyAxesWithoutOverflow) {
  std::vector<JointSpec> joints = ValidArm();
  joints[2].dofs[0].axis = Eigen::Vector3d(1e200, 1e200, 0);
  joints[1].dofs[1].axis = Eigen::Vector3d(0, 0, -1e-300);
  joints[2].rest_rotation = Eigen::Quaterniond(1e300, 0, 0, 1e300);
  Skeleton skeleton;
  std::string error;
  ASSERT_TRUE(Skeleton::Create("arm", joints, &skeleton, &error)) << error;
  const int elbow = skeleton.FindJoint("elbow");
  const Eigen::Vector3d axis = skeleton.joint(elbow).dofs[0].axis;
  EXPECT_NEAR(axis.x(), M_SQRT1_2, kNormalisationTolerance);
  EXPECT_NEAR(axis.y(), M_SQRT1_2, kNormalisationTolerance);
  EXPECT_EQ(axis.z(), 0.0);
  EXPECT_EQ(skeleton.joint(skeleton.FindJoint("shoulder")).dofs[1].axis,
            Eigen::Vector3d(0, 0, -1));
  EXPECT_NEAR(skeleton.joint(elbow).rest_rotation.w(), M_SQRT1_2,
              kNormalisationTolerance);
  EXPECT_NEAR(skeleton.joint(elbow).rest_rotation.z(), M_SQRT1_2,
              kNormalisationTolerance);
}

// The order Create documents ("parents before children, keeping the given
// order where it already is one"), computed the way the old code did:
// sweeps over the input until every joint is placed. O(n * depth).
std::vector<std::string> OrderBySweeps(const std::vector<JointSpec>& joints) {
  std::vector<std::string> order;
  std::vector<bool> placed(joints.size(), false);
  auto is_placed = [&](const std::string& name) {
    for (size_t i = 0; i < joints.size(); ++i) {
      if (joints[i].name == name) return static_cast<bool>(placed[i]);
    }
    return false;
  };
  while (order.size() < joints.size()) {
    for (size_t i = 0; i < joints.size(); ++i) {
      if (!placed[i] &&
          (joints[i].parent.empty() || is_placed(joints[i].parent))) {
        placed[i] = true;
        order.push_back(joints[i].name);
      }
    }
  }
  return order;
}

TEST(Skeleton, OrderOfShuffledTreesEqualsRepeatedSweeps) {
  Random random(19);
  for (int trial = 0; trial < 50; ++trial) {
    const int n = 1 + static_cast<int>(random.Next() % 40);
    std::vector<JointSpec> joints(n);
    for (int i = 0; i < n; ++i) {
      joints[i].name = "j" + std::to_string(i);
      if (i > 0) {
        joints[i].parent = "j" + std::to_string(random.Next() % i);
        joints[i].offset = Eigen::Vector3d(1, 0, 0);
      }
    }
    for (int i = n - 1; i > 0; --i) {  // Fisher-Yates.
      std::swap(joints[i], joints[random.Next() % (i + 1)]);
    }
    Skeleton skeleton;
    std::string error;
    ASSERT_TRUE(Skeleton::Create("t", joints, &skeleton, &error)) << error;
    const std::vector<std::string> expected = OrderBySweeps(joints);
    for (int j = 0; j < n; ++j) {
      EXPECT_EQ(skeleton.joint(j).name, expected[j]) << "trial " << trial;
      EXPECT_EQ(skeleton.FindJoint(expected[j]), j);
    }
  }
}

// Issue 19: Create stored every joint's chain and ancestor list, quadratic
// in depth (5k / 10k / 20k-joint chains: 0.15 / 0.50 / 1.77 GB; 100k would
// be ~40 GB). Now linear: a 100k-joint chain, whose chains are computed on
// request.
TEST(Skeleton, HundredThousandJointChain) {
  constexpr int kJoints = 100000;
  std::vector<JointSpec> joints(kJoints);
  for (int i = 0; i < kJoints; ++i) {
    joints[i].name = "j" + std::to_string(i);
    if (i > 0) {
      joints[i].parent = "j" + std::to_string(i - 1);
      joints[i].offset = Eigen::Vector3d(1, 0, 0);
      joints[i].dofs.push_back(Dof(Eigen::Vector3d::UnitZ(), -1, 1));
    }
  }
  // Given leaf first: the order must still come out root first.
  std::reverse(joints.begin(), joints.end());
  Skeleton skeleton;
  std::string error;
  ASSERT_TRUE(Skeleton::Create("chain", joints, &skeleton, &error)) << error;
  ASSERT_EQ(skeleton.num_joints(), kJoints);
  const int leaf = skeleton.FindJoint("j99999");
  EXPECT_EQ(leaf, kJoints - 1);
  EXPECT_EQ(skeleton.FindJoint("j54321"), 54321);
  EXPECT_EQ(skeleton.num_moving_ancestors(leaf), kJoints - 2);
  const std::vector<int> chain = skeleton.position_chain(leaf);
  ASSERT_EQ(chain.size(), static_cast<size_t>(kJoints - 1));
  for (int k = 0; k < kJoints - 1; ++k) {
    ASSERT_EQ(chain[k], skeleton.position_frame(k + 1));
  }
  const std::vector<int> ancestors = skeleton.moving_ancestors(leaf);
  ASSERT_EQ(ancestors.size(), static_cast<size_t>(kJoints - 2));
  EXPECT_EQ(ancestors.front(), 1);
  EXPECT_EQ(ancestors.back(), kJoints - 2);
}

TEST(Skeleton, DataSkeletonsHaveThePapersDofCounts) {
  struct Case {
    const char* file;
    int joints;
    int rotational_dofs;
    int end_effectors;
  };
  // data/README.md: hand 26 DOF = 6 + 20, body 39 = 6 + 33.
  for (const Case& c :
       {Case{"hand.json", 21, 20, 5}, Case{"body.json", 21, 33, 5}}) {
    Skeleton skeleton;
    std::string error;
    ASSERT_TRUE(LoadSkeletonJson(ProjectDataPath(c.file), &skeleton, &error))
        << error;
    EXPECT_EQ(skeleton.num_joints(), c.joints) << c.file;
    EXPECT_EQ(skeleton.num_dofs(), c.rotational_dofs) << c.file;
    int ends = 0;
    int frames = 0;
    for (int j = 0; j < skeleton.num_joints(); ++j) {
      ends += skeleton.IsEndEffector(j) ? 1 : 0;
      frames += std::max(1, skeleton.num_dofs_of(j));
    }
    EXPECT_EQ(ends, c.end_effectors) << c.file;
    EXPECT_EQ(skeleton.num_frames(), frames) << c.file;
  }
}

}  // namespace
}  // namespace ceres_ik
