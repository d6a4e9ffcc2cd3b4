// Zero-phase Butterworth low-pass of marker trajectories, and resampling them to another rate.
//
// The filter is the biomechanics "N-th order zero-lag Butterworth": a Butterworth low-pass of
// order N/2, designed by the bilinear transform with the cut-off prewarped (so the digital
// filter's gain at cutoff_hz is exactly that of the analog prototype, 1/sqrt(2)), run forward
// and then backward over the samples as scipy's filtfilt does. The two passes cancel the phase
// (no lag: peaks stay where they were) and square the magnitude, so the zero-phase filter's
// amplitude gain at cutoff_hz is 1/2 (-6.02 dB), not 1/sqrt(2); no Winter-style cut-off
// correction is applied, the cut-off named is the design cut-off of one pass.
//
// Edges: each run of valid samples is extended at both ends by odd reflection about its end
// sample (2 x[0] - x[k]), over pad = min(n - 1, ceil(3 rate_hz / cutoff_hz)) samples (three
// periods of the cut-off, long enough for the filter to settle), and every second-order section
// starts in its steady state for its first input sample, so a constant or a straight line passes
// through unchanged. A run shorter than three samples is left unfiltered; a run shorter than
// pad + 1 is padded by n - 1 samples only (its ends are then less well protected).
//
// Resampling (resample_markers) interpolates, it does not low-pass: down-sample a trajectory
// that has already been low-passed below the new Nyquist rate (clean_markers' 10 Hz default is
// below 15 Hz, the Nyquist rate of BEAT2's 30 fps).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "sh/io/markers.h"

namespace sh::mocap {

// One second-order section y = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2) x; a
// first-order section has b2 = a2 = 0.
struct Biquad {
  double b0 = 1.0, b1 = 0.0, b2 = 0.0, a1 = 0.0, a2 = 0.0;
};

// The sections of a Butterworth low-pass of `design_order` (1..8) at cutoff_hz for samples at
// rate_hz. Throws std::invalid_argument unless 0 < cutoff_hz < rate_hz / 2.
std::vector<Biquad> butterworth_lowpass(int design_order, double cutoff_hz, double rate_hz);

// |H(e^{j 2 pi f / rate})| of the cascade for one (forward) pass.
double response_magnitude(const std::vector<Biquad>& sections, double frequency_hz, double rate_hz);

struct LowpassOptions {
  bool enabled = true;  // read by clean_markers
  // Order of the zero-phase filter (even, 2..16): 4 = a 2nd-order Butterworth run twice, the
  // usual choice for marker data (Winter, Biomechanics and Motor Control of Human Movement).
  int order = 4;
  // Design cut-off (Hz). 0 = automatic: 10 Hz (inside the 6-12 Hz used for 100-120 Hz capture,
  // body-data-mocap.md 3.3), lowered to 0.4 x rate_hz for slow captures so it stays below Nyquist.
  double cutoff_hz = 0.0;
};

// The cut-off the options give at this rate. Throws std::invalid_argument when rate_hz <= 0, the
// cut-off is negative or not below rate_hz / 2 (Nyquist), or the order is not even in 2..16.
double lowpass_cutoff_hz(const LowpassOptions& options, double rate_hz);

// Zero-phase low-pass of one contiguous run of samples (no NaN), as described at the top.
Eigen::VectorXd zero_phase_lowpass(const Eigen::VectorXd& samples, int order, double cutoff_hz,
                                   double rate_hz);

struct LowpassReport {
  double cutoff_hz = 0.0;  // what was applied
  int order = 0;
  int runs_filtered = 0;       // runs of valid samples, over all markers
  int samples_unfiltered = 0;  // valid samples in runs too short to filter
};

// Filters every marker's every coordinate over each run of valid samples; gaps stay NaN.
LowpassReport lowpass_markers(io::MarkerTrajectories* trajectories, const LowpassOptions& options);

// Trajectories at rate_hz: output frame k is at the time of input frame k * input_rate / rate_hz,
// up to the last input frame (nothing is extrapolated). A sample is a cubic (Catmull-Rom)
// interpolation when the two input samples around it and one more on each side are valid,
// linear when only the two around it are, the input sample itself when it falls on one, and NaN
// when a sample around it is in a gap. first_frame becomes 1 unless the rate is unchanged (the
// output's frame 0 is at the instant of the input's frame 0). Throws std::invalid_argument when
// either rate is not positive or positions is not T x 3M.
io::MarkerTrajectories resample_markers(const io::MarkerTrajectories& trajectories, double rate_hz);

}  // namespace sh::mocap
