// Emotion labels beyond BEAT2's eight. BEAT2's labels are 0..7 (clip.h: kNumEmotions, the
// size every BEAT2 table and trained model uses); AffectMoCap's eight are neutral, happiness,
// anger, sadness, surprise, fear, disgust (BEAT2's own) and enthusiasm, which BEAT2 lacks and
// which takes label 8. BEAT2-layout file names carry it as sentence ids 119-126, past BEAT2's
// last (118), so a fitted capture names its emotion the way BEAT2 files do.
#pragma once

#include "sh/motion/clip.h"

namespace sh::motion {

inline constexpr int kEnthusiasm = 8;
inline constexpr int kNumEmotionLabels = 9;  // emotion_name and emotion_from_name cover 0..8

}  // namespace sh::motion
