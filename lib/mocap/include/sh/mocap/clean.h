// Marker-trajectory cleaning before fitting: label swaps repaired and ghosts cleared
// (swaps.h), then gaps filled (gaps.h), then a zero-phase low-pass (filter.h), with a report of
// what was done to each marker.
//
// Residual jitter, the report's smoothness figure: the RMS, in millimetres, of the 3-D distance
// between a marker's samples and the same samples low-passed again (zero-phase, order 4) at
// jitter_cutoff_hz (6 Hz, the bottom of the 6-12 Hz range used for marker data, capped at
// 0.4 x rate), over its runs of at least three valid samples. It measures what lies above
// 6 Hz: for 2 mm white noise per axis at 120 Hz it is about 3.3 mm, for smooth motion near 0.
// Computed on the input ("before") and on the output ("after").
//
// The report counts gaps as fill_gaps found them, i.e. after ghost frames were cleared: a
// cleared ghost run becomes a gap (and is usually filled again). samples_missing_before counts
// the input's NaN frames, samples_missing_after the output's.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sh/io/markers.h"
#include "sh/mocap/filter.h"
#include "sh/mocap/gaps.h"
#include "sh/mocap/swaps.h"

namespace sh::mocap {

struct CleanOptions {
  SwapOptions swaps;
  GapFillOptions gaps;
  LowpassOptions lowpass;
  double jitter_cutoff_hz = 6.0;
};

struct MarkerCleanEntry {
  std::string label;
  int segment = -1;
  int samples_missing_before = 0;
  int samples_missing_after = 0;
  int gaps_found = 0;
  int gaps_spline = 0, frames_spline = 0;
  int gaps_rigid = 0, frames_rigid = 0;
  int gaps_left = 0, frames_left = 0;
  int swap_events = 0, frames_swapped = 0;
  int ghost_runs = 0, frames_cleared = 0;  // frames_cleared is 0 when ghosts were only reported
  double jitter_before_mm = 0.0;           // NaN when the marker has no run to measure
  double jitter_after_mm = 0.0;
};

struct CleanReport {
  CleanOptions options;  // as given (cutoff_hz below is what the low-pass resolved to)
  double rate_hz = 0.0;
  int frames = 0;
  double cutoff_hz = 0.0;  // low-pass applied (0 when disabled)
  std::vector<MarkerCleanEntry> markers;
  // Per-marker counts summed (a swap counts for both its markers: swaps.size() is the number of
  // events); jitter pooled over every marker's samples.
  MarkerCleanEntry totals;
  std::vector<SwapEvent> swaps;
  std::vector<GhostRun> ghosts;
  std::vector<Gap> gaps_left;

  // {"options", "rate_hz", "frames", "cutoff_hz", "markers": [{label, segment, ...}],
  //  "totals": {...}, "swaps": [{"a", "b", "first_frame", "last_frame"}], "ghosts": [...],
  //  "gaps_left": [...]}; markers in the lists are named by label, NaN figures are null.
  nlohmann::json to_json() const;
};

// Residual jitter of one marker as defined above (NaN with no run of three samples).
double residual_jitter_mm(const io::MarkerTrajectories& trajectories, int marker,
                          double cutoff_hz = 6.0);

// Cleans *trajectories in place. segment[m] is marker m's rigid segment (e.g. its SMPL-X joint
// from the marker layout), negative = unknown. Throws std::invalid_argument when segment.size()
// differs from the marker count, positions is not T x 3M, a sample is neither all NaN nor all
// finite, the rate is not positive, the low-pass cut-off is not below Nyquist, or an option is
// out of range; nothing is changed then.
CleanReport clean_markers(io::MarkerTrajectories* trajectories, const std::vector<int>& segment,
                          const CleanOptions& options = {});

}  // namespace sh::mocap
