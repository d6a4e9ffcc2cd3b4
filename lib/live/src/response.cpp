// A spoken response streamed to robot references (response.h).
#include "sh/live/response.h"

#include <algorithm>
#include <chrono>

#include "sh/core/error.h"
#include "sh/io/wav.h"
#include "sh/motion/frame333.h"
#include "sh/motion/clip.h"
#include "sh/motion/types.h"
#include "sh/speech/tts.h"
#include "sh/synthetic/corpus.h"

namespace sh::live {

namespace {
double since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}
}  // namespace

Utterance speak(const std::string& text, const std::string& emotion, const std::string& voice) {
  const int e = motion::emotion_from_name(emotion);
  if (e < 0) throw Error("--emotion", "unknown emotion '" + emotion + "'");
  const auto t = std::chrono::steady_clock::now();
  speech::SpeechOptions so;
  so.voice = voice;
  so.prosody = synthetic::emotion_style(e).prosody;
  so.sample_rate = 16000;
  const speech::Speech s = speech::synthesize(text, so);
  Utterance u;
  u.audio_16k = s.audio.samples;
  u.duration_s = s.audio.duration_s();
  u.synthesis_s = since(t);
  return u;
}

Utterance load_speech(const std::string& wav_path) {
  const io::Audio a = io::read_wav_16k(wav_path);
  Utterance u;
  u.audio_16k = a.samples;
  u.duration_s = a.duration_s();
  return u;
}

control::ReferenceMotion to_reference(const retarget::RobotMotion& m, int begin, int end) {
  if (end < 0) end = m.size();
  control::ReferenceMotion r;
  r.fps = m.fps;
  const int k = std::max(0, end - begin);
  const int n = k > 0 ? static_cast<int>(m.frames[begin].dof_pos.size()) : 0;
  r.root_pos.resize(k, 3);
  r.root_rot.resize(k, 4);
  r.dof_pos.resize(k, n);
  r.dof_vel.resize(k, n);
  for (int i = 0; i < k; ++i) {
    const retarget::RobotFrame& f = m.frames[begin + i];
    r.root_pos.row(i) = f.root_pos.transpose();
    r.root_rot.row(i) = f.root_rot.transpose();
    r.dof_pos.row(i) = f.dof_pos.transpose();
    r.dof_vel.row(i) = f.dof_vel.transpose();
  }
  return r;
}

ResponsePipeline::ResponsePipeline(const generate::Generator& generator, const robot::RobotModel& robot,
                                   const body::BodyModel& body, const retarget::RetargetConfig& config)
    : generator_(generator), robot_(robot), body_(body), config_(config) {}

void ResponsePipeline::warm_up(const generate::GenerateOptions& options, double seconds) const {
  Utterance silence;
  silence.audio_16k.assign(static_cast<size_t>(std::max(0.0, seconds) * 16000), 0.0f);
  silence.duration_s = seconds;
  run(silence, options, [](const control::ReferenceMotion&) {});
}

ResponseTiming ResponsePipeline::run(const Utterance& speech, const generate::GenerateOptions& options,
                                     const std::function<void(const control::ReferenceMotion&)>& sink,
                                     double audio_chunk_s) const {
  const auto t0 = std::chrono::steady_clock::now();
  ResponseTiming timing;
  generate::Stream stream(generator_, options);
  retarget::Retargeter retargeter(robot_, body_, Eigen::VectorXd::Zero(300), config_, 30.0);
  retargeter.set_keep_ik_records(false);
  retarget::RobotMotion out;
  out.fps = retargeter.output_fps();
  int handed = 0;
  Eigen::Vector2d last_xz(0, 0);
  int64_t frames_decoded = 0;

  auto hand_over = [&] {
    if (out.size() <= handed) return;
    sink(to_reference(out, handed, out.size()));
    handed = out.size();
    if (timing.first_chunk_s < 0) timing.first_chunk_s = since(t0);
  };
  auto retarget_windows = [&](const std::vector<generate::MotionWindow>& windows) {
    for (const generate::MotionWindow& w : windows) {
      if (w.frames.rows() == 0) continue;
      const auto tr = std::chrono::steady_clock::now();
      // The root is integrated from the stream's first frame: a chunk starts where the last ended.
      const Eigen::Vector2d origin =
          frames_decoded == 0 ? Eigen::Vector2d(0, 0)
                              : Eigen::Vector2d(last_xz + Eigen::Vector2d(w.frames(0, motion::kTransCol),
                                                                          w.frames(0, motion::kTransCol + 2)));
      const motion::DecodedFrames d = motion::decode_frames(w.frames, origin);
      last_xz = Eigen::Vector2d(d.trans(d.trans.rows() - 1, 0), d.trans(d.trans.rows() - 1, 2));
      frames_decoded += w.frames.rows();
      retargeter.push(d.poses, d.trans, &out);
      timing.retarget_s += since(tr);
      hand_over();
    }
  };

  const size_t piece = std::max<size_t>(1, static_cast<size_t>(audio_chunk_s * 16000));
  for (size_t at = 0; at < speech.audio_16k.size(); at += piece) {
    const size_t count = std::min(piece, speech.audio_16k.size() - at);
    const auto tg = std::chrono::steady_clock::now();
    stream.push_audio(speech.audio_16k.data() + at, count);
    const std::vector<generate::MotionWindow> windows = stream.pull();
    timing.generate_s += since(tg);
    retarget_windows(windows);
  }
  const auto tg = std::chrono::steady_clock::now();
  const std::vector<generate::MotionWindow> rest = stream.finish();
  timing.generate_s += since(tg);
  retarget_windows(rest);
  const auto tr = std::chrono::steady_clock::now();
  retargeter.finish(&out);
  timing.retarget_s += since(tr);
  hand_over();
  timing.windows = stream.stats().windows;
  timing.reference_frames = out.size();
  timing.total_s = since(t0);
  return timing;
}

}  // namespace sh::live
