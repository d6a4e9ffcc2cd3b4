#include "sh/motion/clip.h"

#include <string>

#include <gtest/gtest.h>

namespace sh::motion {
namespace {

TEST(MotionClip, EmotionNamesInBeat2Order) {
  const char* expect[] = {"neutral", "happiness", "anger", "sadness",
                          "contempt", "surprise", "fear", "disgust"};
  ASSERT_EQ(kNumEmotions, 8);
  for (int e = 0; e < kNumEmotions; ++e) {
    EXPECT_EQ(std::string(emotion_name(e)), expect[e]);
    EXPECT_EQ(emotion_from_name(expect[e]), e);
  }
  EXPECT_EQ(emotion_from_name("Anger"), 2);
  EXPECT_EQ(emotion_from_name("DISGUST"), 7);
  // AffectMoCap's label that BEAT2 lacks, after BEAT2's eight.
  EXPECT_EQ(std::string(emotion_name(8)), "enthusiasm");
  EXPECT_EQ(emotion_from_name("Enthusiasm"), 8);
}

TEST(MotionClip, UnknownEmotions) {
  EXPECT_EQ(emotion_from_name("joy"), kUnknownEmotion);
  EXPECT_EQ(emotion_from_name(""), kUnknownEmotion);
  EXPECT_EQ(emotion_from_name("neutra"), kUnknownEmotion);
  EXPECT_EQ(emotion_from_name("neutrals"), kUnknownEmotion);
  EXPECT_EQ(std::string(emotion_name(kUnknownEmotion)), "unknown");
  EXPECT_EQ(std::string(emotion_name(9)), "unknown");
}

TEST(MotionClip, FramesAndDuration) {
  Clip c;
  EXPECT_EQ(c.frames(), 0);
  EXPECT_EQ(c.emotion, kUnknownEmotion);
  c.poses = RowMatrixXd::Zero(1906, 165);
  EXPECT_EQ(c.frames(), 1906);
  EXPECT_NEAR(c.duration_s(), 63.5333333, 1e-6);
}

}  // namespace
}  // namespace sh::motion
