// The paper's Table II protocol over folders: ground truth of one split of a BEAT2-layout corpus
// against any number of prediction folders (files named as the ground-truth clips), giving per
// method BC, L1 diversity and, with an emotion classifier, how often the motion is named with
// the emotion it was asked for. FGD joins through features_for_fgd when an extractor is given.
//
// Joint positions follow the BEAT2 protocol: the body's FK with the ground-truth clip's betas,
// the method's poses with their global orientation, no translation. BC uses the ground truth's
// speech; its control, BC against mismatched speech, scores each clip's motion against the
// speech of the next clip of the split (the last against the first), so that a model (or a
// corpus) that merely moves rhythmically scores as high there as against its own speech. A prediction shorter than the ground truth is scored over its own length; a missing
// prediction is an sh::Error naming the folder and the first missing ids.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sh/body/model.h"
#include "sh/datasets/beat2.h"
#include "sh/eval/beat_consistency.h"
#include "sh/eval/emotion.h"

namespace sh::eval {

struct BenchmarkOptions {
  std::string split = "test";
  BeatOptions beat;  // reference_* flags reproduce the published code's bugs
};

struct MethodRow {
  std::string name;
  std::string nfe = "-";                 // from the folder's meta.json {"nfe": ...}, if any
  int clips = 0;
  double bc = 0.0;
  double bc_mismatched = -1.0;           // BC against another clip's speech; -1 with one clip
  double l1div = 0.0;
  double emotion_match = -1.0;           // fraction in [0, 1]; -1 without a classifier
  double fgd = -1.0;                     // raw FGD; -1 when not computed
  double wrist_speed = 0.0;              // mean wrist speed, m/s (motion energy; frame-weighted)
  // AIST: mean generation seconds per sentence, when every clip has a `generate --report`
  // beside it (<id>.json); -1 otherwise. aist_context: machine, threads, parameters.
  double aist_s = -1.0;
  nlohmann::json aist_context;
  nlohmann::json per_clip = nlohmann::json::array();
};

// The clips of `split` that have both motion and audio; sh::Error if there are none.
std::vector<datasets::ClipEntry> split_clips(const datasets::Beat2Folder& folder, const std::string& split);

// Called with each scored clip's motion, in the order of `truth`: what else a caller measures on
// the same motion (the tool's FGD features) needs no second read of the files.
using ClipVisitor = std::function<void(const datasets::ClipEntry& truth, const motion::Clip& motion)>;

// Ground truth scored like a method (the table's first row).
MethodRow evaluate_ground_truth(const std::vector<datasets::ClipEntry>& truth, const body::BodyModel& body,
                                const BenchmarkOptions& options, const EmotionClassifier* classifier,
                                const ClipVisitor& visit = {});
// One prediction folder (flat or BEAT2 layout) against the ground truth.
MethodRow evaluate_predictions(const std::filesystem::path& folder, const std::vector<datasets::ClipEntry>& truth,
                               const body::BodyModel& body, const BenchmarkOptions& options,
                               const EmotionClassifier* classifier, const ClipVisitor& visit = {});

// The emotion classifier trained on the corpus' `split` ground truth (e.g. "train").
EmotionClassifier train_emotion_classifier(const datasets::Beat2Folder& folder, const std::string& split,
                                           const body::BodyModel& body, const EmotionTrainOptions& options = {});

// The table: "text" (aligned columns), "markdown" or "csv". FGD printed x10^-1 as the paper does.
std::string format_table(const std::vector<MethodRow>& rows, const std::string& format);

}  // namespace sh::eval
