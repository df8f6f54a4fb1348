#include "ceres_ik/forward_kinematics.h"

#include <cmath>
#include <string>
#include <vector>

#include "ceres/jet.h"
#include "ceres_ik/io/skeleton_json.h"
#include "ceres_ik/pose.h"
#include "ceres_ik/skeleton.h"
#include "ceres_ik/synthetic.h"
#include "gtest/gtest.h"
#include "tests/test_data.h"
#include "tests/test_skeletons.h"

namespace ceres_ik {
namespace {

// Hand-computed cases: a few products of O(1) rotations with O(100) mm
// offsets, so round-off is ~1e-13 mm; 1e-10 mm leaves room and still
// catches any wrong sign, order or axis (those are errors of millimetres).
constexpr double kHandComputedTolerance = 1e-10;
// The brief's tolerance for comparing two FK implementations on whole
// skeletons (chains up to ~10 frames deep, positions ~1000 mm).
constexpr double kFkAgreementMm = 1e-9;
// Rotation matrices of the same chains: dimensionless round-off.
constexpr double kRotationAgreement = 1e-12;
// A Jet's value part runs exactly the double operations.
constexpr double kJetValueTolerance = 1e-12;

// A random tree: each joint hangs from a uniformly chosen earlier joint,
// with 0 to 3 DOF about random (unnormalised) axes, a random rest rotation
// on half of the joints and random limits.
Skeleton RandomTree(uint64_t seed, int num_joints) {
  Random random(seed);
  std::vector<JointSpec> joints;
  joints.push_back(Joint("j0", "", Eigen::Vector3d::Zero()));
  for (int k = 1; k < num_joints; ++k) {
    const int parent = static_cast<int>(random.Next() % k);
    JointSpec joint = Joint(
        "j" + std::to_string(k), "j" + std::to_string(parent),
        Eigen::Vector3d(random.Uniform(-100, 100), random.Uniform(-100, 100),
                        random.Uniform(-100, 100)));
    if (random.Uniform() < 0.5) joint.rest_rotation = random.UnitQuaternion();
    const int num_dofs = static_cast<int>(random.Next() % 4);
    for (int d = 0; d < num_dofs; ++d) {
      joint.dofs.push_back(Dof(random.Uniform(0.2, 3.0) * random.UnitVector(),
                               random.Uniform(-M_PI, 0.0),
                               random.Uniform(0.0, M_PI)));
    }
    joints.push_back(joint);
  }
  return CreateTestSkeleton(joints);
}

// An independent user-view FK (no one-DOF frames, no AxisRotation):
//   world_R_j = world_R_parent * rest_j * AngleAxis(t1, a1) * ...
//   p_j       = p_parent + world_R_parent * offset_j
struct UserViewFk {
  std::vector<Eigen::Vector3d> position;
  std::vector<Eigen::Matrix3d> rotation;
};

UserViewFk ComputeUserViewFk(const Skeleton& skeleton, const Pose& pose) {
  UserViewFk fk;
  const int n = skeleton.num_joints();
  fk.position.resize(n);
  fk.rotation.resize(n);
  for (int j = 0; j < n; ++j) {
    const JointSpec& joint = skeleton.joint(j);
    const int p = skeleton.parent(j);
    if (p < 0) {
      fk.position[j] = pose.world_t_root;
      fk.rotation[j] = pose.world_R_root.normalized().toRotationMatrix();
      continue;
    }
    Eigen::Matrix3d r = fk.rotation[p] * joint.rest_rotation.toRotationMatrix();
    for (size_t k = 0; k < joint.dofs.size(); ++k) {
      const double theta = pose.angles[skeleton.first_dof(j) + k];
      r = r * Eigen::AngleAxisd(theta, joint.dofs[k].axis.normalized())
                  .toRotationMatrix();
    }
    fk.rotation[j] = r;
    fk.position[j] = fk.position[p] + fk.rotation[p] * joint.offset;
  }
  return fk;
}

// Random pose; half of the DOFs are drawn beyond the limits too (FK must not
// care about limits).
Pose RandomAnyPose(const Skeleton& skeleton, Random* random) {
  Pose pose = RandomPose(skeleton, RandomPoseOptions(), random);
  for (double& a : pose.angles) {
    if (random->Uniform() < 0.5) a = random->Uniform(-2.0 * M_PI, 2.0 * M_PI);
  }
  return pose;
}

// Calls check(skeleton, pose) on 5 random poses (RandomAnyPose, seeded
// with `pose_seed` per skeleton) of each of the hand, the body and
// RandomTree(tree_seed, tree_joints).
template <typename Check>
void ForEachTestPose(uint64_t tree_seed, int tree_joints, uint64_t pose_seed,
                     Check check) {
  for (const Skeleton& skeleton :
       {LoadProjectSkeleton("hand.json"), LoadProjectSkeleton("body.json"),
        RandomTree(tree_seed, tree_joints)}) {
    Random random(pose_seed);
    for (int trial = 0; trial < 5; ++trial) {
      check(skeleton, RandomAnyPose(skeleton, &random));
    }
  }
}

void ExpectOneDofFkMatchesUserView(const Skeleton& skeleton, uint64_t seed,
                                   int num_poses) {
  Random random(seed);
  for (int trial = 0; trial < num_poses; ++trial) {
    const Pose pose = RandomAnyPose(skeleton, &random);
    const UserViewFk expected = ComputeUserViewFk(skeleton, pose);
    ForwardKinematicsData<double> data;
    ComputeForwardKinematics(skeleton, pose, &data);
    const std::vector<Eigen::Vector3d> positions =
        JointPositions(skeleton, pose);
    ASSERT_EQ(static_cast<int>(positions.size()), skeleton.num_joints());
    for (int j = 0; j < skeleton.num_joints(); ++j) {
      EXPECT_LT((positions[j] - expected.position[j]).norm(), kFkAgreementMm)
          << skeleton.name() << " joint " << skeleton.joint(j).name;
      EXPECT_LT((data.world_p_frame[skeleton.position_frame(j)] -
                 expected.position[j])
                    .norm(),
                kFkAgreementMm);
      EXPECT_LT((data.world_R_frame[skeleton.rotation_frame(j)] -
                 expected.rotation[j])
                    .cwiseAbs()
                    .maxCoeff(),
                kRotationAgreement)
          << skeleton.name() << " joint " << skeleton.joint(j).name;
    }
  }
}

TEST(ForwardKinematics, PlanarTwoLinkArm) {
  constexpr double kL1 = 300.0, kL2 = 250.0;
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  const Skeleton arm = CreateTestSkeleton(
      {Joint("base", "", Eigen::Vector3d::Zero()),
       Joint("shoulder", "base", Eigen::Vector3d::Zero(), {Dof(z)}),
       Joint("elbow", "shoulder", {kL1, 0, 0}, {Dof(z)}),
       Joint("hand", "elbow", {kL2, 0, 0})});
  const double a1 = 0.7, a2 = -1.9;
  Pose pose = Pose::Zero(arm);
  pose.angles = {a1, a2};
  const std::vector<Eigen::Vector3d> x = JointPositions(arm, pose);
  const Eigen::Vector3d elbow(kL1 * std::cos(a1), kL1 * std::sin(a1), 0.0);
  const Eigen::Vector3d hand =
      elbow +
      Eigen::Vector3d(kL2 * std::cos(a1 + a2), kL2 * std::sin(a1 + a2), 0.0);
  EXPECT_LT(x[arm.FindJoint("shoulder")].norm(), kHandComputedTolerance);
  EXPECT_LT((x[arm.FindJoint("elbow")] - elbow).norm(), kHandComputedTolerance);
  EXPECT_LT((x[arm.FindJoint("hand")] - hand).norm(), kHandComputedTolerance);

  // Right angles: the hand ends at (0, L1 + L2) then at (-L2, L1).
  pose.angles = {M_PI / 2, 0.0};
  EXPECT_LT(
      (JointPositions(arm, pose)[3] - Eigen::Vector3d(0, kL1 + kL2, 0)).norm(),
      kHandComputedTolerance);
  pose.angles = {M_PI / 2, M_PI / 2};
  EXPECT_LT(
      (JointPositions(arm, pose)[3] - Eigen::Vector3d(-kL2, kL1, 0)).norm(),
      kHandComputedTolerance);
}

TEST(ForwardKinematics, RestRotation) {
  // The joint's frame is turned 90 degrees about z in its parent, then it
  // flexes about its own x; its child sits L along its own y.
  constexpr double kL = 40.0;
  JointSpec joint =
      Joint("j", "root", {10, 0, 0}, {Dof(Eigen::Vector3d::UnitX())});
  joint.rest_rotation =
      Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  const Skeleton skeleton =
      CreateTestSkeleton({Joint("root", "", Eigen::Vector3d::Zero()), joint,
                          Joint("tip", "j", {0, kL, 0})});
  const double t = 0.4;
  Pose pose = Pose::Zero(skeleton);
  pose.angles = {t};
  // Rx(t) (0, L, 0) = (0, L cos t, L sin t); Rz(90) (x, y, z) = (-y, x, z).
  const Eigen::Vector3d tip =
      Eigen::Vector3d(10, 0, 0) +
      Eigen::Vector3d(-kL * std::cos(t), 0.0, kL * std::sin(t));
  const std::vector<Eigen::Vector3d> x = JointPositions(skeleton, pose);
  EXPECT_LT((x[1] - Eigen::Vector3d(10, 0, 0)).norm(), kHandComputedTolerance);
  EXPECT_LT((x[2] - tip).norm(), kHandComputedTolerance);
}

TEST(ForwardKinematics, ThreeDofJointIsIntrinsic) {
  // Axes z then x, 90 degrees each, child at L along y.
  //   intrinsic Rz Rx (0, L, 0) = Rz (0, 0, L) = (0, 0, L);
  //   extrinsic Rx Rz (0, L, 0) = Rx (-L, 0, 0) = (-L, 0, 0).
  constexpr double kL = 50.0;
  const Skeleton two = CreateTestSkeleton(
      {Joint("root", "", Eigen::Vector3d::Zero()),
       Joint("j", "root", Eigen::Vector3d::Zero(),
             {Dof(Eigen::Vector3d::UnitZ()), Dof(Eigen::Vector3d::UnitX())}),
       Joint("tip", "j", {0, kL, 0})});
  Pose pose = Pose::Zero(two);
  pose.angles = {M_PI / 2, M_PI / 2};
  EXPECT_LT((JointPositions(two, pose)[2] - Eigen::Vector3d(0, 0, kL)).norm(),
            kHandComputedTolerance);

  // A general 3-DOF joint with a rest rotation: R = Rrest K1 K2 K3.
  const Eigen::Vector3d a1 = Eigen::Vector3d(1, 2, 3).normalized();
  const Eigen::Vector3d a2 = Eigen::Vector3d(-1, 0.5, 0.2).normalized();
  const Eigen::Vector3d a3 = Eigen::Vector3d::UnitY();
  const Eigen::Quaterniond rest(
      Eigen::AngleAxisd(0.8, Eigen::Vector3d(0, 1, 1).normalized()));
  JointSpec joint = Joint("j", "root", {5, 6, 7}, {Dof(a1), Dof(a2), Dof(a3)});
  joint.rest_rotation = rest;
  const Eigen::Vector3d tip_offset(0, 30, 10);
  const Skeleton three =
      CreateTestSkeleton({Joint("root", "", Eigen::Vector3d::Zero()), joint,
                          Joint("tip", "j", tip_offset)});
  Pose pose3 = Pose::Zero(three);
  pose3.angles = {0.3, -1.1, 2.0};
  const Eigen::Matrix3d r = rest.toRotationMatrix() *
                            Eigen::AngleAxisd(0.3, a1).toRotationMatrix() *
                            Eigen::AngleAxisd(-1.1, a2).toRotationMatrix() *
                            Eigen::AngleAxisd(2.0, a3).toRotationMatrix();
  ForwardKinematicsData<double> data;
  ComputeForwardKinematics(three, pose3, &data);
  EXPECT_LT(
      (data.world_R_frame[three.rotation_frame(1)] - r).cwiseAbs().maxCoeff(),
      kRotationAgreement);
  EXPECT_LT((JointPositions(three, pose3)[2] -
             (Eigen::Vector3d(5, 6, 7) + r * tip_offset))
                .norm(),
            kHandComputedTolerance);
}

TEST(ForwardKinematics, RootTranslationAndRotation) {
  const Skeleton skeleton = CreateTestSkeleton(
      {Joint("root", "", Eigen::Vector3d::Zero()),
       Joint("a", "root", {5, 0, 0}), Joint("b", "a", {0, 0, 2})});
  Pose pose = Pose::Zero(skeleton);
  pose.world_t_root = Eigen::Vector3d(10, 20, 30);
  // 90 degrees about z: x -> y.
  pose.world_R_root =
      Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  std::vector<Eigen::Vector3d> x = JointPositions(skeleton, pose);
  EXPECT_LT((x[0] - Eigen::Vector3d(10, 20, 30)).norm(),
            kHandComputedTolerance);
  EXPECT_LT((x[1] - Eigen::Vector3d(10, 25, 30)).norm(),
            kHandComputedTolerance);
  EXPECT_LT((x[2] - Eigen::Vector3d(10, 25, 32)).norm(),
            kHandComputedTolerance);
  // An unnormalised quaternion is the same rotation.
  pose.world_R_root.coeffs() *= 3.0;
  x = JointPositions(skeleton, pose);
  EXPECT_LT((x[2] - Eigen::Vector3d(10, 25, 32)).norm(),
            kHandComputedTolerance);
}

TEST(ForwardKinematics, AxisRotationIsRodrigues) {
  Random random(11);
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::Vector3d a = random.UnitVector();
    const double theta = random.Uniform(-4.0, 4.0);
    const Eigen::Matrix3d k =
        AxisRotation<double>(a, std::cos(theta), std::sin(theta));
    EXPECT_LT((k - Eigen::AngleAxisd(theta, a).toRotationMatrix())
                  .cwiseAbs()
                  .maxCoeff(),
              kRotationAgreement);
  }
}

TEST(ForwardKinematics, OneDofConversionPreservesFkOnHand) {
  ExpectOneDofFkMatchesUserView(LoadProjectSkeleton("hand.json"), 1, 20);
}

TEST(ForwardKinematics, OneDofConversionPreservesFkOnBody) {
  ExpectOneDofFkMatchesUserView(LoadProjectSkeleton("body.json"), 2, 20);
}

TEST(ForwardKinematics, OneDofConversionPreservesFkOnRandomTrees) {
  for (uint64_t seed = 100; seed < 110; ++seed) {
    ExpectOneDofFkMatchesUserView(RandomTree(seed, 25), seed, 5);
  }
}

TEST(ForwardKinematics, JetFkEqualsDoubleFk) {
  using Jet = ceres::Jet<double, 3>;
  ForEachTestPose(7, 20, 5, [](const Skeleton& skeleton, const Pose& pose) {
    ForwardKinematicsData<double> expected;
    ComputeForwardKinematics(skeleton, pose, &expected);
    // Seed the derivative parts with the root translation: dp/dt = I.
    Jet t[3], q[4];
    for (int k = 0; k < 3; ++k) t[k] = Jet(pose.world_t_root[k], k);
    for (int k = 0; k < 4; ++k) q[k] = Jet(pose.world_R_root.coeffs()[k]);
    std::vector<Jet> angles;
    for (double a : pose.angles) angles.push_back(Jet(a));
    ForwardKinematicsData<Jet> data;
    ComputeForwardKinematics<Jet>(skeleton, t, q, angles.data(), &data);
    ASSERT_EQ(data.world_p_frame.size(), expected.world_p_frame.size());
    for (int f = 0; f < skeleton.num_frames(); ++f) {
      for (int r = 0; r < 3; ++r) {
        EXPECT_NEAR(data.world_p_frame[f][r].a, expected.world_p_frame[f][r],
                    kJetValueTolerance);
        for (int c = 0; c < 3; ++c) {
          EXPECT_NEAR(data.world_R_frame[f](r, c).a,
                      expected.world_R_frame[f](r, c), kJetValueTolerance);
          EXPECT_EQ(data.world_p_frame[f][r].v[c], r == c ? 1.0 : 0.0);
        }
      }
    }
  });
}

TEST(ForwardKinematics, ChainJointPositionEqualsFullFk) {
  using Jet = ceres::Jet<double, 2>;
  ForEachTestPose(8, 30, 6, [](const Skeleton& skeleton, const Pose& pose) {
    const std::vector<Eigen::Vector3d> expected =
        JointPositions(skeleton, pose);
    const Eigen::Matrix3d world_R_root =
        pose.world_R_root.normalized().toRotationMatrix();
    for (int j = 0; j < skeleton.num_joints(); ++j) {
      std::vector<const double*> joint_angles;
      for (int a : skeleton.moving_ancestors(j)) {
        joint_angles.push_back(pose.angles.data() + skeleton.first_dof(a));
      }
      const Eigen::Vector3d x =
          ChainJointPosition<double>(skeleton, j, pose.world_t_root.data(),
                                     world_R_root, joint_angles.data());
      EXPECT_LT((x - expected[j]).norm(), kFkAgreementMm)
          << skeleton.name() << " joint " << skeleton.joint(j).name;

      // And on Jets (as the auto-diff residual runs it).
      std::vector<Jet> angle_jets;
      for (double a : pose.angles) angle_jets.push_back(Jet(a));
      std::vector<const Jet*> jet_angles;
      for (int a : skeleton.moving_ancestors(j)) {
        jet_angles.push_back(angle_jets.data() + skeleton.first_dof(a));
      }
      const Jet t[3] = {Jet(pose.world_t_root[0]), Jet(pose.world_t_root[1]),
                        Jet(pose.world_t_root[2])};
      const Matrix3<Jet> r = world_R_root.cast<Jet>();
      const Vector3<Jet> xj =
          ChainJointPosition<Jet>(skeleton, j, t, r, jet_angles.data());
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(xj[k].a, x[k], kJetValueTolerance);
      }
    }
  });
}

}  // namespace
}  // namespace ceres_ik
