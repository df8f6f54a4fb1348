// BVH (Biovision Hierarchy) motion files: import of the hierarchy and the
// motion, and export of fitted motion that DCC tools (Blender) open.
//
// Import. HIERARCHY: ROOT / JOINT / End Site blocks with OFFSET and CHANNELS.
// BVH forward kinematics, for joint j with parent p and channels c_1..c_n:
//
//   world_T_j = world_T_p * Translation(OFFSET_j) * R(c_1) R(c_2) ... R(c_n)
//
// (rotations intrinsic, in the file's order; positions only on the ROOT).
// This is exactly the skeleton model of skeleton.h, so:
//
//   * each non-root JOINT becomes a joint with offset OFFSET (mm) and one DOF
//     per rotation channel about the channel's axis, in the file's order,
//     named "Xrotation", "Yrotation" or "Zrotation"; limits [-pi, pi] unless
//     BvhImportOptions::limits_path overrides them (limits_file.h);
//   * a non-root JOINT with a position channel is rejected: the model has no
//     translational DOF below the root (paper Sec. 3.1);
//   * the ROOT becomes the skeleton root (0 DOF, zero offset); its channels
//     go to the pose: world_t_root = OFFSET + (Xposition, Yposition,
//     Zposition) and world_R_root = product of its rotation channels in file
//     order. Translation is applied before rotation wherever the position
//     channels appear in the list;
//   * an End Site becomes a 0-DOF joint named "<parent>_end" (with a numeric
//     suffix if that name is taken).
//
// MOTION: "Frames: N", "Frame Time: t", then N x (number of channels) values
// (line breaks between values are not significant). Rotation values (deg)
// are converted to radians and wrapped into [-pi, pi] (same FK).
//
// Export (WriteBvh). Every skeleton can be written:
//   * the root gets CHANNELS 6 Xposition Yposition Zposition Zrotation
//     Xrotation Yrotation (OFFSET 0 0 0);
//   * a joint without a rest rotation whose DOF axes are all coordinate axes
//     (+-x, +-y, +-z) is written directly: one rotation channel per DOF, in
//     DOF order (a negative axis writes the negated angle);
//   * any other joint (rest rotation, or an oblique axis) is written with the
//     local rotation parent_R_joint = parent_R_rest K(a_1, theta_1) ...
//     decomposed per frame into Zrotation Xrotation Yrotation channels;
//   * from the second frame on, every rotation channel is chosen among the
//     equivalent values (the two Z-X-Y triples of a rotation, any angle +-
//     360 deg) nearest the previous frame's, unwrapped: a channel steps by
//     about as much as its rotation moves, with no Euler flips, so curves
//     can be interpolated and filtered (values may leave [-180, 180]);
//   * a joint without children and without DOF becomes an End Site (its name
//     is lost; import names it "<parent>_end"); a joint without children
//     but with DOF becomes a JOINT with an End Site at OFFSET 0 0 0.
// So import -> export -> import reproduces the FK of every joint (to
// round-off) and, for BVH-imported skeletons, the joints and DOFs too.
//
// Lengths: BVH has no unit; `mm_per_unit` of the options says what one file
// unit is (1 = the file is in mm, 10 = cm, 25.4 = inches).
#ifndef CERES_IK_IO_BVH_H_
#define CERES_IK_IO_BVH_H_

#include <string>
#include <vector>

#include "ceres_ik/pose.h"
#include "ceres_ik/skeleton.h"

namespace ceres_ik {

struct BvhImportOptions {
  // Millimetres per file length unit. > 0.
  double mm_per_unit = 1.0;
  // Optional limits file (limits_file.h) applied to the imported skeleton;
  // empty: every DOF has [-pi, pi].
  std::string limits_path;
  // Name of the skeleton; empty: the ROOT's name.
  std::string skeleton_name;
};

// The MOTION section: one pose per frame.
struct BvhMotion {
  std::vector<Pose> poses;
  double frame_time_s = 0.0;  // "Frame Time", seconds per frame.
};

// Reads `path`. On malformed input returns false with "path:line: message"
// and leaves the outputs unspecified; never crashes. `motion` may be null
// (the MOTION section is then still validated).
bool LoadBvh(const std::string& path, const BvhImportOptions& options,
             Skeleton* skeleton, BvhMotion* motion, std::string* error);
// As above from text; `source` names it in messages.
bool ParseBvh(const std::string& text, const std::string& source,
              const BvhImportOptions& options, Skeleton* skeleton,
              BvhMotion* motion, std::string* error);

struct BvhExportOptions {
  // Millimetres per file length unit (the file is in mm / mm_per_unit). > 0.
  double mm_per_unit = 1.0;
};

// Writes `skeleton` and `poses` (each valid for the skeleton) as BVH text.
// False with a message if a pose is invalid or frame_time_s <= 0.
bool FormatBvh(const Skeleton& skeleton, const std::vector<Pose>& poses,
               double frame_time_s, const BvhExportOptions& options,
               std::string* text, std::string* error);
// Writes the file at `path`.
bool WriteBvh(const Skeleton& skeleton, const std::vector<Pose>& poses,
              double frame_time_s, const std::string& path, std::string* error);
bool WriteBvh(const Skeleton& skeleton, const std::vector<Pose>& poses,
              double frame_time_s, const BvhExportOptions& options,
              const std::string& path, std::string* error);

}  // namespace ceres_ik

#endif  // CERES_IK_IO_BVH_H_
