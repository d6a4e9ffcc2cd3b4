// Human side of the retargeting: SMPL-X frames (Y up, facing +Z) -> the world targets of the
// matched robot bodies (Z up), as GMR builds them (robot-side.md 1.2 and 1.4):
//   1. FK of the body joints: R_0 = exp(aa_0), R_i = R_parent exp(aa_i), positions from the
//      shaped rest joints (the stand-in, or the user's SMPL-X model) plus the root translation;
//   2. the one frame conversion of the toolkit: v_z = C v_y, R_z = C R_y, with C = Rx(+90 deg)
//      (GMR's AMASS convention) followed, if face_x, by Rz(+90 deg) so the speaker faces +X as
//      the robot does;
//   2b. canonicalisation (config input_frame.canonicalize; set per response by the
//      Retargeter from the response's first frame, identity until then): in the Z-up world,
//      v' = Rz(-psi0) (v - o0), R' = Rz(-psi0) R, with psi0 the first frame's heading (the
//      root's forward axis, SMPL-X local +Z, projected on the ground) and o0 its root position
//      with z = 0; so that frame's root is at the horizontal origin facing +X, the robot's
//      forward axis, at its own height;
//   3. scaling: s_b = table_b * h / h_assumed with h = 1.66 + 0.1 betas[0] (GMR's heuristic);
//      the root is scaled about the world origin, the others about the root:
//      p_r' = s_r p_r, p_b' = s_b (p_b - p_r) + p_r';
//   4. offsets: R_b' = R_b R_off, p_b'' = p_b' + R_b' o_b, then ground_height taken off z.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sh/body/model.h"
#include "sh/retarget/config.h"

namespace sh::retarget {

// One frame's targets, one per config.match entry (same order).
struct TargetFrame {
  std::vector<Eigen::Vector3d> pos;
  std::vector<Eigen::Matrix3d> rot;
};

// C: SMPL-X / BEAT2 world (Y up, facing +Z) -> robot world (Z up; facing +X if face_x).
Eigen::Matrix3d input_rotation(bool face_x);

class HumanTargets {
 public:
  HumanTargets(const body::BodyModel& body, const Eigen::VectorXd& betas, const RetargetConfig& config);

  // pose: 165 axis-angle values (only the body joints up to the wrists are read),
  // trans: root translation (metres, Y up). No allocation once `out` is sized.
  void compute(const double* pose, const Eigen::Vector3d& trans, TargetFrame* out) const;
  // Step 2b: the canonical transform taken from this frame (pose, trans as in compute()).
  // Returns the heading psi0 [rad] it removes. A root lying with its forward axis vertical
  // takes the heading from its left axis instead.
  double canonicalize_from(const double* pose, const Eigen::Vector3d& trans);
  // Back to no canonicalisation (v' = v).
  void clear_canonical();
  bool canonical() const { return canonical_; }
  double canonical_yaw() const { return yaw_; }                      // psi0 [rad]
  const Eigen::Vector3d& canonical_origin() const { return origin_; }  // o0 (z = 0), Z-up world
  // The unscaled joint positions in the robot world (after steps 2 and 2b), for tests.
  void joints_z_up(const double* pose, const Eigen::Vector3d& trans,
                   std::vector<Eigen::Vector3d>* pos, std::vector<Eigen::Matrix3d>* rot) const;

  double height() const { return height_; }
  double ratio() const { return ratio_; }  // h / h_assumed
  int num_targets() const { return static_cast<int>(entries_.size()); }

 private:
  struct Entry {
    int joint;
    double scale;  // table * ratio
    Eigen::Vector3d offset;
    Eigen::Matrix3d rot_offset;
  };
  void fk(const double* pose, const Eigen::Vector3d& trans, Eigen::Vector3d* p, Eigen::Matrix3d* R) const;

  static constexpr int kUsed = 22;  // joints 0..21 (pelvis .. right_wrist) suffice
  std::array<Eigen::Vector3d, kUsed> rest_;
  std::array<int, kUsed> parents_;
  std::array<bool, kUsed> needed_;
  Eigen::Matrix3d C0_;             // step 2
  Eigen::Matrix3d C_;              // steps 2 and 2b: Rz(-psi0) C0
  Eigen::Vector3d shift_ = Eigen::Vector3d::Zero();  // -Rz(-psi0) o0
  bool canonical_ = false;
  double yaw_ = 0.0;
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  int root_ = 0;
  double root_scale_ = 1.0;
  double ground_ = 0.0;
  double height_ = 1.66;
  double ratio_ = 1.0;
  std::vector<Entry> entries_;
};

}  // namespace sh::retarget
