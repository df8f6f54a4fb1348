// Fixed skeletons the fuzz targets of the skeleton-dependent readers
// (observations, limits, AMC) parse against.
#ifndef CERES_IK_TESTS_FUZZ_FUZZ_SKELETONS_H_
#define CERES_IK_TESTS_FUZZ_FUZZ_SKELETONS_H_

#include <cstdlib>
#include <string>

#include "ceres_ik/io/asf_amc.h"
#include "ceres_ik/io/skeleton_json.h"

namespace ceres_ik {
namespace fuzz {

// A two-finger hand: wrist, two chains of three joints with 1-2 DOF each.
constexpr char kHandJson[] = R"({
  "name": "fuzz_hand",
  "joints": [
    {"name": "wrist"},
    {"name": "index_mcp", "parent": "wrist", "offset": [20, 90, 0],
     "dofs": [{"name": "flexion", "axis": [1, 0, 0], "limits": [-30, 90]},
              {"name": "abduction", "axis": [0, 0, 1], "limits": [-20, 20]}]},
    {"name": "index_pip", "parent": "index_mcp", "offset": [0, 40, 0],
     "dofs": [{"name": "flexion", "axis": [1, 0, 0], "limits": [0, 110]}]},
    {"name": "index_tip", "parent": "index_pip", "offset": [0, 30, 0]},
    {"name": "thumb_mcp", "parent": "wrist", "offset": [30, 20, 10],
     "rest_rotation": {"axis": [0, 0, 1], "angle": -40},
     "dofs": [{"name": "flexion", "axis": [1, 0, 0], "limits": [-10, 60]}]},
    {"name": "thumb_tip", "parent": "thumb_mcp", "offset": [0, 45, 0]}
  ]
})";

// Two bones below the root, CMU units (length 0.45, degrees).
constexpr char kSmallAsf[] = R"(:version 1.10
:name fuzz
:units
  mass 1.0
  length 0.45
  angle deg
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

inline const Skeleton& HandSkeleton() {
  static const Skeleton* skeleton = [] {
    auto* s = new Skeleton;
    std::string error;
    if (!ParseSkeletonJson(kHandJson, "fuzz_hand.json", s, &error)) {
      std::abort();
    }
    return s;
  }();
  return *skeleton;
}

inline const AsfSkeleton& SmallAsf() {
  static const AsfSkeleton* asf = [] {
    auto* a = new AsfSkeleton;
    std::string error;
    if (!ParseAsf(kSmallAsf, "fuzz.asf", AsfImportOptions(), a, &error)) {
      std::abort();
    }
    return a;
  }();
  return *asf;
}

}  // namespace fuzz
}  // namespace ceres_ik

#endif  // CERES_IK_TESTS_FUZZ_FUZZ_SKELETONS_H_
