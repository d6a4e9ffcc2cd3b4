// Label-swap repair and ghost clearing for labelled marker trajectories, from the rigidity of
// body segments: markers on one segment keep their distances (up to skin motion).
//
// 1. Reference distances: for every pair of markers on one segment, the median of their
//    distance over the frames where both are seen (robust to the swapped and ghost frames as
//    long as those are a minority); pairs seen together in fewer than min_covisible_frames
//    frames get none.
// 2. A distance is "bad" in a frame when it deviates from its reference by more than
//    tolerance_m. In each frame, a marker with a bad distance is tried against every other seen
//    marker (on any segment): exchanging their two positions is a swap when afterwards neither
//    has any bad distance (each with at least one neighbour to check) and they are more than
//    tolerance_m apart (closer, the labels cannot be told apart and exchanging changes nothing).
//    The exchange that mends the most bad distances (then the best-fitting) is made first and
//    the frame judged again, since one wrong marker also spoils its neighbours' distances; each
//    marker takes part in at most one swap per frame.
// 3. Frames of one pair form runs. Two runs of a pair are joined when nothing between them
//    speaks against the swap going on: each frame between is ambiguous (exchanging is not worse
//    than leaving: the two markers close together, or nothing to check them against) or lacks
//    one of the two (exchanging then moves the one sample to the other label), and no jump
//    signature (below) larger than tolerance_m shows the labels switching back. A run's ends
//    may then grow by at most end_search_s over ambiguous frames, and each end is put at the
//    frame with the largest jump signature: the raw tracks' frame-to-frame step longest, and
//    the crossed step (one label's sample to the other's next sample) shortest, where the
//    labels switched. The positions of the pair are then exchanged over each run; a marker in
//    two overlapping runs keeps the longer.
// 4. Ghosts (mislabels without a partner): after the swaps, a marker whose distances disagree
//    with more than half of its seen neighbours (at least 2, so that the culprit can be named)
//    in a frame is a ghost there. The worst such marker of a segment is set aside and the others
//    judged again, so two ghosts on one segment do not condemn its good markers. With
//    clear_unresolved the ghost frames are cleared to NaN (gap filling then treats them as
//    gaps); without it they are only reported.
//
// Frame numbers in the report are row indices of `positions` (0-based). The default tolerance
// of 3 cm is far above marker noise (about 1 mm) and above most skin sliding over a segment.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "sh/io/markers.h"

namespace sh::mocap {

struct SwapOptions {
  bool enabled = true;  // read by clean_markers
  double tolerance_m = 0.03;
  int min_covisible_frames = 10;
  double end_search_s = 0.1;  // how far a run may grow over ambiguous frames
  bool clear_unresolved = true;
};

struct SwapEvent {
  int marker_a = -1, marker_b = -1;  // marker_a < marker_b
  int first_frame = 0, last_frame = 0;
  int frames() const { return last_frame - first_frame + 1; }
};

struct GhostRun {
  int marker = -1;
  int first_frame = 0, last_frame = 0;
  int frames() const { return last_frame - first_frame + 1; }
};

struct SwapReport {
  std::vector<SwapEvent> swaps;  // repaired, in order of first frame
  std::vector<GhostRun> ghosts;  // runs of ghost frames, in marker then frame order
  bool ghosts_cleared = false;   // options.clear_unresolved
  // Per marker (index as in the trajectories):
  std::vector<int> swap_events, frames_swapped, ghost_runs, ghost_frames;
};

// Throws std::invalid_argument naming the option that is out of range.
void validate(const SwapOptions& options);

// M x M reference distances (NaN for pairs on different or unknown segments, or rarely seen
// together), as in step 1.
Eigen::MatrixXd reference_distances(const io::MarkerTrajectories& trajectories,
                                    const std::vector<int>& segment, int min_covisible_frames = 10);

// segment[m] is the rigid segment of marker m (e.g. its SMPL-X joint); a negative id means
// unknown (such markers are never checked, and never swap partners). Throws
// std::invalid_argument when segment.size() differs from the marker count, positions is not
// T x 3M, the rate is not positive, or an option is out of range.
SwapReport repair_swaps(io::MarkerTrajectories* trajectories, const std::vector<int>& segment,
                        const SwapOptions& options = {});

}  // namespace sh::mocap
