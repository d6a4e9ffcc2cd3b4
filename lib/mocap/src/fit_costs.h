// Ceres cost functors of the fit (private to lib/mocap). Each is small: one term of the
// objective in fit.h, its residual a weight times a distance in metres or an angle in radians.
#pragma once

#include <vector>

#include <ceres/ceres.h>
#include <Eigen/Core>

#include "sh/body/kinematics.h"
#include "sh/body/model.h"

namespace sh::mocap::detail {

inline constexpr int kBodyJoints = 22;   // pelvis .. right_wrist: what body markers ride on
inline constexpr int kBodyPose = 63;     // joints 1..21 x 3
inline constexpr int kHandPose = 90;     // joints 25..54 x 3 (left 45, right 45)
inline constexpr int kHandBegin = 25;

// Observed markers of one frame and how each rides on the body.
struct MarkerObs {
  std::vector<int> joint;
  std::vector<Eigen::Vector3d> offset;  // from the joint, rest frame
  std::vector<Eigen::Vector3d> target;  // observed position
  double weight = 1.0;
};

// Marker positions of a pose: rot_j offset + pos_j + trans, for the joints the markers use.
// The pose array holds 3 values per joint for joints 0..n-1.
template <typename T>
void place_markers(const body::BodyModel& model, const T* rest, const T* pose, int n, const T* trans,
                   const MarkerObs& obs, T* residual) {
  T rot[9 * motion::kNumJoints], pos[3 * motion::kNumJoints];
  body::pose_joint_frames(model, rest, pose, n, rot, pos);
  for (size_t m = 0; m < obs.joint.size(); ++m) {
    const int j = obs.joint[m];
    const T off[3] = {T(obs.offset[m].x()), T(obs.offset[m].y()), T(obs.offset[m].z())};
    T p[3];
    body::mat3_vec(rot + 9 * j, off, p);
    for (int c = 0; c < 3; ++c) {
      residual[3 * m + c] = T(obs.weight) * (p[c] + pos[3 * j + c] + trans[c] - T(obs.target[m](c)));
    }
  }
}

// Stage two, markers on joints 0..21: blocks trans (3), root (3), body pose (63).
struct BodyMarkerCost {
  const body::BodyModel* model;
  const double* rest;  // shaped rest joints, 55 x 3
  MarkerObs obs;

  template <typename T>
  bool operator()(const T* trans, const T* root, const T* body, T* residual) const {
    T pose[3 * kBodyJoints], rest_t[3 * kBodyJoints];
    for (int c = 0; c < 3; ++c) pose[c] = root[c];
    for (int k = 0; k < kBodyPose; ++k) pose[3 + k] = body[k];
    for (int k = 0; k < 3 * kBodyJoints; ++k) rest_t[k] = T(rest[k]);
    place_markers(*model, rest_t, pose, kBodyJoints, trans, obs, residual);
    return true;
  }
};

// Stage two, markers on the fingers: blocks trans, root, body, hands (90).
struct HandMarkerCost {
  const body::BodyModel* model;
  const double* rest;
  MarkerObs obs;

  template <typename T>
  bool operator()(const T* trans, const T* root, const T* body, const T* hands, T* residual) const {
    constexpr int J = motion::kNumJoints;
    T pose[3 * J], rest_t[3 * J];
    for (int c = 0; c < 3; ++c) pose[c] = root[c];
    for (int k = 0; k < kBodyPose; ++k) pose[3 + k] = body[k];
    for (int k = 3 * kBodyJoints; k < 3 * kHandBegin; ++k) pose[k] = T(0.0);  // jaw, eyes
    for (int k = 0; k < kHandPose; ++k) pose[3 * kHandBegin + k] = hands[k];
    for (int k = 0; k < 3 * J; ++k) rest_t[k] = T(rest[k]);
    place_markers(*model, rest_t, pose, J, trans, obs, residual);
    return true;
  }
};

// Stage one: the same marker term with the shape and the latent offsets free. Parameter
// blocks: betas (nb), latent offsets (3M, the layout's markers), trans, root, body, hands.
// offset_m(betas) = J_at(betas) + local_m - J_joint(betas), as resolve_layout has it.
struct SubjectMarkerCost {
  const body::BodyModel* model;
  int num_betas = 0;
  int n = kBodyJoints;             // joints to pose (55 when fingers carry markers)
  std::vector<int> marker;         // layout marker index of each observation
  std::vector<int> joint, at;      // per observation
  std::vector<Eigen::Vector3d> target;
  double weight = 1.0;

  template <typename T>
  bool operator()(T const* const* blocks, T* residual) const {
    const T* betas = blocks[0];
    const T* local = blocks[1];
    const T* trans = blocks[2];
    const T* root = blocks[3];
    const T* body = blocks[4];
    const T* hands = blocks[5];
    constexpr int J = motion::kNumJoints;
    T rest[3 * J], pose[3 * J];
    for (int k = 0; k < 3 * n; ++k) {
      const int j = k / 3, c = k % 3;
      rest[k] = T(model->rest_joints(j, c));
      for (int b = 0; b < num_betas; ++b) rest[k] += T(model->joint_shapedirs(k, b)) * betas[b];
    }
    for (int c = 0; c < 3; ++c) pose[c] = root[c];
    for (int k = 0; k < kBodyPose; ++k) pose[3 + k] = body[k];
    if (n > kBodyJoints) {
      for (int k = 3 * kBodyJoints; k < 3 * kHandBegin; ++k) pose[k] = T(0.0);
      for (int k = 0; k < kHandPose; ++k) pose[3 * kHandBegin + k] = hands[k];
    }
    T rot[9 * J], pos[3 * J];
    body::pose_joint_frames(*model, rest, pose, n, rot, pos);
    for (size_t i = 0; i < marker.size(); ++i) {
      const int j = joint[i], a = at[i], m = marker[i];
      T off[3], p[3];
      for (int c = 0; c < 3; ++c) off[c] = rest[3 * a + c] + local[3 * m + c] - rest[3 * j + c];
      body::mat3_vec(rot + 9 * j, off, p);
      for (int c = 0; c < 3; ++c) {
        residual[3 * i + c] = T(weight) * (p[c] + pos[3 * j + c] + trans[c] - T(target[i](c)));
      }
    }
    return true;
  }
};

// weight * (x - mean): the Gaussian pose prior, the constant-velocity term and the stage-one
// shape and offset priors. Linear, so its Jacobian is written out.
class WeightedDifference : public ceres::CostFunction {
 public:
  WeightedDifference(Eigen::VectorXd mean, double weight) : mean_(std::move(mean)), weight_(weight) {
    set_num_residuals(static_cast<int>(mean_.size()));
    mutable_parameter_block_sizes()->push_back(static_cast<int>(mean_.size()));
  }
  bool Evaluate(double const* const* x, double* residual, double** jacobian) const override {
    const int n = static_cast<int>(mean_.size());
    for (int i = 0; i < n; ++i) residual[i] = weight_ * (x[0][i] - mean_(i));
    if (jacobian && jacobian[0]) {
      for (int i = 0; i < n * n; ++i) jacobian[0][i] = 0.0;
      for (int i = 0; i < n; ++i) jacobian[0][i * n + i] = weight_;
    }
    return true;
  }

 private:
  Eigen::VectorXd mean_;
  double weight_;
};

// weight * (theta_a - theta_b) for two joints of the body-pose block: the spine prior. With
// markers on the pelvis and the chest only, how a bend splits over spine1-3 is not seen; this
// term splits it evenly instead of letting the zero-mean prior pick one joint.
class JointCoupling : public ceres::SizedCostFunction<3, kBodyPose> {
 public:
  JointCoupling(int a, int b, double weight) : a_(a), b_(b), weight_(weight) {}
  bool Evaluate(double const* const* x, double* residual, double** jacobian) const override {
    const int ia = 3 * (a_ - 1), ib = 3 * (b_ - 1);  // body block starts at joint 1
    for (int c = 0; c < 3; ++c) residual[c] = weight_ * (x[0][ia + c] - x[0][ib + c]);
    if (jacobian && jacobian[0]) {
      for (int i = 0; i < 3 * kBodyPose; ++i) jacobian[0][i] = 0.0;
      for (int c = 0; c < 3; ++c) {
        jacobian[0][c * kBodyPose + ia + c] = weight_;
        jacobian[0][c * kBodyPose + ib + c] = -weight_;
      }
    }
    return true;
  }

 private:
  int a_, b_;
  double weight_;
};

// weight * (theta_j - theta_j of the previous frame) for one joint of the body-pose block: holds
// a joint whose markers are missing where it was, instead of letting the zero-mean prior pull
// the directions the remaining markers no longer see.
class JointHold : public ceres::SizedCostFunction<3, kBodyPose> {
 public:
  JointHold(int joint, const Eigen::Vector3d& previous, double weight)
      : joint_(joint), previous_(previous), weight_(weight) {}
  bool Evaluate(double const* const* x, double* residual, double** jacobian) const override {
    const int i = 3 * (joint_ - 1);
    for (int c = 0; c < 3; ++c) residual[c] = weight_ * (x[0][i + c] - previous_(c));
    if (jacobian && jacobian[0]) {
      for (int k = 0; k < 3 * kBodyPose; ++k) jacobian[0][k] = 0.0;
      for (int c = 0; c < 3; ++c) jacobian[0][c * kBodyPose + i + c] = weight_;
    }
    return true;
  }

 private:
  int joint_;
  Eigen::Vector3d previous_;
  double weight_;
};

}  // namespace sh::mocap::detail
