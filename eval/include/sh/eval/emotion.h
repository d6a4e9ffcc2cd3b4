// Naming the emotion from motion alone: the automatic counterpart of the paper's Table IV (does
// generated motion carry the requested emotion?), for motion only.
//
// Features, per window of frames (4 s, stride 2 s by default), from FK joint positions (with
// translation) and the pose: everything is expressed in the body's heading frame (the pelvis'
// facing direction projected on the floor, Y up), so a speaker's place and direction in the room
// say nothing. 30 numbers per window: wrist and elbow speeds (mean, spread, 90th percentile; the
// amplitude and tempo of gesture), wrist heights over the pelvis (arm height), the wrists'
// sideways spread and forward reach (openness), torso lean forward and sideways, head pitch,
// finger flexion per hand (hand shape), root sway speed and the pelvis height's spread (weight
// shifts), and the fraction of frames the hands move fast.
// Classifier: OpenCV's random forest (cv::ml::RTrees; no feature scaling needed, robust to
// features of mixed units), trained on windows of ground-truth clips; a clip's emotion is the
// majority vote over its windows.
#pragma once

#include <filesystem>
#include <memory>
#include <vector>

#include "sh/body/model.h"
#include "sh/motion/clip.h"
#include "sh/motion/types.h"

namespace sh::eval {

inline constexpr int kEmotionFeatures = 30;

struct EmotionFeatureOptions {
  int window = 120;  // frames (4 s at 30 fps)
  int stride = 60;
  double fps = 30.0;
};

// Features of every window of a clip (rows), from joints T x 165 (FK positions with translation,
// Y up) and poses T x 165 (axis-angle). A clip shorter than one window gives one window over
// all of it; fewer than 3 frames throws std::invalid_argument.
motion::RowMatrixXd emotion_features(const motion::RowMatrixXd& joints, const motion::RowMatrixXd& poses,
                                     const EmotionFeatureOptions& options = {});
// The same through a body model's FK.
motion::RowMatrixXd emotion_features(const body::BodyModel& body, const motion::Clip& clip,
                                     const EmotionFeatureOptions& options = {});

struct EmotionTrainOptions {
  EmotionFeatureOptions features;
  int trees = 200;
  int max_depth = 16;
  int seed = 1;
};

class EmotionClassifier {
 public:
  EmotionClassifier();
  ~EmotionClassifier();
  EmotionClassifier(EmotionClassifier&&) noexcept;
  EmotionClassifier& operator=(EmotionClassifier&&) noexcept;

  // Windows of every clip, labelled with the clip's emotion (0..7; clips with an unknown emotion
  // are skipped). Throws sh::Error when fewer than two emotions are present.
  static EmotionClassifier train(const body::BodyModel& body, const std::vector<motion::Clip>& clips,
                                 const EmotionTrainOptions& options = {});
  static EmotionClassifier train(const motion::RowMatrixXd& features, const std::vector<int>& labels,
                                 const EmotionTrainOptions& options = {});

  // Emotion votes per class (size kNumEmotions) over a clip's windows, and the winner.
  std::vector<int> votes(const motion::RowMatrixXd& features) const;
  int predict(const motion::RowMatrixXd& features) const;
  int predict(const body::BodyModel& body, const motion::Clip& clip) const;

  // OpenCV's own format (YAML / JSON / XML by extension), written atomically; load names the
  // file in every error.
  void save(const std::filesystem::path& path) const;
  static EmotionClassifier load(const std::filesystem::path& path);

  const EmotionFeatureOptions& feature_options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sh::eval
