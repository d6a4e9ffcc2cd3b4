// BEAT2 file names and the sentence -> emotion table, at every range boundary.
#include <gtest/gtest.h>

#include "sh/datasets/beat2.h"
#include "sh/motion/clip.h"

namespace sh::datasets {
namespace {

TEST(Beat2Names, EmotionAtEveryBoundary) {
  struct Case { int sentence; const char* emotion; };
  const Case cases[] = {
      {0, "unknown"},     {1, "neutral"},    {64, "neutral"},    {65, "happiness"}, {72, "happiness"},
      {73, "anger"},      {80, "anger"},     {81, "sadness"},    {86, "sadness"},   {87, "contempt"},
      {94, "contempt"},   {95, "surprise"},  {102, "surprise"},  {103, "fear"},     {110, "fear"},
      {111, "disgust"},   {118, "disgust"},  {119, "enthusiasm"}, {126, "enthusiasm"}, {127, "unknown"}, {-5, "unknown"},
  };
  for (const Case& c : cases) {
    EXPECT_STREQ(motion::emotion_name(emotion_from_sentence(c.sentence)), c.emotion) << "sentence " << c.sentence;
  }
  EXPECT_EQ(emotion_from_sentence(0), motion::kUnknownEmotion);
  EXPECT_EQ(emotion_from_sentence(127), motion::kUnknownEmotion);
}

TEST(Beat2Names, EmotionSentencesAreTheInverse) {
  EXPECT_EQ(emotion_sentences(0).first, 1);
  EXPECT_EQ(emotion_sentences(0).last, 64);
  EXPECT_EQ(emotion_sentences(1).first, 65);
  EXPECT_EQ(emotion_sentences(7).last, 118);
  EXPECT_EQ(emotion_sentences(8).first, 119);
  EXPECT_EQ(emotion_sentences(8).last, 126);
  for (int e = 0; e <= 8; ++e) {
    const SentenceRange r = emotion_sentences(e);
    for (int id = r.first; id <= r.last; ++id) EXPECT_EQ(emotion_from_sentence(id), e) << id;
    EXPECT_NE(emotion_from_sentence(r.first - 1), e);
    EXPECT_NE(emotion_from_sentence(r.last + 1), e);
  }
  EXPECT_THROW(emotion_sentences(-1), std::out_of_range);
  EXPECT_THROW(emotion_sentences(9), std::out_of_range);
}

TEST(Beat2Names, SpeechNameGivesAllFieldsAndEmotionFromSentence) {
  const auto n = parse_beat2_name("2_scott_0_103_103");
  ASSERT_TRUE(n);
  EXPECT_EQ(n->speaker, 2);
  EXPECT_EQ(n->speaker_name, "scott");
  EXPECT_EQ(n->recording_type, 0);
  EXPECT_EQ(n->sentence_begin, 103);
  EXPECT_EQ(n->sentence_end, 103);
  EXPECT_STREQ(motion::emotion_name(n->emotion), "fear");
  // Not the GestureLSM/EMAGE bug (emotion from the type field, always neutral).
  EXPECT_STREQ(motion::emotion_name(parse_beat2_name("2_scott_0_111_111")->emotion), "disgust");
  EXPECT_STREQ(motion::emotion_name(parse_beat2_name("30_katya_0_65_65")->emotion), "happiness");
}

TEST(Beat2Names, EveryBoundaryThroughTheName) {
  const int ids[] = {1, 64, 65, 72, 73, 80, 81, 86, 87, 94, 95, 102, 103, 110, 111, 118};
  const char* want[] = {"neutral", "neutral", "happiness", "happiness", "anger", "anger",
                        "sadness", "sadness", "contempt", "contempt", "surprise", "surprise",
                        "fear", "fear", "disgust", "disgust"};
  for (int i = 0; i < 16; ++i) {
    const std::string stem = "2_scott_0_" + std::to_string(ids[i]) + "_" + std::to_string(ids[i]);
    const auto n = parse_beat2_name(stem);
    ASSERT_TRUE(n) << stem;
    EXPECT_STREQ(motion::emotion_name(n->emotion), want[i]) << stem;
  }
  // Outside 1-126 a speech name still parses, but has no emotion; 119-126 is AffectMoCap's
  // enthusiasm (our extension past BEAT2's last sentence).
  EXPECT_EQ(parse_beat2_name("2_scott_0_0_0")->emotion, motion::kUnknownEmotion);
  EXPECT_STREQ(motion::emotion_name(parse_beat2_name("1_actor_0_119_119")->emotion), "enthusiasm");
  EXPECT_EQ(parse_beat2_name("2_scott_0_127_127")->emotion, motion::kUnknownEmotion);
}

TEST(Beat2Names, ConversationIsNeutralWhateverTheSentence) {
  for (const char* stem : {"2_scott_1_1_1", "2_scott_1_80_80", "2_scott_1_111_111", "5_stewart_1_3_4"}) {
    const auto n = parse_beat2_name(stem);
    ASSERT_TRUE(n) << stem;
    EXPECT_EQ(n->recording_type % 2, 1);
    EXPECT_STREQ(motion::emotion_name(n->emotion), "neutral") << stem;
  }
  // Other-language speech (even types) reads the sentence id; types past 7 are not BEAT's.
  EXPECT_STREQ(motion::emotion_name(parse_beat2_name("12_zhao_2_75_75")->emotion), "anger");
  EXPECT_EQ(parse_beat2_name("2_scott_8_75_75")->emotion, motion::kUnknownEmotion);
}

TEST(Beat2Names, RejectsOtherStems) {
  for (const char* stem : {"", "2_scott_0_1", "2_scott_0_1_1_1", "x_scott_0_1_1", "2_scott_a_1_1",
                           "2_scott_0_1_b", "2__0_1_1", "0_scott_0_1_1", "-2_scott_0_1_1",
                           "2_scott_0_1_1 ", "2_3_0_1_1", "2_scott_0_+1_1", "2_scott_0_1.5_1",
                           "1234567890_scott_0_1_1", "2_scott_0_1_1.npz", "2_scott_0_103_103_28s",
                           "smplx_neutral"}) {
    EXPECT_FALSE(parse_beat2_name(stem)) << "'" << stem << "'";
  }
}

}  // namespace
}  // namespace sh::datasets
