// The synthetic co-speech corpus: real synthesized speech (espeak-ng) and full-body SMPL-X
// motion on the built-in stand-in body, derived from that speech, written in the exact BEAT2
// layout so every stage reads it through the same reader as real data.
//
// What depends on what (docs/synthetic-corpus.md has the long form):
//   sentence id  -> emotion (BEAT2's ranges)            -> sentence templates, prosody, motion style
//   speaker      -> espeak voice, pitch/rate offsets,    -> handedness, rest pose, gesture rate,
//                   body shape (betas)                      amplitude, stance
//   speech audio -> precise onsets (lib/audio)          -> gesture stroke times (hits = wrist
//                   phrase boundaries                       speed minima on onsets), idle between phrases
//                   per-frame amplitude                  -> jaw opening
//   seed         -> every random choice, through one counter-based generator per clip, so clips
//                   are independent of thread scheduling and the corpus is byte-identical per seed.
// Nothing depends on anything else: there is no hidden label in the motion beyond these.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "sh/motion/clip.h"
#include "sh/speech/tts.h"

namespace sh::synthetic {

// ---- styles ---------------------------------------------------------------------------------

// How an emotion sounds and moves. Offsets are in metres in the chest frame of the RIGHT arm,
// relative to its shoulder (x toward the body's left, y up, z forward); the left arm mirrors x.
struct EmotionStyle {
  int emotion = 0;
  speech::Prosody prosody;
  double pause_s = 0.6;         // mean pause between phrases
  double amplitude = 0.08;      // stroke lift, m
  double min_gap_s = 0.45;      // shortest time between two strokes of one hand
  double max_loop_s = 1.0;      // longer gaps hold the hand, then loop into the next stroke
  double stroke_prob = 0.6;     // fraction of eligible onsets that get a stroke (gesture rate)
  double two_hand_prob = 0.3;   // probability that a gesture unit uses both hands
  Eigen::Vector3d hold{0.0, -0.3, 0.28};  // gesture-space hold point (arm height, openness)
  double spine_pitch = 0.0;     // rad, + = bent forward (slump), - = upright/back
  double spine_yaw = 0.0;       // rad, turning away
  double spine_roll = 0.0;      // rad, leaning sideways
  double head_pitch = 0.0;      // rad, + = down
  double head_roll = 0.0;
  double collar_raise = 0.0;    // rad, shoulders up (tension)
  double finger_curl = 0.3;     // rad per finger joint: 0 flat/open, ~1.2 fist
  double finger_spread = 0.0;   // rad
  double wrist_twist = 0.0;     // rad, - = palms up, + = palms down
  double wrist_extension = 0.0; // rad, + = palm pushed outward (bent back), - = flexed
  double nod = 0.05;            // head nod on strokes, rad
  double stroke_time_s = 0.5;   // duration of a preparation / loop when not limited by the gap
  double travel = 0.05;         // m: how far apart in gesture space a unit's hits land
  double palm_swing = 0.2;      // rad: how much the palm turns from one hit to the next
};
// The 8 BEAT2 emotions; throws std::out_of_range outside 0..7.
const EmotionStyle& emotion_style(int emotion);

enum class RestKind { kSides = 0, kClasped = 1, kHandOnWrist = 2 };
const char* rest_kind_name(RestKind kind);

// A speaker's personal style.
struct SpeakerStyle {
  int id = 1;                    // BEAT2 speaker id (1-30)
  std::string name;              // lower-case, no '_' (the S_name_ part of file names)
  std::string voice;             // espeak voice, "lang+variant"
  int pitch_offset = 0;          // added to the emotion's pitch
  int rate_offset = 0;           // added to the emotion's rate (wpm)
  int handedness = 1;            // +1 right-handed, -1 left-handed
  double gesture_rate = 1.0;     // scales stroke_prob
  double amplitude_scale = 1.0;  // scales stroke amplitude
  RestKind rest = RestKind::kSides;
  Eigen::Vector3d rest_offset = Eigen::Vector3d::Zero();  // personal shift of the rest hands, m
  double lean = 0.0;             // rad, personal torso pitch
  double head_tilt = 0.0;        // rad, personal head roll
  double stance = 0.0;           // rad, hip abduction (feet apart)
  double betas[2] = {0.0, 0.0};  // stand-in shape: height, girth
};
// Speakers 1..count, each with a distinct espeak voice, deterministic for the seed.
// count must be 1..30 (BEAT2's speaker id range).
std::vector<SpeakerStyle> make_speakers(int count, uint64_t seed);

// The k-th sentence read for BEAT2 sentence id `sentence_id` (1..118): the emotion's templates
// filled from the seed. The same for every speaker (as in BEAT2, all speakers read the same text).
std::string sentence_text(int sentence_id, int k, uint64_t seed);

// ---- one clip -------------------------------------------------------------------------------

struct Stroke {
  double time_s = 0;  // the hit: a wrist speed minimum, placed on a speech onset
  int hand = 1;       // +1 right, -1 left, 0 both
  double onset_s = 0; // the onset it was placed on
};

struct ClipSpec {
  SpeakerStyle speaker;
  int sentence_id = 1;     // 1..118, sets the emotion
  int recording_type = 0;  // BEAT2: 0 English speech
  double target_s = 60.0;  // speech is added phrase by phrase up to about this length
  uint64_t seed = 1;
  std::string id() const;  // S_name_T_a_a
};

struct GeneratedClip {
  motion::Clip motion;             // 30 fps, T = floor(samples * 30 / 16000)
  io::Audio audio;                 // 16 kHz mono
  std::string transcript;
  struct Word {
    std::string text;
    double begin_s = 0, end_s = 0;
  };
  std::vector<Word> words;         // espeak word starts; a word ends where the next starts or its phrase ends
  std::vector<std::pair<double, double>> phrases;  // speech intervals, s
  std::vector<double> onsets_s;    // precise onsets of the audio (lib/audio)
  std::vector<Stroke> strokes;
  nlohmann::json metrics;          // measured on the result (see measure.h)
};
GeneratedClip generate_clip(const ClipSpec& spec);

// ---- the corpus -----------------------------------------------------------------------------

struct CorpusOptions {
  std::filesystem::path out;
  double minutes = 10.0;
  int speakers = 4;
  uint64_t seed = 1;
  std::string profile = "standard";  // "standard": ~60 s clips; "tiny": ~7.5 s clips
  double clip_s = 0.0;               // <= 0: the profile's
  int threads = 2;
};
// Profile defaults for flags the user did not give: tiny = 15 minutes of 7.5 s clips, 2
// speakers: 7-8 clips per speaker and emotion, so that it has held-out clips of every pair and
// enough train clips for a tokenizer to generalise to them (docs/training.md).
struct ProfileDefaults {
  double minutes;
  int speakers;
  double clip_s;
};
ProfileDefaults profile_defaults(const std::string& profile);  // sh::Error for an unknown one

// The clips generate_corpus would make, in order (speaker-major round robin of emotions).
std::vector<ClipSpec> plan_corpus(const CorpusOptions& options);

struct CorpusResult {
  nlohmann::json report;  // {"clips": [...], "summary": {...}, "speakers": [...]}
  int clips = 0;
  double seconds = 0.0;
};
// Writes <out>/smplxflame_30/<id>.npz, wave16k/<id>.wav, textgrid/<id>.TextGrid,
// train_test_split.csv and synthetic.json (the generator's manifest), every file atomically.
// A folder that exists, is not empty and has no synthetic.json is refused (sh::Error); one made
// by this generator has its listed files replaced. progress(done, total) after each clip.
CorpusResult generate_corpus(const CorpusOptions& options,
                             const std::function<void(int, int)>& progress = {});

}  // namespace sh::synthetic
