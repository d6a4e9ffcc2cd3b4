// One clip: speech phrase by phrase through espeak-ng, onsets, motion, and the measurements.
#include <algorithm>
#include <cmath>
#include <string>

#include "motion_synth.h"
#include "random.h"
#include "sh/audio/features.h"
#include "sh/audio/onset_precise.h"
#include "sh/body/forward.h"
#include "sh/core/error.h"
#include "sh/datasets/beat2.h"
#include "sh/synthetic/corpus.h"
#include "sh/synthetic/measure.h"

namespace sh::synthetic {
namespace {

constexpr int kRate = 16000;
constexpr double kFps = 30.0;
// A quiet room: white noise at about -66 dBFS, so pauses are not digital silence (as no
// recording is) and the onset detector works against a noise floor as on real speech.
constexpr double kNoiseRms = 5e-4;

// The first and last sample louder than a threshold (espeak pads utterances with silence).
std::pair<size_t, size_t> voiced_span(const std::vector<float>& x, float threshold = 2e-3f) {
  size_t a = 0, b = x.size();
  while (a < b && std::abs(x[a]) < threshold) ++a;
  while (b > a && std::abs(x[b - 1]) < threshold) --b;
  return {a, b};
}

speech::Prosody clip_prosody(const EmotionStyle& st, const SpeakerStyle& spk, Rng& rng) {
  speech::Prosody p = st.prosody;
  p.rate_wpm = std::clamp(p.rate_wpm + spk.rate_offset + static_cast<int>(std::lround(rng.uniform(-6, 6))), 80, 450);
  p.pitch = std::clamp(p.pitch + spk.pitch_offset + static_cast<int>(std::lround(rng.uniform(-3, 3))), 0, 100);
  p.pitch_range = std::clamp(p.pitch_range + static_cast<int>(std::lround(rng.uniform(-5, 5))), 0, 100);
  p.volume = std::clamp(p.volume + static_cast<int>(std::lround(rng.uniform(-5, 5))), 0, 200);
  return p;
}

}  // namespace

std::string ClipSpec::id() const {
  return std::to_string(speaker.id) + "_" + speaker.name + "_" + std::to_string(recording_type) + "_" +
         std::to_string(sentence_id) + "_" + std::to_string(sentence_id);
}

GeneratedClip generate_clip(const ClipSpec& spec) {
  const int emotion = datasets::emotion_from_sentence(spec.sentence_id);
  if (emotion < 0 || emotion >= motion::kNumEmotions) {
    throw Error(spec.id(), "sentence id " + std::to_string(spec.sentence_id) + " is outside 1 .. 118");
  }
  const EmotionStyle& st = emotion_style(emotion);
  Rng rng{spec.seed, 0xC11Full, static_cast<uint64_t>(spec.speaker.id), static_cast<uint64_t>(spec.sentence_id),
          static_cast<uint64_t>(spec.recording_type)};
  GeneratedClip clip;

  // ---- speech: phrases separated by pauses ----
  std::vector<float> audio(static_cast<size_t>(rng.uniform(0.6, 1.0) * kRate), 0.0f);
  for (int k = 0;; ++k) {
    const std::string text = sentence_text(spec.sentence_id, k, spec.seed);
    speech::SpeechOptions opt;
    opt.voice = spec.speaker.voice;
    opt.prosody = clip_prosody(st, spec.speaker, rng);
    const speech::Speech s = speech::synthesize(text, opt);
    const auto [a, b] = voiced_span(s.audio.samples);
    if (b <= a) continue;
    const double now_s = static_cast<double>(audio.size()) / kRate;
    const double len_s = static_cast<double>(b - a) / kRate;
    // Stop before overshooting the target; a clip always has at least one phrase.
    if (k > 0 && now_s + len_s > spec.target_s + 1.5) break;
    const size_t start = audio.size();
    audio.insert(audio.end(), s.audio.samples.begin() + static_cast<std::ptrdiff_t>(a),
                 s.audio.samples.begin() + static_cast<std::ptrdiff_t>(b));
    const double p0 = static_cast<double>(start) / kRate, p1 = static_cast<double>(audio.size()) / kRate;
    clip.phrases.emplace_back(p0, p1);
    clip.transcript += (clip.transcript.empty() ? "" : " ") + text;
    for (size_t w = 0; w < s.words.size(); ++w) {
      GeneratedClip::Word word;
      word.text = s.words[w].word;
      word.begin_s = std::clamp(p0 + (static_cast<double>(s.words[w].sample) - static_cast<double>(a)) / kRate, p0, p1);
      word.end_s = w + 1 < s.words.size()
                       ? std::clamp(p0 + (static_cast<double>(s.words[w + 1].sample) - static_cast<double>(a)) / kRate, p0, p1)
                       : p1;
      clip.words.push_back(word);
    }
    if (p1 >= spec.target_s - 1.0) break;
    const double pause = st.pause_s * rng.uniform(0.7, 1.5);
    audio.resize(audio.size() + static_cast<size_t>(pause * kRate), 0.0f);
  }
  audio.resize(audio.size() + static_cast<size_t>(rng.uniform(0.5, 0.9) * kRate), 0.0f);
  Rng noise{spec.seed, 0x401Eull, static_cast<uint64_t>(spec.speaker.id), static_cast<uint64_t>(spec.sentence_id)};
  for (float& x : audio) x = std::clamp(static_cast<float>(x + kNoiseRms * noise.normal()), -1.0f, 1.0f);
  clip.audio.sample_rate = kRate;
  clip.audio.samples = std::move(audio);

  // ---- analysis of the speech the motion follows ----
  const audio::PreciseOnsets onsets = audio::detect_onsets_precise(clip.audio.samples, kRate);
  clip.onsets_s = onsets.times;
  const int T = static_cast<int>(audio::motion_frame_count(static_cast<int64_t>(clip.audio.samples.size()), kRate));
  std::vector<double> amp(static_cast<size_t>(T), 0.0);
  for (int f = 0; f < T; ++f) {
    const audio::SampleSpan span = audio::motion_frame_span(f, kRate);
    float m = 0;
    for (int64_t i = span.begin; i < span.end; ++i) m = std::max(m, std::abs(clip.audio.samples[static_cast<size_t>(i)]));
    amp[static_cast<size_t>(f)] = m;
  }

  // ---- motion ----
  MotionInput in;
  in.style = &st;
  in.speaker = &spec.speaker;
  in.frames = T;
  in.fps = kFps;
  in.phrases = clip.phrases;
  in.onsets = clip.onsets_s;
  in.frame_amplitude = amp;
  in.seed = hash_keys({spec.seed, static_cast<uint64_t>(spec.speaker.id), static_cast<uint64_t>(spec.sentence_id),
                       static_cast<uint64_t>(spec.recording_type)});
  MotionOutput m = synthesize_motion(in);
  clip.strokes = m.strokes;
  motion::Clip& mc = clip.motion;
  mc.id = spec.id();
  mc.fps = kFps;
  mc.poses = std::move(m.poses);
  mc.trans = std::move(m.trans);
  mc.betas = m.betas;
  mc.gender = "neutral";
  mc.model = "smplx2020";
  mc.speaker = spec.speaker.id;
  mc.speaker_name = spec.speaker.name;
  mc.emotion = emotion;
  mc.transcript = clip.transcript;

  // ---- measurements (FK of what is written) ----
  const motion::RowMatrixXd joints = body::joint_positions(body::standin_body(), mc.betas, mc.poses, mc.trans);
  double speed_sum = 0;
  std::vector<double> dists;
  for (int wj : {20, 21}) {
    const std::vector<double> v = joint_speed(joints, wj, kFps);
    for (double x : v) speed_sum += x;
    for (double s : detect_strokes(v, kFps)) dists.push_back(nearest_distance(s, clip.onsets_s));
  }
  int words_with_onset = 0;
  for (const auto& w : clip.words) words_with_onset += nearest_distance(w.begin_s, clip.onsets_s) <= 0.05;
  const Clearance c = torso_clearance(joints);
  const PoseRanges r = pose_ranges(mc.poses, kFps);
  clip.metrics = {
      {"frames", T},
      {"seconds", T / kFps},
      {"audio_samples", clip.audio.samples.size()},
      {"phrases", clip.phrases.size()},
      {"words", clip.words.size()},
      {"onsets", clip.onsets_s.size()},
      {"strokes_placed", clip.strokes.size()},
      {"strokes_detected", dists.size()},
      {"stroke_onset_median_ms", dists.empty() ? 0.0 : 1000.0 * median(dists)},
      {"words_with_onset_within_50ms", clip.words.empty() ? 0.0 : double(words_with_onset) / clip.words.size()},
      {"mean_hand_speed_m_s", T > 0 ? speed_sum / (2.0 * T) : 0.0},
      {"torso_clearance_m", c.distance},
      {"max_joint_angle_rad", r.max_angle},
      {"max_elbow_flexion_rad", r.max_elbow},
      {"max_angular_speed_rad_s", r.max_angular_speed},
      {"max_angular_speed_joint", r.max_speed_joint},
      {"max_joint_angle_joint", r.max_angle_joint},
  };
  return clip;
}

}  // namespace sh::synthetic
