// BEAT2 file names (S_name_T_a_b) and the emotion each speech sentence was recorded with.
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "sh/datasets/beat2.h"
#include "sh/motion/emotions.h"

namespace sh::datasets {
namespace {

// The BEAT readme's sentence ranges; entry e covers sentences up to kLastSentence[e]. The
// ninth, 119-126, is ours: AffectMoCap's enthusiasm (emotions.h), past BEAT2's last sentence.
constexpr int kLastSentence[motion::kNumEmotionLabels] = {64, 72, 80, 86, 94, 102, 110, 118, 126};

// A non-negative decimal integer of at most 9 digits (so it fits an int); -1 otherwise.
int parse_count(const std::string& s) {
  if (s.empty() || s.size() > 9) return -1;
  int value = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return -1;
    value = value * 10 + (c - '0');
  }
  return value;
}

std::vector<std::string> split_underscores(const std::string& s) {
  std::vector<std::string> fields(1);
  for (char c : s) {
    if (c == '_') {
      fields.emplace_back();
    } else {
      fields.back() += c;
    }
  }
  return fields;
}

}  // namespace

SentenceRange emotion_sentences(int emotion) {
  if (emotion < 0 || emotion >= motion::kNumEmotionLabels) {
    throw std::out_of_range("emotion " + std::to_string(emotion) + " has no sentence ids (0..8 do)");
  }
  return {emotion == 0 ? 1 : kLastSentence[emotion - 1] + 1, kLastSentence[emotion]};
}

int emotion_from_sentence(int sentence_id) {
  if (sentence_id < 1) return motion::kUnknownEmotion;
  for (int e = 0; e < motion::kNumEmotionLabels; ++e) {
    if (sentence_id <= kLastSentence[e]) return e;
  }
  return motion::kUnknownEmotion;
}

std::optional<Beat2Name> parse_beat2_name(const std::string& stem) {
  const std::vector<std::string> f = split_underscores(stem);
  if (f.size() != 5 || f[1].empty()) return std::nullopt;
  Beat2Name name;
  name.speaker = parse_count(f[0]);
  name.speaker_name = f[1];
  name.recording_type = parse_count(f[2]);
  name.sentence_begin = parse_count(f[3]);
  name.sentence_end = parse_count(f[4]);
  // Speaker ids count from 1 (the 0-based speaker index is S - 1).
  if (name.speaker < 1 || name.recording_type < 0 || name.sentence_begin < 0 ||
      name.sentence_end < 0) {
    return std::nullopt;
  }
  // A name that is all digits means the fields are shifted (e.g. "2_3_0_1_1"), not a speaker.
  if (parse_count(name.speaker_name) >= 0) return std::nullopt;
  // Even types are read speech (sentence ids carry the emotion), odd types are free
  // conversation, which BEAT labels neutral. Types past 7 are not defined by BEAT.
  if (name.recording_type > 7) {
    name.emotion = motion::kUnknownEmotion;
  } else if (name.recording_type % 2 == 1) {
    name.emotion = 0;
  } else {
    name.emotion = emotion_from_sentence(name.sentence_begin);
  }
  return name;
}

}  // namespace sh::datasets
