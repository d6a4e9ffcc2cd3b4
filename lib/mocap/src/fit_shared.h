// What the two fitting stages share (private to lib/mocap).
#pragma once

#include <vector>

#include <ceres/ceres.h>
#include <Eigen/Core>

#include "fit_costs.h"
#include "sh/mocap/fit.h"

namespace sh::mocap::detail {

// One frame's unknowns in one vector: trans 3, root 3, body 63, hands 90.
struct FrameParams {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(6 + kBodyPose + kHandPose);
};

// The layout markers seen in one frame and where.
struct FrameObservation {
  std::vector<int> ids;  // layout marker indices
  std::vector<Eigen::Vector3d> targets;
};

FrameObservation observe(const MatchedMarkers& mm, const io::MarkerTrajectories& markers, int t);
int frame_visible(const MatchedMarkers& mm, const io::MarkerTrajectories& markers, int t);
bool layout_has_fingers(const ResolvedLayout& layout);
// Root translation and orientation that best map the zero-pose model markers onto the targets.
void rigid_align(const body::BodyModel& model, const double* rest, const ResolvedLayout& layout,
                 const std::vector<int>& ids, const std::vector<Eigen::Vector3d>& targets, FrameParams* out);
void set_silent(ceres::Solver::Options* options);
// One frame's problem, solved in place from *x: marker terms (options.weights.data x the
// visible fraction), the pose priors (x pose_scale, raised for missing markers), the spine
// coupling and, given the two previous frames, the constant-velocity term.
void solve_frame(const body::BodyModel& model, const double* rest, const ResolvedLayout& layout,
                 const FrameObservation& obs, const FitOptions& options, bool fit_hands,
                 const Eigen::VectorXd& hand_mean, const FrameParams* prev1, const FrameParams* prev2,
                 double pose_scale, FrameParams* x);

}  // namespace sh::mocap::detail
