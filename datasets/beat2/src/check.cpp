// Checking a BEAT2 folder: read every file, collect every problem, summarise what is there.
//
// The check never stops at the first bad file: a user fixing a dataset wants the whole list
// at once. Each problem names the file it is about, in the same "<file>: <problem>" form the
// readers' sh::Error messages have.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include "sh/core/error.h"
#include "sh/core/files.h"
#include "sh/datasets/beat2.h"
#include "sh/io/wav.h"

namespace sh::datasets {
namespace fs = std::filesystem;
using nlohmann::json;
namespace {

constexpr double kBeat2Fps = 30.0;
constexpr int kBeat2Rate = 16000;

std::string seconds_text(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f s", s);
  return buf;
}

json path_or_null(const fs::path& p) { return p.empty() ? json(nullptr) : json(p.string()); }

// Praat TextGrids are ASCII text, sometimes stored as UTF-16; dropping the zero bytes of a
// UTF-16 file leaves the ASCII we need.
std::string textgrid_text(const fs::path& path) {
  std::string raw = read_file(path);
  if (raw.size() >= 2 && ((raw[0] == '\xFF' && raw[1] == '\xFE') || (raw[0] == '\xFE' && raw[1] == '\xFF'))) {
    std::string ascii;
    for (size_t i = 2; i < raw.size(); ++i) {
      if (raw[i] != '\0') ascii += raw[i];
    }
    return ascii;
  }
  if (raw.rfind("\xEF\xBB\xBF", 0) == 0) raw.erase(0, 3);
  return raw;
}

// The TextGrid's end time (its first xmax), from the long ("xmax = 64.097") or the short
// format (xmin and xmax on the two lines after 'Object class = "TextGrid"').
double textgrid_seconds(const fs::path& path) {
  const std::string text = textgrid_text(path);
  if (text.find("ooTextFile") == std::string::npos || text.find("TextGrid") == std::string::npos) {
    throw Error(path.string(), "not a Praat TextGrid (no 'File type = \"ooTextFile\"' header)");
  }
  double xmax = NAN;
  if (size_t k = text.find("xmax ="); k != std::string::npos) {
    xmax = std::strtod(text.c_str() + k + 6, nullptr);
  } else if (size_t c = text.find("Object class"); c != std::string::npos) {
    std::istringstream in(text.substr(c));
    std::string line;
    std::getline(in, line);  // the class line itself
    int seen = 0;
    while (std::getline(in, line)) {
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      if (++seen == 2) {
        xmax = std::strtod(line.c_str(), nullptr);
        break;
      }
    }
  }
  if (!std::isfinite(xmax) || xmax <= 0) throw Error(path.string(), "TextGrid has no end time (xmax)");
  return xmax;
}

// Running totals for the "summary" block.
struct Summary {
  int npz_files = 0, wav_files = 0, textgrids = 0;
  int motion_clips = 0, wavs = 0, paired = 0, motion_only = 0, audio_only = 0;
  long long motion_frames = 0;
  double motion_seconds = 0, wav_seconds = 0, max_mismatch_s = 0;
  std::set<double> fps;
  std::set<int> sample_rates;
  std::map<std::string, int> emotions, speakers, splits;
};

}  // namespace

CheckResult check_beat2_folder(const fs::path& dir, const std::function<void(int, int)>& progress) {
  const Beat2Folder folder = scan_beat2(dir);
  CheckResult result;
  json clips = json::array(), problems = json::array(), notes = json::array();
  Summary sum;

  auto add_problem = [&](json& clip_problems, const std::string& file, const std::string& id,
                         const std::string& text) {
    problems.push_back({{"file", file}, {"problem", text}, {"id", id}});
    clip_problems.push_back(file + ": " + text);
  };
  // Reader errors name the file (or "file.npz[member]"); keep that as the file.
  auto add_error = [&](json& clip_problems, const fs::path& file, const std::string& id,
                       const std::exception& e) {
    if (const auto* err = dynamic_cast<const Error*>(&e)) {
      add_problem(clip_problems, err->path().empty() ? file.string() : err->path(), id, err->problem());
    } else {
      add_problem(clip_problems, file.string(), id, e.what());
    }
  };

  const int total = static_cast<int>(folder.clips.size());
  int done = 0;
  for (const ClipEntry& entry : folder.clips) {
    json c;
    json clip_problems = json::array(), clip_notes = json::array();
    const bool named = entry.name.speaker >= 0;
    c["id"] = entry.id;
    c["speaker"] = named ? json(entry.name.speaker) : json(nullptr);
    c["speaker_name"] = named ? json(entry.name.speaker_name) : json(nullptr);
    c["recording_type"] = named ? json(entry.name.recording_type) : json(nullptr);
    c["sentences"] = named ? json::array({entry.name.sentence_begin, entry.name.sentence_end}) : json(nullptr);
    c["emotion"] = motion::emotion_name(entry.name.emotion);
    c["split"] = entry.split.empty() ? json(nullptr) : json(entry.split);
    c["motion_file"] = path_or_null(entry.motion);
    c["audio_file"] = path_or_null(entry.audio);
    c["textgrid_file"] = path_or_null(entry.textgrid);

    const fs::path& first = !entry.motion.empty() ? entry.motion
                            : !entry.audio.empty() ? entry.audio
                                                   : entry.textgrid;
    if (!named) {
      add_problem(clip_problems, first.string(), entry.id,
                  "file name '" + entry.id + "' is not S_name_T_a_b (speaker id, name, recording type, "
                  "first and last sentence id)");
    }

    double motion_s = NAN, wav_s = NAN;
    if (!entry.motion.empty()) {
      ++sum.npz_files;
      try {
        const motion::Clip clip = read_beat2_npz(entry.motion);
        motion_s = clip.duration_s();
        c["frames"] = clip.frames();
        c["fps"] = clip.fps;
        c["motion_s"] = motion_s;
        c["betas"] = clip.betas.size();
        c["expressions"] = clip.expressions.cols();
        ++sum.motion_clips;
        sum.motion_frames += clip.frames();
        sum.motion_seconds += motion_s;
        sum.fps.insert(clip.fps);
        if (std::abs(clip.fps - kBeat2Fps) > 1e-9) {
          std::ostringstream s;
          s << "motion is at " << clip.fps << " fps, expected 30";
          add_problem(clip_problems, entry.motion.string(), entry.id, s.str());
        }
      } catch (const std::exception& e) {
        add_error(clip_problems, entry.motion, entry.id, e);
      }
    }
    if (!entry.audio.empty()) {
      ++sum.wav_files;
      try {
        const io::WavInfo w = io::probe_wav(entry.audio);
        wav_s = w.duration_s();
        c["wav_s"] = wav_s;
        c["sample_rate"] = w.sample_rate;
        c["channels"] = w.channels;
        c["encoding"] = w.encoding;
        ++sum.wavs;
        sum.wav_seconds += wav_s;
        sum.sample_rates.insert(w.sample_rate);
        if (w.sample_rate != kBeat2Rate) {
          add_problem(clip_problems, entry.audio.string(), entry.id,
                      "sample rate " + std::to_string(w.sample_rate) + " Hz, expected 16000");
        }
        if (w.channels != 1) {
          add_problem(clip_problems, entry.audio.string(), entry.id,
                      std::to_string(w.channels) + " channels, expected mono");
        }
        if (w.frames == 0) add_problem(clip_problems, entry.audio.string(), entry.id, "no samples");
      } catch (const std::exception& e) {
        add_error(clip_problems, entry.audio, entry.id, e);
      }
    }
    if (!entry.textgrid.empty()) {
      ++sum.textgrids;
      try {
        const double tg_s = textgrid_seconds(entry.textgrid);
        c["textgrid_s"] = tg_s;
        if (std::isfinite(wav_s) && std::abs(tg_s - wav_s) > kMaxMismatchS) {
          add_problem(clip_problems, entry.textgrid.string(), entry.id,
                      "TextGrid ends at " + seconds_text(tg_s) + " but the audio lasts " +
                          seconds_text(wav_s) + " (more than 1 s apart)");
        }
      } catch (const std::exception& e) {
        add_error(clip_problems, entry.textgrid, entry.id, e);
      }
    }

    // Positive: the audio runs longer than the motion (BEAT2's loaders cut both to the shorter).
    if (std::isfinite(motion_s) && std::isfinite(wav_s)) {
      const double mismatch = wav_s - motion_s;
      c["mismatch_s"] = mismatch;
      sum.max_mismatch_s = std::max(sum.max_mismatch_s, std::abs(mismatch));
      if (std::abs(mismatch) > kMaxMismatchS) {
        add_problem(clip_problems, entry.motion.string(), entry.id,
                    "motion lasts " + seconds_text(motion_s) + " but its audio " + seconds_text(wav_s) +
                        " (differ by " + seconds_text(std::abs(mismatch)) + ", more than 1 s)");
      }
    }

    std::string status;
    if (!entry.motion.empty() && !entry.audio.empty()) {
      status = "paired";
      ++sum.paired;
    } else if (!entry.motion.empty()) {
      status = "motion only";
      ++sum.motion_only;
      // A co-speech clip without its speech can be neither trained on nor evaluated.
      add_problem(clip_problems, entry.motion.string(), entry.id,
                  "motion without audio (no " + entry.id + ".wav" +
                      (folder.layout_beat2 ? " in wave16k/)" : " beside it)"));
    } else if (!entry.audio.empty()) {
      status = "audio only";
      ++sum.audio_only;
      clip_notes.push_back(entry.audio.string() + ": audio only (no motion)");
    } else {
      status = "textgrid only";
      clip_notes.push_back(entry.textgrid.string() + ": TextGrid only (no motion or audio)");
    }
    c["status"] = status;
    if (!folder.split_csv.empty() && entry.split.empty()) {
      clip_notes.push_back(first.string() + ": not listed in " + folder.split_csv.filename().string());
    }

    sum.emotions[motion::emotion_name(entry.name.emotion)]++;
    sum.speakers[named ? std::to_string(entry.name.speaker) + "_" + entry.name.speaker_name : "unknown"]++;
    sum.splits[entry.split.empty() ? "none" : entry.split]++;

    for (const auto& n : clip_notes) notes.push_back(n);
    c["problems"] = clip_problems;
    c["notes"] = clip_notes;
    clips.push_back(std::move(c));
    if (progress) progress(++done, total);
  }

  for (const std::string& id : folder.listed_without_files) {
    json unused = json::array();  // these belong to no clip entry
    add_problem(unused, folder.split_csv.string(), id,
                "id '" + id + "' is listed but has no npz, wav or TextGrid");
  }
  if (folder.layout_beat2 && folder.split_csv.empty()) {
    notes.push_back((dir / "train_test_split.csv").string() + ": absent, so no clip has a split");
  }
  if (folder.clips.empty()) {
    problems.push_back({{"file", dir.string()}, {"problem", "no npz, wav or TextGrid files found"}, {"id", ""}});
  }

  json summary;
  summary["layout"] = folder.layout_beat2 ? "beat2" : "flat";
  summary["clips"] = folder.clips.size();
  summary["npz_files"] = sum.npz_files;
  summary["wav_files"] = sum.wav_files;
  summary["textgrids"] = sum.textgrids;
  summary["motion_clips"] = sum.motion_clips;
  summary["motion_frames"] = sum.motion_frames;
  summary["motion_seconds"] = sum.motion_seconds;
  summary["fps"] = json(std::vector<double>(sum.fps.begin(), sum.fps.end()));
  summary["wavs"] = sum.wavs;
  summary["wav_seconds"] = sum.wav_seconds;
  summary["sample_rates"] = json(std::vector<int>(sum.sample_rates.begin(), sum.sample_rates.end()));
  summary["paired"] = sum.paired;
  summary["motion_only"] = sum.motion_only;
  summary["audio_only"] = sum.audio_only;
  summary["max_mismatch_s"] = sum.max_mismatch_s;
  summary["emotions"] = sum.emotions;
  summary["speakers"] = sum.speakers;
  summary["splits"] = sum.splits;
  summary["split_csv"] = path_or_null(folder.split_csv);
  summary["problems"] = problems.size();
  summary["notes"] = notes.size();

  result.problems = static_cast<int>(problems.size());
  result.report = {{"root", dir.string()}, {"summary", summary}, {"clips", clips},
                   {"problems", problems}, {"notes", notes}};
  return result;
}

}  // namespace sh::datasets
