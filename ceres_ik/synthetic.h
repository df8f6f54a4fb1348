// Seeded synthetic experiments as in the paper's Sec. 5: random poses within
// the joint limits, their FK as observations, and the noise model of
// Sec. 5.3 (uniform random direction, magnitude uniform in [0, r_max]).
//
// All randomness goes through Random, a small portable generator, so a seed
// gives the same poses on every platform and standard library.
#ifndef CERES_IK_SYNTHETIC_H_
#define CERES_IK_SYNTHETIC_H_

#include <cstdint>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "ceres_ik/observations.h"
#include "ceres_ik/pose.h"
#include "ceres_ik/skeleton.h"

namespace ceres_ik {

// SplitMix64: tiny, fast, and identical everywhere (unlike std::
// distributions, whose output is implementation-defined).
class Random {
 public:
  explicit Random(uint64_t seed) : state_(seed) {}
  uint64_t Next();
  double Uniform();                            // [0, 1).
  double Uniform(double lower, double upper);  // [lower, upper].
  double Normal();                             // Standard normal (Box-Muller).
  Eigen::Vector3d UnitVector();                // Uniform on the sphere.
  Eigen::Quaterniond UnitQuaternion();         // Uniform on SO(3).

 private:
  uint64_t state_;
};

struct RandomPoseOptions {
  // Root translation drawn per axis uniformly in [-range, range] (mm).
  double root_translation_range_mm = 100.0;
  // Draw the root rotation uniformly on SO(3) (else identity).
  bool random_root_rotation = true;
};

// Every DOF uniform within its limits.
Pose RandomPose(const Skeleton& skeleton, const RandomPoseOptions& options,
                Random* random);

// Observations of `joints` at their FK positions in `pose`, each displaced by
// r * d, d uniform on the unit sphere, r uniform in [0, noise_r_max_mm]
// (paper Sec. 5.3). noise_r_max_mm = 0 gives exact observations.
Observations SyntheticObservations(const Skeleton& skeleton, const Pose& pose,
                                   const std::vector<int>& joints,
                                   double noise_r_max_mm, Random* random);

// A smooth motion: angles, root translation and rotation (slerp)
// interpolated between `num_keys` RandomPose keys, `frames_per_key` frames
// from each key to the next ((num_keys - 1) * frames_per_key poses). The
// limits are intervals, so every interpolated angle is within them too.
std::vector<Pose> SmoothRandomMotion(const Skeleton& skeleton,
                                     const RandomPoseOptions& options,
                                     int num_keys, int frames_per_key,
                                     Random* random);

}  // namespace ceres_ik

#endif  // CERES_IK_SYNTHETIC_H_
