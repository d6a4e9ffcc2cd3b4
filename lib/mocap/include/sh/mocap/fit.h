// SMPL-X fitting to labelled markers with Ceres, in MoSh++'s two stages (body-data-mocap.md 3.2;
// the paper's min over beta_s, Theta_t of L_mk + lambda_pose L_pose + lambda_temp L_temp).
//
// Stage one (fit_subject), once per actor: the shape betas and each marker's latent offset from
// a few frames where most markers are seen, with those frames' poses, under marker, shape,
// offset and pose-prior terms, annealed (priors x [1, .5, .25, .125], data / the same); solved by
// alternating shape-and-offsets and poses, then all of them at once at the last factor.
// Stage two (fit_frames), per frame: root translation, global orientation, body pose (and the
// hand pose from finger markers, or taken from the gloves), warm-started from the previous
// frame, under marker, pose-prior, constant-velocity, spine-coupling and hold terms. The first
// frame (and any frame after a lost track) starts from a rigid alignment and three passes at pose
// weight 10x, 5x, 1x.
//
// Each residual is a weight times a quantity (metres for markers, radians for poses) and Ceres
// minimises the sum of their squares, as chumpy does with MoSh's objective dictionary; so the
// weights are MoSh++'s numbers. The pose prior is a zero-mean isotropic Gaussian on the
// axis-angle (MoSh's GMM prior is MPI-licensed and not shipped). Derivatives are Ceres' automatic
// ones through body/kinematics.h, the forward kinematics every other stage uses.
//
// Markers are in the body frame (Y up, metres; see to_body_frame) and matched to the layout by
// label. A marker the layout does not know is ignored (and listed); a layout marker absent from
// the capture is dropped.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "sh/body/model.h"
#include "sh/io/markers.h"
#include "sh/mocap/layout.h"

namespace sh::mocap {

struct FitWeights {
  // Stage two (per frame).
  double data = 400.0;        // x (visible / total markers), as MoSh++
  double body_prior = 1.6;
  double hand_prior = 1.0;
  double velocity = 2.5;      // x (theta_t - (2 theta_{t-1} - theta_{t-2}))
  double spine_coupling = 16.0;  // x (spine1 - spine2), x (spine2 - spine3): ours, not MoSh's
  double hold = 20.0;            // x unseen fraction x (theta_j - theta_j,t-1), joints with markers lost: ours
  double missing_boost = 2.5; // priors x (1 + missing / total x missing_boost)
  // Stage one (per subject).
  double subject_data = 75.0;
  double subject_betas = 10.0;
  double subject_offset = 300.0;      // latent marker near its layout position
  double subject_body_prior = 3.0;
  std::vector<double> anneal = {1.0, 0.5, 0.25, 0.125};
};

struct FitOptions {
  FitWeights weights;
  int subject_frames = 12;   // MoSh++: 12
  unsigned seed = 100;       // MoSh++: 100 (which frames stage one takes)
  int num_betas = 16;        // capped at the model's
  bool fit_offsets = true;   // stage one refines the layout's offsets
  int subject_iterations = 100;
  int frame_iterations = 30;
  int threads = 1;           // stage two: the clip split into this many runs, fitted in parallel
  int min_markers = 6;       // a frame with fewer is not fitted (poses held, reported)
};

// Markers with the layout's names, in the layout's order (columns for absent markers are NaN).
struct MatchedMarkers {
  MarkerLayout spec;               // the layout's markers found in the capture
  ResolvedLayout layout;           // the same, resolved for the body and betas
  std::vector<int> capture_index;  // layout marker m -> capture column
  std::vector<std::string> unknown_labels;  // capture labels the layout lacks
};
// sh::Error (layout name as the path) when fewer than min_markers match.
MatchedMarkers match_markers(const MarkerLayout& layout, const body::BodyModel& model,
                             const io::MarkerTrajectories& markers, int min_markers = 6,
                             const Eigen::VectorXd& betas = {});

// A capture turned into the body frame: Z-up labs (C3D's usual) rotated -90 degrees about X so
// Z becomes Y; Y-up captures (Motive) unchanged.
io::MarkerTrajectories to_body_frame(const io::MarkerTrajectories& markers);

struct SubjectFit {
  Eigen::VectorXd betas;
  MarkerLayout layout;           // the layout with its offsets refined for this subject
  std::vector<int> frames;       // capture frames used
  double rms_m = 0.0;            // marker RMS over those frames at the end
  int iterations = 0;
  std::vector<std::string> ignored_labels;  // capture labels the layout lacks
};
SubjectFit fit_subject(const body::BodyModel& model, const MarkerLayout& layout,
                       const io::MarkerTrajectories& markers, const FitOptions& options = {});

struct FrameFits {
  motion::RowMatrixXd poses;      // T x 165 axis-angle (jaw, eyes 0; hands from gloves or 0)
  motion::RowMatrixXd trans;      // T x 3
  motion::RowMatrixXd residual;   // T x M marker distances (metres), NaN where not seen
  std::vector<std::string> marker_names;  // M, the layout's matched markers
  std::vector<int> unfitted_frames;       // fewer than min_markers seen
  double rms_m = 0.0;             // over every seen marker sample
  double seconds = 0.0;           // wall time of the fit
};

// Per-frame hand pose from gloves (T x 90: left hand 45, right hand 45, axis-angle in SMPL-X's
// finger order), or nullptr. With finger markers in the layout the hands are fitted and the
// glove pose is their prior's mean; without, the glove pose is used as it is.
// progress(frames done, total) is called from the calling thread.
FrameFits fit_frames(const body::BodyModel& model, const SubjectFit& subject,
                     const io::MarkerTrajectories& markers, const FitOptions& options = {},
                     const motion::RowMatrixXd* glove_hands = nullptr,
                     const std::function<void(int, int)>& progress = {});

}  // namespace sh::mocap
