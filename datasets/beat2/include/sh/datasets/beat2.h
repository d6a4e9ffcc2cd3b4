// BEAT2 folders: smplxflame_30/*.npz motion, wave16k/*.wav audio, train_test_split.csv,
// optional textgrid/*.TextGrid; or a flat folder holding the same files side by side.
//
// File names are S_name_T_a_b: speaker id S (1-30), speaker name, recording type T
// (0 English speech, 1 English conversation, 2/3 Chinese, 4/5 Spanish, 6/7 Japanese), first and
// last sentence id a, b. The emotion comes from the sentence id for speech recordings (see
// emotion_from_sentence) and is neutral for conversation. (GestureLSM/EMAGE read the recording
// type where the sentence id is, so their emotion is always neutral; we do not repeat that.)
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sh/motion/clip.h"

namespace sh::datasets {

struct Beat2Name {
  int speaker = -1;
  std::string speaker_name;
  int recording_type = -1;
  int sentence_begin = -1;
  int sentence_end = -1;
  int emotion = motion::kUnknownEmotion;
};

// 1-64 neutral, 65-72 happiness, 73-80 anger, 81-86 sadness, 87-94 contempt, 95-102 surprise,
// 103-110 fear, 111-118 disgust; then ours, 119-126 enthusiasm (AffectMoCap, motion/emotions.h);
// -1 outside 1-126.
int emotion_from_sentence(int sentence_id);
// The sentence ids of an emotion (0..8), first and last: its inverse. std::out_of_range outside.
struct SentenceRange {
  int first = 0, last = 0;
};
SentenceRange emotion_sentences(int emotion);
// nullopt if the stem is not of the form S_name_T_a_b.
std::optional<Beat2Name> parse_beat2_name(const std::string& stem);

// One clip's files as found in a folder.
struct ClipEntry {
  std::string id;  // file stem
  Beat2Name name;  // parsed; speaker -1 if the stem does not parse
  std::string split;  // "train", "val", "test", "additional", or "" if not in the csv
  std::filesystem::path motion;    // empty if absent
  std::filesystem::path audio;     // empty if absent
  std::filesystem::path textgrid;  // empty if absent
};

struct Beat2Folder {
  std::filesystem::path root;
  bool layout_beat2 = false;  // true: smplxflame_30/ wave16k/; false: flat folder
  std::vector<ClipEntry> clips;  // sorted by id, numbers in numeric order (1_1 < 9_9 < 10_10)
  std::filesystem::path split_csv;  // train_test_split.csv if found, else empty
  std::vector<std::string> listed_without_files;  // csv ids with no npz, wav or TextGrid
};

// Lists a BEAT2-layout folder or a flat folder (the layout is BEAT2 when smplxflame_30/ or
// wave16k/ exists). Files are paired by stem; names starting with '.' (temporaries) are
// skipped. Throws sh::Error if dir does not exist or is not a folder, or the csv is malformed
// (header other than "id,type", a line without two fields, a type outside
// train/val/test/additional, an id listed twice).
Beat2Folder scan_beat2(const std::filesystem::path& dir);

// Reads one BEAT2 npz: poses (T,165), trans (T,3), betas, optional expressions, gender, model,
// mocap_frame_rate. Labels come from the file name. sh::Error for missing keys, wrong shapes,
// non-finite values, T = 0.
motion::Clip read_beat2_npz(const std::filesystem::path& path);
// Writes the same keys and dtypes as BEAT2 (poses <f4, trans <f8, betas <f4, expressions <f8,
// model/gender <U, mocap_frame_rate <i4), atomically. Missing betas are 300 zeros, missing
// expressions are T x 100 zeros, so the peers' loaders read the file.
void write_beat2_npz(const std::filesystem::path& path, const motion::Clip& clip);

// Validates a folder: every npz and wav read; durations, rates, labels, motion/audio length
// mismatches; every problem found (never stops at the first). The JSON report has
// "clips" (per clip), "summary" {"motion_clips", "motion_frames", "motion_seconds", "fps",
// "wavs", "wav_seconds", "sample_rates", "emotions", "speakers", "splits", ...}, "problems"
// (each {"file", "problem", "id"}) and "notes" (facts worth knowing that do not make the folder
// unusable, e.g. audio without motion).
//
// Problems: an npz or wav that does not read or is invalid, motion not at 30 fps, audio not
// 16 kHz mono, motion without audio, a stem that is not S_name_T_a_b, motion and audio (or
// TextGrid and audio) lengths differing by more than kMaxMismatchS, csv ids with no files, an
// unreadable TextGrid, a folder with no clips. Notes: audio or a TextGrid without motion (a
// speech-only input is still usable to drive the generator), clips missing from the csv, a
// BEAT2-layout folder without a csv. Only a missing folder or a malformed csv throws.
inline constexpr double kMaxMismatchS = 1.0;
struct CheckResult {
  nlohmann::json report;
  int problems = 0;
};
// progress(done, total) is called after each clip when given.
CheckResult check_beat2_folder(const std::filesystem::path& dir,
                               const std::function<void(int, int)>& progress = {});

}  // namespace sh::datasets
