// Beat consistency (BC, "BeatAlign") exactly as the BEAT2 evaluation code computes it
// (generator-and-benchmark.md 3.2), with that code's two bugs available behind flags so published
// numbers can be compared like for like.
//
// Audio beats: librosa onsets (lib/audio onset.h: 16 kHz, hop 512, delta 0.07) of the clip's
// speech truncated to int(16000 / 30 * n_frames) samples and cut to [2 s, full length - 2 s);
// times relative to the 2 s cut. (The reference code loads the 16 kHz wav at librosa's default
// 22 050 Hz and resamples it back to 16 kHz first; that round trip is not reproduced.)
// Motion beats, per joint: speed |v| by central differences (one-sided at the ends, dt = 1/fps)
// divided by that joint's mean speed over BEAT2 (the reference's mean_vel_smplxflame_30.npy);
// beats are the strict local minima of speed[trim : n - trim] against `order` neighbours on
// each side (scipy argrelextrema, mode 'clip'), kept where the speed exceeds `threshold`; beat
// k is at k / fps seconds, relative to the same 2 s cut (trim = 60 frames).
// Per clip: for each joint of `joints`, GAHR = mean over audio beats a of
// exp(-min_m (a - m)^2 / (2 sigma^2)), 0 when the joint has no beats; the clip's score is the mean
// over those joints, and the dataset's BC is the mean of clip scores weighted by n_frames - 2 trim.
//
// The reference code's bugs (both off by default):
//  * reference_threshold_index: the speed test of relative beat k reads speed[k] of the whole
//    clip, not speed[k + trim] where the beat is.
//  * reference_l1div_fold: the diversity metric runs first and overwrites the joint positions in
//    place with |p - mean p| (per clip, per coordinate), so BC is computed on those folded
//    coordinates.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "sh/motion/types.h"

namespace sh::eval {

// Mean joint speeds over BEAT2 (m/s, SMPL-X joint order): the 55 values of the reference's
// weights/mean_vel_smplxflame_30.npy (generator-and-benchmark.md appendix A). A statistic of the
// dataset's motion, the normaliser the published BC numbers were computed with.
extern const std::array<double, 55> kBeat2MeanJointSpeed;
// The 13 upper-body joints the score averages over: 3, 6, 9, 12..21 (spine1, spine2, spine3,
// neck, both collars, head, both shoulders, elbows and wrists).
extern const std::array<int, 13> kBeatJoints;

struct BeatOptions {
  double fps = 30.0;
  int sample_rate = 16000;
  int trim_frames = 60;            // 2 s at each end of the motion
  double trim_seconds = 2.0;       // and of the audio
  int order = 7;                   // neighbours on each side for a local minimum
  double threshold = 0.3;          // on the normalised speed (the 2025 evaltools use 0.10)
  double sigma = 0.3;              // seconds
  std::vector<int> joints{kBeatJoints.begin(), kBeatJoints.end()};
  std::vector<double> mean_speed{kBeat2MeanJointSpeed.begin(), kBeat2MeanJointSpeed.end()};
  bool reference_threshold_index = false;
  bool reference_l1div_fold = false;
};

// Audio beat times (s, relative to the 2 s cut) of 16 kHz speech for a clip of n_frames.
std::vector<double> audio_beats(const std::vector<float>& samples, int64_t n_frames, const BeatOptions& options = {});

// Motion beat times (s, relative to the cut) of one joint; joints is T x 165 (55 joints x xyz).
std::vector<double> motion_beats(const motion::RowMatrixXd& joints, int joint, const BeatOptions& options = {});

// GAHR of one joint: mean over audio beats of exp(-d^2 / (2 sigma^2)), d the distance to the
// nearest motion beat; 0 with no motion beats or no audio beats.
double beat_alignment(const std::vector<double>& audio, const std::vector<double>& motion, double sigma);

struct ClipBeatScore {
  double score = 0.0;          // mean GAHR over options.joints
  int64_t weight = 0;          // n_frames - 2 trim (0 for clips too short to score)
  int audio_beats = 0;
  std::vector<int> motion_beats;  // per joint of options.joints
};

// One clip: joints T x 165 at options.fps, its speech at options.sample_rate.
ClipBeatScore clip_beat_consistency(const motion::RowMatrixXd& joints, const std::vector<float>& samples,
                                    const BeatOptions& options = {});
// The same with audio beats already detected (audio_beats()).
ClipBeatScore clip_beat_consistency(const motion::RowMatrixXd& joints, const std::vector<double>& audio,
                                    const BeatOptions& options = {});

// Weighted mean over clips (0 when no clip has weight).
double dataset_beat_consistency(const std::vector<ClipBeatScore>& clips);

}  // namespace sh::eval
