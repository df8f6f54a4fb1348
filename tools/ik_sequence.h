// ik_tool's sequence mode (docs/sequences.md): motion files to observations,
// SequenceSolver tracking, bone calibration and per-frame export.
#ifndef CERES_IK_TOOLS_IK_SEQUENCE_H_
#define CERES_IK_TOOLS_IK_SEQUENCE_H_

#include <string>
#include <vector>

namespace ceres_ik {

// True if a flag asks for sequence mode: --motion, --sequence or
// --calibrate_bones.
bool SequenceModeRequested();

// The numeric flags defined with the sequence mode (--bvh_mm_per_unit,
// --frame_time, --calibration_prior, --reseed_mm, --reseed_factor): false
// with a message naming the flag when one is NaN or out of range.
bool ValidateSequenceFlags(std::string* error);

// The indices of `num_frames` frames that --frames=START:END:STEP selects
// (all without it). False, with a message naming --frames, on a malformed
// value or an empty selection.
bool SelectFramesByFlag(int num_frames, std::vector<int>* selected,
                        std::string* error);

// Runs sequence mode; returns the process exit code (0, or 1 with a
// one-line "ik_tool: <reason>" on stderr).
int RunSequenceMode();

}  // namespace ceres_ik

#endif  // CERES_IK_TOOLS_IK_SEQUENCE_H_
