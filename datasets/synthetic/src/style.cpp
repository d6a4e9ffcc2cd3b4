// Emotion and speaker styles, and the sentence templates.
//
// The numbers are chosen by hand so that each emotion is recognisable from motion alone and
// from speech alone, along the cues the affect literature names (Wallbott 1998 and after):
// anger and happiness large, fast, frequent; sadness small, slow, low, slumped; surprise and
// happiness open and high; fear closed and tense; contempt one-sided and leaning back; disgust
// turning away with pushing palms. They are a test bed's contrasts, not measured statistics.
#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

#include "random.h"
#include "sh/core/error.h"
#include "sh/datasets/beat2.h"
#include "sh/synthetic/corpus.h"

namespace sh::synthetic {
namespace {

EmotionStyle make(int e, speech::Prosody p, double pause, double amp, double min_gap, double max_loop,
                  double prob, double two, Eigen::Vector3d hold, double sp, double syaw, double sroll,
                  double hp, double hroll, double collar, double curl, double spread, double twist,
                  double nod, double stroke_t, double wrist_ext, double travel, double palm_swing) {
  EmotionStyle s;
  s.emotion = e;
  s.prosody = p;
  s.pause_s = pause;
  s.amplitude = amp;
  s.min_gap_s = min_gap;
  s.max_loop_s = max_loop;
  s.stroke_prob = prob;
  s.two_hand_prob = two;
  s.hold = hold;
  s.spine_pitch = sp;
  s.spine_yaw = syaw;
  s.spine_roll = sroll;
  s.head_pitch = hp;
  s.head_roll = hroll;
  s.collar_raise = collar;
  s.finger_curl = curl;
  s.finger_spread = spread;
  s.wrist_twist = twist;
  s.nod = nod;
  s.stroke_time_s = stroke_t;
  s.wrist_extension = wrist_ext;
  s.travel = travel;
  s.palm_swing = palm_swing;
  return s;
}

const std::vector<EmotionStyle>& styles() {
  // hold: (x toward the midline for the right arm is +x; the left arm mirrors), y below the
  // shoulder, z forward. Amplitude in metres; times in seconds; angles in radians.
  static const std::vector<EmotionStyle> kStyles = {
      //   emotion      prosody{rate,pitch,range,vol} pause amp  gap   loop  prob two  hold                    spine p/yaw/roll   head p/roll  collar curl spread twist  nod   stroke  wrist-ext travel palm
      make(0, {165, 50, 50, 100}, 0.900, 0.200, 0.45, 1.00, 0.95, 0.75, {0.02, -0.17, 0.28}, 0.03, 0.00, 0.00, 0.02, 0.00, 0.00, 0.35, 0.00, -0.20, 0.05, 0.50, -0.10, 0.29, 1.35),
      make(1, {185, 68, 85, 125}, 0.675, 0.196, 0.35, 0.80, 0.90, 0.90, {-0.06, -0.22, 0.31}, -0.04, 0.00, 0.00, -0.04, 0.00, -0.03, 0.10, 0.15, -0.90, 0.07, 0.40, 0.05, 0.25, 1.62),
      make(2, {195, 42, 70, 160}, 0.600, 0.230, 0.30, 0.70, 0.95, 0.80, {0.04, -0.18, 0.38}, 0.02, 0.00, 0.00, -0.02, 0.00, 0.10, 1.25, 0.00, 0.55, 0.10, 0.35, -0.15, 0.22, 1.08),
      make(3, {120, 36, 18, 70},  1.650, 0.140, 0.75, 1.40, 0.75, 0.85, {0.04, -0.30, 0.26}, 0.26, 0.00, 0.00, 0.32, 0.00, -0.06, 0.45, 0.00, 0.15, 0.02, 0.80, -0.15, 0.29, 0.81),
      make(4, {150, 45, 40, 100}, 1.050, 0.170, 0.55, 1.10, 0.80, 0.15, {-0.02, -0.30, 0.23}, -0.08, 0.18, 0.05, -0.12, 0.10, 0.00, 0.30, 0.05, -0.60, 0.04, 0.55, 0.10, 0.31, 1.08),
      make(5, {180, 72, 90, 125}, 0.825, 0.184, 0.38, 0.90, 0.85, 0.90, {-0.14, -0.08, 0.30}, -0.16, 0.00, 0.00, -0.16, 0.00, 0.05, 0.05, 0.25, -0.70, 0.06, 0.40, 0.25, 0.25, 1.62),
      make(6, {205, 62, 60, 90},  0.750, 0.090, 0.32, 0.70, 0.80, 0.90, {0.08, -0.14, 0.22}, 0.18, 0.00, 0.00, 0.14, 0.00, 0.22, 0.75, 0.10, 0.30, 0.03, 0.35, 0.45, 0.22, 1.08),
      make(7, {140, 40, 45, 100}, 1.050, 0.138, 0.45, 1.00, 0.70, 0.75, {-0.16, -0.16, 0.32}, -0.05, -0.22, -0.04, -0.04, -0.08, 0.04, 0.20, 0.20, 1.00, 0.05, 0.45, 0.55, 0.18, 1.35),
  };
  return kStyles;
}

// Sentence templates: {a|b|c} picks one alternative. Several per emotion so that clips of
// one emotion do not all say the same thing.
const std::vector<std::vector<std::string>>& templates() {
  static const std::vector<std::vector<std::string>> kTemplates = {
      {  // neutral
       "{The|This} {meeting|report|schedule|project} {starts|continues|ends} {at nine|after lunch|on Monday|next week}.",
       "{I usually|We often|Most people} {take the train|walk to work|drive in} {when it rains|in the morning|on weekdays}.",
       "{The library|The museum|The station} is {on the left|near the river|two streets away}, {past the bank|next to the park|behind the school}.",
       "{First|Then|After that} we {check the numbers|write the summary|send the files} and {compare the results|plan the next step|close the ticket}.",
       "{It takes|It usually takes|It should take} about {ten|twenty|forty} minutes {to get there|to finish|to set up}."},
      {  // happiness
       "{I am so happy|This is wonderful|What great news}, {we finally did it|you made my day|everything worked out}!",
       "{I love|I really enjoy|I am delighted by} {the way|how nicely} {we worked together|it all came out|the party went}!",
       "{Thank you so much|That is fantastic|How lovely}, {I cannot stop smiling|this is the best day|I feel wonderful} today!",
       "{Guess what|Listen to this}, {we won the prize|my sister is getting married|the trip is booked}, {it is amazing|I am thrilled}!"},
      {  // anger
       "{This is unacceptable|I have had enough|Stop it right now}, {you never listen|nobody told me|this is the third time}!",
       "{How dare you|Why would you|Who said you could} {take my seat|break the rules|ignore my message} {again|like that|without asking}?",
       "{I told you|I warned you|I said it} {twice|clearly|yesterday}, {and you still did it|and nothing changed|so do not blame me}!",
       "{Get out|Leave now|Enough}, {I do not want to hear it|this is ridiculous|I am furious} {anymore|with you|today}!"},
      {  // sadness
       "{I miss her|I miss them|I miss those days} {so much|every day|more than ever}, {nothing feels the same|it still hurts}.",
       "{It is over|We lost|They left}, {and I do not know|and I cannot see|and nobody knows} {what to do|why it happened|how to go on}.",
       "{I tried|I really tried|I did my best}, {but it was not enough|but I failed|but nobody came} {in the end|this time}.",
       "{The house is empty|The garden is quiet|The room is cold} {now|tonight|since then}, {and I feel alone|and I keep crying}."},
      {  // contempt
       "{Oh please|Really|Come on}, {that is your best idea|you call that work|nobody believes that}?",
       "{I suppose|I guess|Apparently} {some people|they|you} {think that is clever|cannot do better|never learn}.",
       "{How typical|What a surprise|Of course}, {he forgot again|they missed the point|you needed help} {as usual|once more}.",
       "{Whatever|Fine}, {do it your way|keep believing that|if that makes you feel important}."},
      {  // surprise
       "{Wow|Oh my goodness|No way}, {I did not expect that|you are here|that is incredible}!",
       "{Really|Are you serious|Is that true}? {You did all this|She said yes|It is already finished} {by yourself|last night|so soon}?",
       "{What|Oh}! {The lights went out|The door just opened|The package arrived} {all of a sudden|right now|out of nowhere}!",
       "{I cannot believe it|Look at that|Unbelievable}, {it is snowing|he actually came|we are on television} {in May|after all|tonight}!"},
      {  // fear
       "{Did you hear that|What was that|Something is moving}? {I think someone is outside|Please stay close|Do not open the door}.",
       "{I am scared|I am afraid|I am nervous} {of the dark|to go alone|of what comes next}, {please help me|hold my hand}.",
       "{Quick|Hurry|Run}, {the water is rising|the bridge is shaking|they are coming} {behind us|too fast|right now}!",
       "{What if|Maybe} {the car breaks down|nobody finds us|it happens again} {out here|tonight|and we are alone}?"},
      {  // disgust
       "{Ugh|Yuck|Gross}, {that smells terrible|the milk has gone bad|there is hair in my soup}!",
       "{Get that away from me|Put it down|Throw it out}, {it is disgusting|it is rotten|I feel sick}.",
       "{I cannot eat this|I will not touch that|I refuse to clean this}, {it is covered in mould|it is slimy|it is filthy}.",
       "{How can you|Why do you} {eat that|keep that|wear that}? {It makes me sick|It is revolting|That is nasty}."},
  };
  return kTemplates;
}

std::string expand(const std::string& tpl, Rng& rng) {
  std::string out;
  for (size_t i = 0; i < tpl.size(); ++i) {
    if (tpl[i] != '{') {
      out += tpl[i];
      continue;
    }
    const size_t close = tpl.find('}', i);
    std::vector<std::string> alts(1);
    for (size_t k = i + 1; k < close; ++k) {
      if (tpl[k] == '|') {
        alts.emplace_back();
      } else {
        alts.back() += tpl[k];
      }
    }
    out += alts[static_cast<size_t>(rng.below(static_cast<int>(alts.size())))];
    i = close;
  }
  return out;
}

// Distinct voices: a language voice and a variant (voice quality), gender-consistent names.
struct VoiceChoice {
  const char* name;
  const char* voice;
};
constexpr VoiceChoice kVoices[] = {
    {"alex", "en-us+m3"},    {"bea", "en-gb+f3"},      {"carl", "en-gb-x-rp+m1"}, {"dana", "en-us+f2"},
    {"eli", "en-gb-scotland+m5"}, {"fay", "en-us+f4"}, {"gus", "en-us-nyc+m2"},   {"hana", "en-029+f1"},
    {"ivan", "en-gb+m7"},    {"june", "en-gb-x-rp+f5"}, {"kai", "en-us+m4"},      {"lena", "en-gb+f4"},
    {"milo", "en-us+m6"},    {"nora", "en-gb-scotland+f2"}, {"omar", "en-029+m3"}, {"pia", "en-us-nyc+f3"},
    {"quin", "en-gb+m2"},    {"rosa", "en-us+f5"},      {"sam", "en-gb-x-rp+m4"}, {"tess", "en-gb+f1"},
    {"ugo", "en-us+m1"},     {"vera", "en-gb-x-rp+f2"}, {"walt", "en-gb-scotland+m3"}, {"xena", "en-029+f4"},
    {"yuri", "en-us-nyc+m6"}, {"zoe", "en-us+f1"},      {"abe", "en-029+m5"},     {"bo", "en-us-nyc+f4"},
    {"cy", "en-gb-x-gbclan+m2"}, {"di", "en-gb-x-gbclan+f3"}};

}  // namespace

const EmotionStyle& emotion_style(int emotion) {
  if (emotion < 0 || emotion >= motion::kNumEmotions) {
    throw std::out_of_range("emotion_style: emotion " + std::to_string(emotion) + " is not 0..7");
  }
  return styles()[static_cast<size_t>(emotion)];
}

const char* rest_kind_name(RestKind kind) {
  switch (kind) {
    case RestKind::kSides: return "hands at the sides";
    case RestKind::kClasped: return "hands clasped in front";
    case RestKind::kHandOnWrist: return "one hand holding the other wrist";
  }
  return "unknown";
}

std::vector<SpeakerStyle> make_speakers(int count, uint64_t seed) {
  if (count < 1 || count > 30) {
    throw Error("speakers", std::to_string(count) + " is outside 1 .. 30 (BEAT2 speaker ids)");
  }
  std::vector<SpeakerStyle> out;
  for (int i = 0; i < count; ++i) {
    Rng rng{seed, 0x5E4Bull, static_cast<uint64_t>(i)};
    SpeakerStyle s;
    s.id = i + 1;
    s.name = kVoices[i].name;
    s.voice = kVoices[i].voice;
    s.pitch_offset = static_cast<int>(std::lround(rng.uniform(-8, 8)));
    s.rate_offset = static_cast<int>(std::lround(rng.uniform(-15, 15)));
    // One speaker in four is left-handed, the second one always (so two speakers differ).
    s.handedness = (i % 4 == 1) ? -1 : 1;
    s.gesture_rate = rng.uniform(0.75, 1.25);
    s.amplitude_scale = rng.uniform(0.8, 1.2);
    // Rest poses cycle through the kinds, so consecutive speakers always differ visibly.
    s.rest = static_cast<RestKind>(i % 3);
    s.rest_offset = Eigen::Vector3d(rng.uniform(-0.03, 0.03), rng.uniform(-0.04, 0.04), rng.uniform(-0.02, 0.03));
    s.lean = rng.uniform(-0.05, 0.07);
    s.head_tilt = rng.uniform(-0.08, 0.08);
    s.stance = rng.uniform(-0.02, 0.06);
    s.betas[0] = rng.uniform(-0.8, 0.8);
    s.betas[1] = rng.uniform(-0.5, 0.5);
    out.push_back(s);
  }
  return out;
}

std::string sentence_text(int sentence_id, int k, uint64_t seed) {
  const int e = datasets::emotion_from_sentence(sentence_id);
  // BEAT2's eight emotions only (119-126, our enthusiasm, has no synthetic templates).
  if (e < 0 || e >= motion::kNumEmotions) {
    throw Error("sentence", "id " + std::to_string(sentence_id) + " is outside 1 .. 118");
  }
  Rng rng{seed, 0x7E47ull, static_cast<uint64_t>(sentence_id), static_cast<uint64_t>(k)};
  const auto& list = templates()[static_cast<size_t>(e)];
  return expand(list[static_cast<size_t>(rng.below(static_cast<int>(list.size())))], rng);
}

}  // namespace sh::synthetic
