// Fitted captures as BEAT2 takes (take.h).
#include "sh/mocap/take.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include <sndfile.h>

#include "sh/core/error.h"
#include "sh/core/files.h"
#include "sh/datasets/beat2.h"
#include "sh/io/wav.h"
#include "sh/motion/emotions.h"
#include "sh/motion/resample.h"

namespace sh::mocap {
std::string take_id(const TakeLabels& labels) {
  if (labels.emotion < 0 || labels.emotion >= motion::kNumEmotionLabels) {
    throw std::invalid_argument("take emotion " + std::to_string(labels.emotion) + " is outside 0..8");
  }
  if (labels.speaker_name.empty() || labels.speaker_name.find('_') != std::string::npos) {
    throw std::invalid_argument("speaker name '" + labels.speaker_name + "' must be non-empty and without '_'");
  }
  if (labels.speaker < 1 || labels.take < 0 || labels.recording_type < 0) {
    throw std::invalid_argument("speaker must be >= 1, take and recording type >= 0");
  }
  const datasets::SentenceRange range = datasets::emotion_sentences(labels.emotion);
  const int sentence = range.first + labels.take % (range.last - range.first + 1);
  return std::to_string(labels.speaker) + "_" + labels.speaker_name + "_" + std::to_string(labels.recording_type) +
         "_" + std::to_string(sentence) + "_" + std::to_string(sentence);
}

motion::Clip fitted_clip(const FrameFits& fits, const Eigen::VectorXd& betas, double rate_hz,
                         const TakeLabels& labels) {
  if (!(rate_hz > 0.0)) throw std::invalid_argument("fitted_clip: the capture rate must be > 0");
  motion::Clip clip;
  clip.id = take_id(labels);
  clip.fps = 30.0;
  clip.poses = motion::resample_axis_angle(fits.poses, rate_hz, 30.0);
  clip.trans = motion::resample_linear(fits.trans, rate_hz, 30.0);
  clip.betas = betas;
  clip.speaker = labels.speaker;
  clip.speaker_name = labels.speaker_name;
  clip.emotion = labels.emotion;
  return clip;
}

std::optional<double> motive_start_time_of_day(const std::string& text) {
  // "YYYY-MM-DD hh.mm.ss.fff AM" (Motive), or with ':' separators, or 24-hour without AM/PM.
  int y = 0, mo = 0, d = 0, h = 0, mi = 0;
  double s = 0.0;
  char sep1 = 0, sep2 = 0;
  int used = 0;
  if (std::sscanf(text.c_str(), "%d-%d-%d %d%c%d%c%lf%n", &y, &mo, &d, &h, &sep1, &mi, &sep2, &s, &used) < 8) {
    return std::nullopt;
  }
  if ((sep1 != '.' && sep1 != ':') || sep2 != sep1 || h < 0 || h > 23 || mi < 0 || mi > 59 || s < 0 || s >= 61) {
    return std::nullopt;
  }
  std::string rest = text.substr(static_cast<size_t>(used));
  while (!rest.empty() && rest.front() == ' ') rest.erase(rest.begin());
  if (rest == "PM" || rest == "pm") {
    if (h < 12) h += 12;
  } else if (rest == "AM" || rest == "am") {
    if (h == 12) h = 0;
  } else if (!rest.empty()) {
    return std::nullopt;
  }
  return 3600.0 * h + 60.0 * mi + s;
}

std::optional<double> wav_start_time_of_day(const std::filesystem::path& path) {
  SF_INFO info{};
  SNDFILE* f = sf_open(path.c_str(), SFM_READ, &info);
  if (!f) throw Error(path.string(), std::string("cannot open: ") + sf_strerror(nullptr));
  SF_BROADCAST_INFO bext{};
  const bool has = sf_command(f, SFC_GET_BROADCAST_INFO, &bext, sizeof bext) == SF_TRUE;
  sf_close(f);
  if (!has || info.samplerate <= 0) return std::nullopt;
  const double samples = static_cast<double>(bext.time_reference_high) * 4294967296.0 + bext.time_reference_low;
  return samples / info.samplerate;
}

void add_to_split_csv(const std::filesystem::path& dir, const std::string& id, const std::string& split) {
  if (split != "train" && split != "val" && split != "test" && split != "additional") {
    throw std::invalid_argument("split '" + split + "' is not train, val, test or additional");
  }
  const auto csv = dir / "train_test_split.csv";
  // scan_beat2 validates an existing csv (and throws sh::Error naming it) before it is rewritten.
  if (std::filesystem::exists(csv)) datasets::scan_beat2(dir);
  // Keep every listed row (also ids whose files are elsewhere), replacing this id's.
  std::string text = "id,type\n";
  if (std::filesystem::exists(csv)) {
    std::ifstream in(csv);
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      if (line.substr(0, line.find(',')) == id) continue;
      text += line + "\n";
    }
  }
  text += id + "," + split + "\n";
  write_file_atomic(csv, text);
}

std::filesystem::path write_take(const std::filesystem::path& dir, const motion::Clip& clip,
                                 const std::filesystem::path& speech_wav, double speech_offset_s,
                                 const std::string& split) {
  if (!std::isfinite(speech_offset_s)) throw std::invalid_argument("write_take: the speech offset must be finite");
  // Read the speech first: a bad wav must leave nothing written.
  const io::Audio speech = io::read_wav_16k(speech_wav);
  io::Audio cut;
  cut.sample_rate = 16000;
  const long n = std::lround(clip.duration_s() * 16000.0);
  const long start = std::lround(speech_offset_s * 16000.0);
  cut.samples.assign(static_cast<size_t>(std::max(0L, n)), 0.0f);
  for (long i = 0; i < n; ++i) {
    const long k = start + i;
    if (k >= 0 && k < static_cast<long>(speech.samples.size())) cut.samples[static_cast<size_t>(i)] = speech.samples[static_cast<size_t>(k)];
  }
  const auto npz = dir / "smplxflame_30" / (clip.id + ".npz");
  std::filesystem::create_directories(npz.parent_path());
  std::filesystem::create_directories(dir / "wave16k");
  io::write_wav(dir / "wave16k" / (clip.id + ".wav"), cut);
  datasets::write_beat2_npz(npz, clip);
  add_to_split_csv(dir, clip.id, split);
  return npz;
}

}  // namespace sh::mocap
