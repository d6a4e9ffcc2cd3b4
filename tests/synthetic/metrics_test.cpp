// The evaluation metrics on the synthetic corpus' own ground truth: beat consistency (BC) of
// the motion against its speech must be high and must drop when the speech is not the motion's
// (shifted in time, or another clip's), and the motion-only emotion classifier trained on the
// train split must name held-out clips. These are the properties that make the corpus a test
// bed for the metrics: BC and emotion accuracy measured on it mean something.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "sh/body/forward.h"
#include "sh/eval/beat_consistency.h"
#include "sh/eval/emotion.h"
#include "sh/synthetic/corpus.h"

namespace {
namespace syn = sh::synthetic;
using sh::motion::RowMatrixXd;

// Clips of `specs`, made on two threads (each clip is a function of its spec alone).
std::vector<syn::GeneratedClip> generate(const std::vector<syn::ClipSpec>& specs) {
  std::vector<syn::GeneratedClip> out(specs.size());
  auto work = [&](size_t first) {
    for (size_t i = first; i < specs.size(); i += 2) out[i] = syn::generate_clip(specs[i]);
  };
  std::thread other(work, 1);
  work(0);
  other.join();
  return out;
}

// Joint positions as the BC protocol takes them: stand-in FK, global orientation, no translation.
RowMatrixXd bc_joints(const sh::motion::Clip& m) {
  return sh::body::joint_positions(sh::body::standin_body(), m.betas, m.poses, RowMatrixXd::Zero(m.frames(), 3));
}

// Audio beats moved by `shift` seconds, wrapped around the scored span [0, span): the same
// number of beats at the same rate, no longer at the motion's times.
std::vector<double> shifted(const std::vector<double>& beats, double shift, double span) {
  std::vector<double> out;
  for (double t : beats) out.push_back(std::fmod(t + shift, span));
  std::sort(out.begin(), out.end());
  return out;
}

TEST(SyntheticMetrics, GroundTruthBeatConsistencyIsHighAndNeedsTheRightSpeech) {
  // Every emotion, two speakers (one of each handedness), tiny-profile clips of 12 s.
  std::vector<syn::ClipSpec> specs;
  const auto speakers = syn::make_speakers(2, 11);
  const int first_id[8] = {1, 65, 73, 81, 87, 95, 103, 111};
  for (const auto& s : speakers) {
    for (int e = 0; e < 8; ++e) {
      syn::ClipSpec c;
      c.speaker = s;
      c.sentence_id = first_id[e];
      c.target_s = 12.0;
      c.seed = 11;
      specs.push_back(c);
    }
  }
  const auto clips = generate(specs);
  const sh::eval::BeatOptions o;
  std::vector<RowMatrixXd> joints;
  std::vector<std::vector<double>> audio;
  for (const auto& c : clips) {
    joints.push_back(bc_joints(c.motion));
    audio.push_back(sh::eval::audio_beats(c.audio.samples, c.motion.frames(), o));
  }
  std::vector<sh::eval::ClipBeatScore> own, shift, other;
  std::vector<double> joint_sum(o.joints.size(), 0.0), beats_sum(o.joints.size(), 0.0);
  double audio_rate = 0, motion_time = 0;
  for (size_t i = 0; i < clips.size(); ++i) {
    const double span = (joints[i].rows() - 2 * o.trim_frames) / o.fps;
    own.push_back(sh::eval::clip_beat_consistency(joints[i], audio[i], o));
    shift.push_back(sh::eval::clip_beat_consistency(joints[i], shifted(audio[i], 0.5, span), o));
    // Another clip's speech (the next clip: another emotion), cut to this motion's span.
    const size_t k = (i + 1) % clips.size();
    std::vector<double> foreign;
    for (double t : audio[k]) {
      if (t < span) foreign.push_back(t);
    }
    other.push_back(sh::eval::clip_beat_consistency(joints[i], foreign, o));
    for (size_t j = 0; j < o.joints.size(); ++j) {
      joint_sum[j] += sh::eval::beat_alignment(audio[i], sh::eval::motion_beats(joints[i], o.joints[j], o), o.sigma);
      beats_sum[j] += own.back().motion_beats[j];
    }
    audio_rate += audio[i].size();
    motion_time += span;
    std::printf("  %-22s %3zu audio beats, BC %.3f, shifted 0.5 s %.3f, other clip's speech %.3f\n",
                specs[i].id().c_str(), audio[i].size(), own.back().score, shift.back().score, other.back().score);
  }
  for (size_t j = 0; j < o.joints.size(); ++j) {
    std::printf("  joint %2d: %.2f motion beats/s, GAHR %.3f\n", o.joints[j], beats_sum[j] / motion_time,
                joint_sum[j] / clips.size());
    // The whole upper body beats with the strokes, spine2 up (spine1 moves only with the pelvis).
    if (o.joints[j] != 3) {
      EXPECT_GT(beats_sum[j] / motion_time, 0.5) << "joint " << o.joints[j];
    }
  }
  const double bc = sh::eval::dataset_beat_consistency(own), bc_shift = sh::eval::dataset_beat_consistency(shift),
               bc_other = sh::eval::dataset_beat_consistency(other);
  std::printf("ground truth BC %.3f (%.2f audio beats/s); speech shifted by 0.5 s %.3f; another clip's speech %.3f\n",
              bc, audio_rate / motion_time, bc_shift, bc_other);
  // Real BEAT2 ground truth scores 0.47 with this code (docs/evaluation.md).
  EXPECT_GE(bc, 0.4);
  // With ~8 onsets per second of speech and sigma 0.3 s, any motion with regular beats during
  // speech scores well against any speech; what the motion's own speech adds is its timing,
  // most of all the pauses, where the body has no beats.
  EXPECT_GT(bc, bc_shift + 0.08);
  EXPECT_GT(bc, bc_other + 0.08);
  EXPECT_GT(bc, 1.2 * bc_other);
}

TEST(SyntheticMetrics, EmotionClassifierNamesHeldOutClips) {
  // An 8-speaker tiny-profile corpus of 8 s clips, one per emotion and speaker, 2 held out per
  // speaker (the corpus' split: clip i of speaker S is val if (i + S - 1) mod 8 = 6, test if it
  // is 7), so that every emotion is held out twice, by two speakers. Trained on the train
  // split, scored on the rest.
  syn::CorpusOptions o;
  o.profile = "tiny";
  o.speakers = 8;
  o.clip_s = 8.0;
  o.minutes = 64 * o.clip_s / 60.0;
  o.seed = 3;
  const auto specs = syn::plan_corpus(o);
  ASSERT_EQ(specs.size(), 64u);
  const auto clips = generate(specs);
  const sh::body::BodyModel& body = sh::body::standin_body();
  std::vector<sh::motion::Clip> train;
  std::vector<size_t> held;
  for (size_t c = 0; c < specs.size(); ++c) {
    const int index_in_speaker = static_cast<int>(c / 8), k = (index_in_speaker + specs[c].speaker.id - 1) % 8;
    if (k >= 6) {
      held.push_back(c);
    } else {
      train.push_back(clips[c].motion);
    }
  }
  ASSERT_EQ(held.size(), 16u);
  const auto classifier = sh::eval::EmotionClassifier::train(body, train);
  int right = 0, windows = 0, windows_right = 0;
  for (size_t c : held) {
    const auto& m = clips[c].motion;
    const RowMatrixXd f = sh::eval::emotion_features(body, m, classifier.feature_options());
    const std::vector<int> votes = classifier.votes(f);
    const int named = classifier.predict(f);
    right += named == m.emotion;
    windows += static_cast<int>(f.rows());
    windows_right += votes[static_cast<size_t>(m.emotion)];
    std::printf("  %-18s %-9s named %-9s (%d of %lld windows right)\n", specs[c].id().c_str(),
                sh::motion::emotion_name(m.emotion), sh::motion::emotion_name(named), votes[static_cast<size_t>(m.emotion)],
                static_cast<long long>(f.rows()));
  }
  const double clip_acc = static_cast<double>(right) / held.size(), window_acc = static_cast<double>(windows_right) / windows;
  std::printf("emotion from motion, trained on %zu train clips: held-out clips %d of %zu right (%.3f), windows %d of %d "
              "(%.3f); chance 0.125\n",
              train.size(), right, held.size(), clip_acc, windows_right, windows, window_acc);
  EXPECT_GE(clip_acc, 0.9);
}

}  // namespace
