// Beat consistency and L1 diversity: constructed motion whose beats are known, the Gaussian fall-
// off, the reference code's bugs behind their flags, and the real BEAT2 clip against its speech.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <random>
#include <vector>

#include "sh/body/forward.h"
#include "sh/body/model.h"
#include "sh/datasets/beat2.h"
#include "sh/eval/beat_consistency.h"
#include "sh/eval/diversity.h"
#include "sh/io/wav.h"
#include "sh/testing/testing.h"

using sh::eval::BeatOptions;
using sh::motion::RowMatrixXd;

namespace {

constexpr double kPi = 3.14159265358979323846;

// Every joint circles at a speed that dips once per period: phi' = w0 (1 + 0.5 cos(2 pi (t - t0) / P)),
// so speed minima (beats) fall at t0 + P/2 + k P, and the normalised speed there is 1 (> 0.3).
RowMatrixXd beating_joints(int frames, double period, double t0, const BeatOptions& o) {
  RowMatrixXd p(frames, 165);
  const double w0 = 2.0 * kPi;
  for (int t = 0; t < frames; ++t) {
    const double s = t / o.fps - t0;
    const double phi = w0 * (s + 0.5 * period / (2.0 * kPi) * std::sin(2.0 * kPi * s / period));
    for (int j = 0; j < 55; ++j) {
      const double r = 2.0 * o.mean_speed[j] / w0;
      p(t, 3 * j) = r * std::cos(phi);
      p(t, 3 * j + 1) = 0.1 * j;
      p(t, 3 * j + 2) = r * std::sin(phi);
    }
  }
  return p;
}

}  // namespace

TEST(EvalBeat, AlignmentIsGaussianInTheDistance) {
  const std::vector<double> motion{1.0, 2.0, 3.0};
  EXPECT_DOUBLE_EQ(sh::eval::beat_alignment({1.0, 2.0, 3.0}, motion, 0.3), 1.0);
  for (double d : {0.05, 0.1, 0.2, 0.4}) {
    EXPECT_NEAR(sh::eval::beat_alignment({1.0 + d, 2.0 + d, 3.0 + d}, motion, 0.3), std::exp(-d * d / (2 * 0.09)), 1e-12);
  }
  EXPECT_EQ(sh::eval::beat_alignment({}, motion, 0.3), 0.0);
  EXPECT_EQ(sh::eval::beat_alignment({1.0}, {}, 0.3), 0.0);
}

TEST(EvalBeat, MotionBeatsAreTheSpeedMinima) {
  const BeatOptions o;
  const RowMatrixXd p = beating_joints(600, 1.0, 0.0, o);
  for (int j : {3, 9, 20}) {
    const std::vector<double> beats = sh::eval::motion_beats(p, j, o);
    // Minima at frames 15 + 30k; relative to the 60-frame cut, and not within order of the ends.
    ASSERT_FALSE(beats.empty());
    for (size_t i = 0; i < beats.size(); ++i) EXPECT_NEAR(beats[i], 0.5 + 1.0 * static_cast<double>(i) + 0.0, 1e-9) << j;
    EXPECT_EQ(beats.size(), 16u);  // frames 75 .. 525 of the 600, i.e. relative 0.5 .. 15.5 s
  }
}

TEST(EvalBeat, OneWhenBeatsCoincideFallingAsTheGaussianPredicts) {
  const BeatOptions o;
  const RowMatrixXd p = beating_joints(900, 1.0, 0.0, o);
  std::vector<double> audio;
  for (double t = 0.5; t < 25.0; t += 1.0) audio.push_back(t);
  const sh::eval::ClipBeatScore exact = sh::eval::clip_beat_consistency(p, audio, o);
  EXPECT_NEAR(exact.score, 1.0, 1e-12);
  EXPECT_EQ(exact.weight, 900 - 120);
  for (double d : {0.033, 0.1, 0.2, 0.3, 0.45}) {
    std::vector<double> shifted = audio;
    for (double& t : shifted) t += d;
    const double bc = sh::eval::clip_beat_consistency(p, shifted, o).score;
    std::cout << "audio shifted by " << d << " s: BC " << bc << " (Gaussian " << std::exp(-d * d / 0.18) << ")\n";
    EXPECT_NEAR(bc, std::exp(-d * d / (2 * o.sigma * o.sigma)), 1e-9) << d;
  }
  // Weighted mean over clips.
  sh::eval::ClipBeatScore a, b;
  a.score = 1.0;
  a.weight = 100;
  b.score = 0.5;
  b.weight = 300;
  EXPECT_DOUBLE_EQ(sh::eval::dataset_beat_consistency({a, b}), 0.625);
}

TEST(EvalBeat, ReferenceThresholdIndexBugIsBehindItsFlag) {
  // Still for the first 4 s, then beating: the fixed protocol keeps the beats where they are;
  // the reference reads the speed 60 frames early, in the still part, and drops the first ones.
  BeatOptions o;
  RowMatrixXd p = beating_joints(600, 1.0, 0.0, o);
  for (int t = 0; t < 120; ++t) p.row(t) = p.row(120);
  const auto fixed = sh::eval::motion_beats(p, 20, o);
  o.reference_threshold_index = true;
  const auto bugged = sh::eval::motion_beats(p, 20, o);
  std::cout << "beats: fixed " << fixed.size() << ", reference bug " << bugged.size() << "\n";
  EXPECT_EQ(fixed.size(), 14u);  // frames 135, 165 .. 525: relative 2.5 .. 15.5 s
  EXPECT_LT(bugged.size(), fixed.size());
  for (double t : bugged) EXPECT_GE(t, 2.0 - 1e-9);  // relative k >= 60 reads the moving part
}

TEST(EvalBeat, AudioBeatsAreTimedFromTheCut) {
  // Clicks at known times; onsets relative to the 2 s cut, librosa-late by at most two hops.
  std::vector<float> y(16000 * 12, 0.0f);
  std::mt19937 rng(4);
  std::normal_distribution<double> g(0.0, 1e-3);
  for (float& v : y) v = static_cast<float>(g(rng));
  std::vector<double> truth;
  for (double t = 2.5; t < 9.5; t += 0.7) {
    const int s = static_cast<int>(t * 16000);
    for (int i = 0; i < 80; ++i) y[s + i] += static_cast<float>(0.5 * std::exp(-i / 16.0) * g(rng) * 1000.0);
    truth.push_back(t - 2.0);
  }
  const std::vector<double> beats = sh::eval::audio_beats(y, 12 * 30);
  ASSERT_GE(beats.size(), truth.size());
  for (double t : truth) {
    double best = 1e9;
    for (double b : beats) best = std::min(best, std::fabs(b - t));
    EXPECT_LT(best, 0.070) << t;
  }
  // Truncation to the motion's length: a 5 s clip is analysed up to 5 s, i.e. 3 s after the cut.
  const std::vector<double> short_clip = sh::eval::audio_beats(y, 5 * 30);
  for (double b : short_clip) EXPECT_LT(b, 3.0 + 0.07);
  EXPECT_TRUE(sh::eval::audio_beats(y, 30).empty());  // 1 s of motion: nothing after the cut
}

TEST(EvalBeat, RejectsBadInput) {
  const BeatOptions o;
  EXPECT_THROW(sh::eval::motion_beats(RowMatrixXd::Zero(100, 164), 3, o), std::invalid_argument);
  RowMatrixXd nan = RowMatrixXd::Zero(100, 165);
  nan(5, 5) = std::nan("");
  EXPECT_THROW(sh::eval::motion_beats(nan, 3, o), std::invalid_argument);
  EXPECT_THROW(sh::eval::motion_beats(RowMatrixXd::Zero(100, 165), 55, o), std::invalid_argument);
  BeatOptions bad;
  bad.mean_speed.pop_back();
  EXPECT_THROW(sh::eval::motion_beats(RowMatrixXd::Zero(100, 165), 3, bad), std::invalid_argument);
}

TEST(EvalDiversity, SumOfAbsoluteDeviationsPerFrame) {
  EXPECT_NEAR(sh::eval::l1_diversity_clip(RowMatrixXd::Constant(50, 165, 0.3)).sum, 0.0, 1e-12);
  RowMatrixXd p = RowMatrixXd::Zero(2, 165);
  p.row(1).setConstant(1.0);  // mean 0.5, |dev| 0.5 everywhere
  const sh::eval::L1DiversitySum s = sh::eval::l1_diversity_clip(p);
  EXPECT_DOUBLE_EQ(s.sum, 165.0);
  EXPECT_EQ(s.frames, 2);
  sh::eval::L1DiversitySum still{0.0, 6};
  EXPECT_DOUBLE_EQ(sh::eval::l1_diversity({s, still}), 165.0 / 8.0);
  EXPECT_EQ(sh::eval::l1_diversity({}), 0.0);
}

// The ground truth of the real clip against its own speech (joints through the stand-in body,
// global orientation applied, no translation, as the protocol). BEAT2's ground-truth row over the
// speaker-2 test set (SMPL-X neutral body) is 0.703, L1div 11.97.
TEST(EvalBeat, RealBeat2ClipAgainstItsSpeech) {
  SH_REQUIRE_SHARED(npz, "beat2-sample/2_scott_0_1_1.npz");
  SH_REQUIRE_SHARED(wav, "beat2-sample/2_scott_0_1_1.wav");
  const sh::motion::Clip clip = sh::datasets::read_beat2_npz(npz);
  const sh::io::Audio audio = sh::io::read_wav(wav);
  const RowMatrixXd joints = sh::body::joint_positions(sh::body::standin_body(), clip.betas, clip.poses,
                                                       RowMatrixXd::Zero(clip.frames(), 3));
  BeatOptions o;
  const std::vector<double> beats = sh::eval::audio_beats(audio.samples, clip.frames(), o);
  const double fixed = sh::eval::clip_beat_consistency(joints, beats, o).score;
  o.reference_threshold_index = true;
  o.reference_l1div_fold = true;
  const double reference = sh::eval::clip_beat_consistency(joints, beats, o).score;
  const double l1 = sh::eval::l1_diversity({sh::eval::l1_diversity_clip(joints)});
  // For scale: the same motion against a random beat track of the same rate. (On this clip it
  // scores about as high: with ~5.7 onsets per second BC rewards any motion with regular beats,
  // a known weakness of the metric; it is printed, not asserted.)
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, (clip.frames() - 120) / 30.0);
  std::vector<double> random_beats(beats.size());
  for (double& t : random_beats) t = u(rng);
  std::sort(random_beats.begin(), random_beats.end());
  o = BeatOptions{};
  const double random_bc = sh::eval::clip_beat_consistency(joints, random_beats, o).score;
  std::cout << "2_scott_0_1_1 ground truth: " << beats.size() << " audio beats; BC " << fixed
            << " (with the reference code's bugs " << reference << "); BC against random beats " << random_bc
            << "; L1div " << l1 << "\n";
  ::testing::Test::RecordProperty("bc_ground_truth", std::to_string(fixed));
  ::testing::Test::RecordProperty("bc_ground_truth_reference_bugs", std::to_string(reference));
  EXPECT_GT(beats.size(), 100u);
  EXPECT_GT(fixed, 0.4);
  EXPECT_LE(fixed, 1.0);
  EXPECT_GT(reference, 0.4);
  EXPECT_GT(l1, 1.0);
}
