// Reading and writing the SDPA sparse format (.dat-s), CSDP/SDPLIB conventions
// (docs/sdp_solver.md Sec. 4).
//
// File layout: optional leading comment lines starting with '"' or '*'; m
// (first token of its line, the rest of the line is ignored); the number of
// blocks (likewise); the block sizes (negative = diagonal LP block); the m
// values c_1..c_m; then one entry per line "matno blkno i j value", 1-based,
// matno 0 = F0. The characters , ( ) { } are separators.
//
// Meaning, as CSDP reads it:  maximise tr(F0 X) s.t. tr(F_i X) = c_i, X >= 0.
// ReadSdpa() therefore returns a Problem with Sense::kMaximize, C = F0,
// A_i = F_i, b = c, and the objective the solver reports equals what csdp
// prints and what SDPLIB lists. WriteSdpa() writes F0 = C for a maximisation
// and F0 = -C for a minimisation (csdp then prints the negated optimum);
// identity sub-blocks become ordinary constraints after the general ones.
//
// Entries with i > j are accepted and mirrored. A repeated (matno, blkno, i,
// j) is an error (CSDP aborts on it). Every error names the file and line.
#ifndef CERES_IK_SDP_SDPA_IO_H_
#define CERES_IK_SDP_SDPA_IO_H_

#include <string>

#include "sdp/problem.h"

namespace ceres_ik {
namespace sdp {

// Sizes ReadSdpa accepts, checked before the problem is allocated: a PSD
// block of at most kMaxSdpaPsdBlockSize rows (a dense n x n matrix of 1e5
// rows is 80 GB; SDPLIB's largest block has 7000) and at most
// kMaxSdpaTotalSize rows over all blocks.
constexpr long kMaxSdpaPsdBlockSize = 100000;
constexpr long long kMaxSdpaTotalSize = 10000000;

// A path that is a directory is an error ("is a directory, not a file").
// Offending tokens are quoted as at most 80 printable characters.
//
// Reads `path`. On failure returns false and sets *error to
// "PATH:LINE: what is wrong"; *problem is then unspecified.
bool ReadSdpa(const std::string& path, Problem* problem, std::string* error);

// Parses `text`; `name` is used in error messages in place of a path.
bool ReadSdpaFromString(const std::string& text, const std::string& name,
                        Problem* problem, std::string* error);

// Writes `problem` (validated first). Values are printed with 17 significant
// digits, so reading the file back gives the same doubles.
bool WriteSdpa(const Problem& problem, const std::string& path,
               std::string* error);
bool WriteSdpaToString(const Problem& problem, std::string* text,
                       std::string* error);

}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_SDP_SDPA_IO_H_
