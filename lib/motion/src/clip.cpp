// Emotion labels in BEAT2 order (generator-and-benchmark.md 2: sentence-id ranges map to
// these indices 0..7), then AffectMoCap's enthusiasm (emotions.h).
#include "sh/motion/clip.h"
#include "sh/motion/emotions.h"

#include <array>
#include <cctype>

namespace sh::motion {
namespace {

constexpr std::array<const char*, kNumEmotionLabels> kEmotionNames = {
    "neutral", "happiness", "anger", "sadness", "contempt", "surprise", "fear", "disgust", "enthusiasm"};

bool equal_ignoring_case(const std::string& a, const char* b) {
  size_t i = 0;
  for (; i < a.size() && b[i] != '\0'; ++i) {
    if (std::tolower(static_cast<unsigned char>(a[i])) !=
        std::tolower(static_cast<unsigned char>(b[i]))) {
      return false;
    }
  }
  return i == a.size() && b[i] == '\0';
}

}  // namespace

const char* emotion_name(int emotion) {
  if (emotion < 0 || emotion >= kNumEmotionLabels) return "unknown";
  return kEmotionNames[emotion];
}

int emotion_from_name(const std::string& name) {
  for (int e = 0; e < kNumEmotionLabels; ++e) {
    if (equal_ignoring_case(name, kEmotionNames[e])) return e;
  }
  return kUnknownEmotion;
}

}  // namespace sh::motion
