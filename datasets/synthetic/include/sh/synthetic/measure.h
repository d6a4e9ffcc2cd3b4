// Measurements on motion (FK joint positions) that the generator reports and the tests check:
// hand speed, gesture strokes, torso clearance, joint ranges. They take joint positions as FK
// gives them (T x 165: 55 joints x xyz), so they apply equally to real BEAT2 clips.
#pragma once

#include <vector>

#include "sh/motion/types.h"

namespace sh::synthetic {

// Speed of one joint per frame (m/s): central differences, one-sided at the ends.
std::vector<double> joint_speed(const motion::RowMatrixXd& joints, int joint, double fps);

// Gesture strokes as a viewer sees them: the hand stops at the end of a fast movement.
// A stroke is a local minimum of the speed whose preceding peak (within window_s before it)
// is at least min_peak_m_s and at least peak_ratio times the clip's 95th-percentile speed, and
// whose value is at most depth times that peak. The time is refined between frames by a
// parabola through the minimum and its neighbours.
struct StrokeDetectOptions {
  double window_s = 0.5;
  double min_peak_m_s = 0.10;
  double peak_ratio = 0.35;
  double depth = 0.35;
};
std::vector<double> detect_strokes(const std::vector<double>& speed, double fps,
                                   const StrokeDetectOptions& options = {});

// |t - nearest value in sorted|, or +inf if sorted is empty.
double nearest_distance(double t, const std::vector<double>& sorted);
double median(std::vector<double> values);  // NaN for an empty vector

// The smallest distance of a wrist or elbow (joints 18-21) from the torso axis (the segment
// from the pelvis to the neck), over the frames where the joint lies within the axis' height
// (its projection falls on the segment).
struct Clearance {
  double distance = 1e9;
  int frame = -1;
  int joint = -1;
};
Clearance torso_clearance(const motion::RowMatrixXd& joints);

// Ranges of a T x 165 axis-angle clip: the largest rotation angle of any joint (rad), the
// elbow flexion range, and the largest angular speed of a body joint (rad/s, joints 0-21).
struct PoseRanges {
  double max_angle = 0;
  int max_angle_joint = -1;
  double max_elbow = 0;
  double max_angular_speed = 0;
  int max_speed_joint = -1;
};
PoseRanges pose_ranges(const motion::RowMatrixXd& poses, double fps);

// How a clip moves, for comparing the corpus with real capture (docs/synthetic-corpus.md).
// joints: T x 165 root-fixed positions (the evaluation protocol's: FK without translation).
// Speeds are mean magnitudes of forward differences, in m/s.
struct MotionStats {
  int frames = 0;
  double fps = 30.0;
  double l1_diversity = 0;  // mean over frames of sum |x - clip mean| (sh::eval's formula)
  double wrist_speed = 0;   // the mean of the two wrists (20, 21)
  // Mean speeds of joint groups: torso (spine1-3), head (neck, head), shoulders (collars and
  // shoulders), elbows, fingers (25-54).
  double torso_speed = 0, head_speed = 0, shoulder_speed = 0, elbow_speed = 0, finger_speed = 0;
  // Stillness: frames where both wrists are slower than kStillSpeed; holds are runs of such
  // frames lasting at least kMinHold seconds (count and median length).
  double still_fraction = 0;
  int holds = 0;
  double hold_median_s = 0;
  // Strokes (detect_strokes on each wrist): their rate, and the median time between
  // consecutive strokes of one wrist (stroke period).
  double strokes_per_s = 0;
  double stroke_period_median_s = 0;
};
constexpr double kStillSpeed = 0.10;
constexpr double kMinHold = 0.2;
MotionStats motion_stats(const motion::RowMatrixXd& joints, double fps);
// Frame-weighted mean of several clips' statistics (medians: of the clips' medians).
MotionStats pool_stats(const std::vector<MotionStats>& clips);

}  // namespace sh::synthetic
