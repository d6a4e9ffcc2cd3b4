// Gap filling of labelled marker trajectories: short gaps by a cubic spline, longer ones by
// rigid-body (cluster) fill from markers on the same segment, the rest left and reported.
//
// A gap is a maximal run of NaN frames of one marker. Frame numbers here are row indices of
// `positions` (0-based), not the file's frame numbers.
//
// * Spline: a gap of at most spline_max_gap_s between two valid samples is filled by the
//   least-squares cubic through the valid samples within spline_context_s on each side of it.
//   It follows the trend through the noise rather than passing exactly through the two samples
//   beside the gap (an interpolating curve would carry their noise, and a noisy end tangent,
//   across the whole gap); on smooth noise-free data the two agree. With fewer than two samples
//   on a side the fill is the straight line between the samples beside the gap. Gaps touching
//   the clip's first or last frame are never spline-filled (that would be extrapolation).
// * Rigid: a gap of at most rigid_max_gap_s (or a short one at a clip end) is filled from the
//   other markers of the marker's segment. On each side of the gap, the marker and the
//   neighbours seen with it in the nearest frame form a template shape, averaged over the
//   frames within rigid_reference_s of the gap where the marker is seen (each aligned onto the
//   nearest by its neighbours), so that one frame's noise does not offset the whole fill. In
//   each gap frame the template's neighbours seen there (at least rigid_min_neighbours, not all
//   on a line) give the rigid motion from the template (Kabsch: least-squares rotation by SVD),
//   which carries the marker. The two sides' fills are blended linearly across the gap so the
//   fill meets the samples at both ends; at a clip end the one side is used. The fill carries
//   the neighbours' frame-to-frame noise, magnified by the lever arm from their centroid to the
//   marker, so it is then smoothed by a local quadratic least-squares fit over rigid_smoothing_s
//   either side (over the fill and the samples beside the gap; at 120 Hz a 13-frame window,
//   which passes motion below about 12 Hz, as the low-pass that follows does). A gap with a
//   frame that neither side can fill is left whole. Spline fills are done first and count as
//   seen for rigid fills; rigid fills do not feed other rigid fills.
// * Left: longer gaps, and gaps lacking neighbours or a reference frame (a marker never seen).
//
// Defaults: the max spline gap of 0.1 s is 10 frames at 100 Hz (C3D's customary maximum
// interpolation gap, body-data-mocap.md 3.3) and 12 at 120 Hz; 0.5 s bounds how far a fill is
// carried from the frames it was referenced in (skin sliding grows with it); 3 neighbours is
// the least that fixes a rigid motion. The context, reference and smoothing spans were tuned
// on synthetic rigid segments with 2 mm noise (tests/mocap/clean_test.cpp): longer spans gain
// little and smooth real motion more. Windows count at least one frame (two for the spline
// context).
#pragma once

#include <vector>

#include "sh/io/markers.h"

namespace sh::mocap {

struct GapFillOptions {
  bool enabled = true;  // read by clean_markers
  double spline_max_gap_s = 0.1;
  double rigid_max_gap_s = 0.5;
  double spline_context_s = 0.07;  // samples each side the cubic is fitted to (8 at 120 Hz)
  int rigid_min_neighbours = 3;
  double rigid_reference_s = 0.25;  // frames averaged into each side's template (30 at 120 Hz)
  double rigid_smoothing_s = 0.05;  // half-window of the quadratic smoothing of rigid fills
};

enum class GapOutcome { kSpline, kRigid, kLeftTooLong, kLeftTooFewNeighbours };
const char* gap_outcome_name(GapOutcome outcome);  // "spline", "rigid", "too_long", ...

struct Gap {
  int marker = -1;
  int first_frame = 0;  // first missing row
  int last_frame = 0;   // last missing row
  GapOutcome outcome = GapOutcome::kLeftTooLong;
  int frames() const { return last_frame - first_frame + 1; }
};

struct GapReport {
  std::vector<Gap> gaps;  // every gap found, in marker then frame order
  // Per marker (index as in the trajectories):
  std::vector<int> gaps_found, gaps_spline, gaps_rigid, gaps_left;
  std::vector<int> frames_spline, frames_rigid, frames_left;
};

// Throws std::invalid_argument naming the option that is out of range.
void validate(const GapFillOptions& options);

// The gaps of every marker, all marked kLeftTooLong (nothing is decided or filled).
std::vector<Gap> find_gaps(const io::MarkerTrajectories& trajectories);

// segment[m] is the rigid segment marker m rides on (e.g. its SMPL-X joint); markers with the
// same id move rigidly together, a negative id means unknown (spline fill only). Throws
// std::invalid_argument when segment.size() differs from the marker count, positions is not
// T x 3M, the rate is not positive, or an option is out of range.
GapReport fill_gaps(io::MarkerTrajectories* trajectories, const std::vector<int>& segment,
                    const GapFillOptions& options = {});

}  // namespace sh::mocap
