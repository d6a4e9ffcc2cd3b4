// A human motion clip: the one type passed from the dataset readers to the renderer.
#pragma once

#include <string>

#include <Eigen/Core>

#include "sh/motion/types.h"

namespace sh::motion {

// Emotion labels in BEAT2 order; kUnknownEmotion where a clip has none.
inline constexpr int kNumEmotions = 8;
inline constexpr int kUnknownEmotion = -1;
// "neutral", "happiness", "anger", "sadness", "contempt", "surprise", "fear", "disgust", then
// AffectMoCap's "enthusiasm" (8, emotions.h); emotion_name gives "unknown" outside 0..8,
// emotion_from_name ignores case.
const char* emotion_name(int emotion);
int emotion_from_name(const std::string& name);  // -1 if unknown

struct Clip {
  std::string id;          // file stem, e.g. "2_scott_0_1_1"
  double fps = 30.0;
  RowMatrixXd poses;       // T x 165 axis-angle, SMPL-X order
  RowMatrixXd trans;       // T x 3, metres, Y up
  Eigen::VectorXd betas;   // shape coefficients (BEAT2: 300)
  RowMatrixXd expressions; // T x E (BEAT2: 100), may be empty
  std::string gender = "neutral";
  std::string model = "smplx2020";
  int speaker = -1;        // BEAT2 speaker id (1-30), -1 unknown
  std::string speaker_name;
  int emotion = kUnknownEmotion;
  std::string audio_path;  // 16 kHz mono wav, may be empty
  std::string transcript;

  int frames() const { return static_cast<int>(poses.rows()); }
  double duration_s() const { return frames() / fps; }
};

}  // namespace sh::motion
