#include "ceres_ik/synthetic.h"

#include <cmath>

#include "ceres_ik/forward_kinematics.h"

namespace ceres_ik {

uint64_t Random::Next() {
  uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

double Random::Uniform() {
  // 53 random mantissa bits.
  return static_cast<double>(Next() >> 11) * (1.0 / 9007199254740992.0);
}

double Random::Uniform(double lower, double upper) {
  return lower + (upper - lower) * Uniform();
}

double Random::Normal() {
  // Box-Muller; 1 - Uniform() is in (0, 1] so the log is finite.
  const double u = 1.0 - Uniform();
  const double v = Uniform();
  return std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * M_PI * v);
}

Eigen::Vector3d Random::UnitVector() {
  // z uniform in [-1, 1] and a uniform azimuth: uniform on the sphere
  // (Archimedes' hat-box theorem).
  const double z = Uniform(-1.0, 1.0);
  const double phi = Uniform(0.0, 2.0 * M_PI);
  const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
  return Eigen::Vector3d(r * std::cos(phi), r * std::sin(phi), z);
}

Eigen::Quaterniond Random::UnitQuaternion() {
  // Shoemake's uniform random rotation.
  const double u1 = Uniform(), u2 = Uniform(), u3 = Uniform();
  const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
  return Eigen::Quaterniond(
      b * std::cos(2.0 * M_PI * u3), a * std::sin(2.0 * M_PI * u2),
      a * std::cos(2.0 * M_PI * u2), b * std::sin(2.0 * M_PI * u3));
}

Pose RandomPose(const Skeleton& skeleton, const RandomPoseOptions& options,
                Random* random) {
  Pose pose = Pose::Zero(skeleton);
  const double r = options.root_translation_range_mm;
  for (int k = 0; k < 3; ++k) pose.world_t_root[k] = random->Uniform(-r, r);
  if (options.random_root_rotation) {
    pose.world_R_root = random->UnitQuaternion();
  }
  for (int i = 0; i < skeleton.num_dofs(); ++i) {
    pose.angles[i] =
        random->Uniform(skeleton.dof(i).lower, skeleton.dof(i).upper);
  }
  return pose;
}

Observations SyntheticObservations(const Skeleton& skeleton, const Pose& pose,
                                   const std::vector<int>& joints,
                                   double noise_r_max_mm, Random* random) {
  const std::vector<Eigen::Vector3d> x = JointPositions(skeleton, pose);
  Observations observations;
  for (int j : joints) {
    JointObservation o;
    o.joint = j;
    o.position = x[j];
    if (noise_r_max_mm > 0.0) {
      const Eigen::Vector3d d = random->UnitVector();
      o.position += random->Uniform(0.0, noise_r_max_mm) * d;
    }
    observations.joints.push_back(o);
  }
  return observations;
}

std::vector<Pose> SmoothRandomMotion(const Skeleton& skeleton,
                                     const RandomPoseOptions& options,
                                     int num_keys, int frames_per_key,
                                     Random* random) {
  std::vector<Pose> keys;
  for (int k = 0; k < num_keys; ++k) {
    keys.push_back(RandomPose(skeleton, options, random));
  }
  std::vector<Pose> motion;
  for (int k = 0; k + 1 < num_keys; ++k) {
    for (int i = 0; i < frames_per_key; ++i) {
      const double t = static_cast<double>(i) / frames_per_key;
      Pose pose = keys[k];
      for (int d = 0; d < skeleton.num_dofs(); ++d) {
        pose.angles[d] =
            (1 - t) * keys[k].angles[d] + t * keys[k + 1].angles[d];
      }
      pose.world_t_root =
          (1 - t) * keys[k].world_t_root + t * keys[k + 1].world_t_root;
      pose.world_R_root =
          keys[k].world_R_root.slerp(t, keys[k + 1].world_R_root);
      motion.push_back(pose);
    }
  }
  return motion;
}

}  // namespace ceres_ik
