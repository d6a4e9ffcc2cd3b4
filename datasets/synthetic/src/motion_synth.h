// The motion half of a clip: strokes planned on the speech onsets, arm targets in the chest
// frame solved by two-bone IK on the stand-in body, torso, head, hands, jaw, root and legs.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "sh/motion/types.h"
#include "sh/synthetic/corpus.h"

namespace sh::synthetic {

struct MotionInput {
  const EmotionStyle* style = nullptr;
  const SpeakerStyle* speaker = nullptr;
  int frames = 0;
  double fps = 30.0;
  std::vector<std::pair<double, double>> phrases;  // speech intervals, s
  std::vector<double> onsets;                      // s, increasing
  std::vector<double> frame_amplitude;             // per motion frame, peak |sample|
  uint64_t seed = 1;                               // the clip's own key
};

struct MotionOutput {
  motion::RowMatrixXd poses;  // T x 165
  motion::RowMatrixXd trans;  // T x 3
  Eigen::VectorXd betas;      // 300
  std::vector<Stroke> strokes;
};

MotionOutput synthesize_motion(const MotionInput& in);

}  // namespace sh::synthetic
