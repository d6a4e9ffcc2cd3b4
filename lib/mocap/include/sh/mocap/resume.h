// Long fits that survive an interruption. The subject fit is kept in <dir>/subject.yaml (the
// refined layout) and <dir>/subject.json (betas, frames, RMS); the per-frame fit runs in blocks
// of block_frames, each written to <dir>/frames_<first>.npz when done. A rerun with the same
// folder loads what is there and fits the rest: stopped four hours into a batch, it loses at most
// one block. Each block starts cold (a rigid alignment) after a 15-frame warm-up taken from the
// block before, so blocks meet without a seam. Files from another capture (another frame count or
// marker set) are refused with an sh::Error naming them, not mixed in.
#pragma once

#include <filesystem>
#include <functional>

#include "sh/mocap/fit.h"

namespace sh::mocap {

SubjectFit fit_subject_resumable(const body::BodyModel& model, const MarkerLayout& layout,
                                 const io::MarkerTrajectories& markers, const FitOptions& options,
                                 const std::filesystem::path& dir);

struct ResumeStats {
  int blocks_loaded = 0;
  int blocks_fitted = 0;
};
FrameFits fit_frames_resumable(const body::BodyModel& model, const SubjectFit& subject,
                               const io::MarkerTrajectories& markers, const FitOptions& options,
                               const motion::RowMatrixXd* glove_hands, const std::filesystem::path& dir,
                               int block_frames = 9000, const std::function<void(int, int)>& progress = {},
                               ResumeStats* stats = nullptr);

}  // namespace sh::mocap
