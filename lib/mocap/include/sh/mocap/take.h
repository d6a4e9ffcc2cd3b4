// A fitted capture written as a BEAT2 take, so every BEAT2 reader takes it unchanged:
// <dir>/smplxflame_30/<id>.npz (30 fps SMPL-X, BEAT2's keys and dtypes) and <dir>/wave16k/<id>.wav
// (16 kHz mono, cut to the motion's span). The id is S_name_T_a_b as BEAT2's, with the
// sentence id picked in the emotion's BEAT2 range (119-126 for enthusiasm, motion/emotions.h),
// so `data check`, the clip loaders and the balanced emotion sampler read the label from it.
//
// Synchronisation: speech_offset_s is where, on the speech recording's clock, capture frame 0
// was taken. Given, or from timecodes: the capture's start time of day (Motive CSV's Capture
// Start Time) minus the wav's (its Broadcast-WAV time reference).
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "sh/mocap/fit.h"
#include "sh/motion/clip.h"

namespace sh::mocap {

struct TakeLabels {
  int speaker = 1;                   // BEAT2 speaker id field (1-30 in BEAT2; any positive here)
  std::string speaker_name = "actor";
  int recording_type = 0;            // 0: read speech in English (BEAT2's type field)
  int emotion = 0;                   // 0..8 (motion/clip.h, emotions.h)
  int take = 0;                      // picks the sentence id within the emotion's range
};
// "1_actor_0_65_65" for happiness take 0. std::invalid_argument for an emotion outside 0..8 or a
// name with '_' (BEAT2 names split on it).
std::string take_id(const TakeLabels& labels);

// Fitted frames at rate_hz -> a 30 fps clip (rotations slerped, translation lerped), betas the
// subject's (padded to BEAT2's 300 on writing), id and labels from `labels`.
motion::Clip fitted_clip(const FrameFits& fits, const Eigen::VectorXd& betas, double rate_hz,
                         const TakeLabels& labels);

// Seconds of day from Motive's "Capture Start Time" ("2023-05-12 03.45.12.345 PM", also
// ':'-separated and 24-hour forms); nullopt if the text is not such a time.
std::optional<double> motive_start_time_of_day(const std::string& text);

// Seconds of day at a wav's first sample from its Broadcast-WAV (bext) time reference;
// nullopt without one. sh::Error if the file does not open.
std::optional<double> wav_start_time_of_day(const std::filesystem::path& path);

// Writes the take; the speech (any rate, mixed to mono) is resampled to 16 kHz and cut to
// [offset, offset + clip duration), zero-padded where the recording does not cover it; the id
// is listed in <dir>/train_test_split.csv under `split` (the file made or updated, its other
// rows kept). Returns the npz path. Every file is written atomically.
std::filesystem::path write_take(const std::filesystem::path& dir, const motion::Clip& clip,
                                 const std::filesystem::path& speech_wav, double speech_offset_s,
                                 const std::string& split = "train");
// Lists id under split ("train", "val", "test", "additional") in <dir>/train_test_split.csv.
void add_to_split_csv(const std::filesystem::path& dir, const std::string& id, const std::string& split);

}  // namespace sh::mocap
