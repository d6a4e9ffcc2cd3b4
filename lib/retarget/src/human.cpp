#include "sh/retarget/human.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "sh/body/forward.h"
#include "sh/motion/rotation.h"
#include "sh/motion/skeleton.h"

namespace sh::retarget {

Eigen::Matrix3d input_rotation(bool face_x) {
  // Rx(+90): y -> z, z -> -y. The speaker then faces -Y; Rz(+90) turns -Y into +X.
  Eigen::Matrix3d rx;
  rx << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  if (!face_x) return rx;
  Eigen::Matrix3d rz;
  rz << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  return rz * rx;  // x -> y, y -> z, z -> x: SMPL's left/up/forward onto the robot's
}

HumanTargets::HumanTargets(const body::BodyModel& body, const Eigen::VectorXd& betas,
                           const RetargetConfig& config)
    : C0_(input_rotation(config.face_x)), C_(C0_), ground_(config.ground_height) {
  const motion::RowMatrixXd J = body::shaped_joints(body, betas);
  for (int j = 0; j < kUsed; ++j) {
    rest_[j] = J.row(j).transpose();
    parents_[j] = body.parents[j];
    needed_[j] = false;
  }
  height_ = human_height(config, betas);
  ratio_ = height_ / config.human_height_assumption;
  root_ = motion::joint_index(config.human_root);
  if (root_ < 0 || root_ >= kUsed) throw std::invalid_argument("retarget: human root must be a body joint");
  for (const MatchEntry& m : config.match) {
    if (m.human >= kUsed) {
      throw std::invalid_argument("retarget: human joint '" + m.human_joint +
                                  "' is past the wrists (only body joints 0-21 can be matched)");
    }
    Entry e;
    e.joint = m.human;
    e.scale = m.scale * ratio_;
    e.offset = m.pos_offset;
    e.rot_offset = motion::quat_to_matrix(m.rot_offset);
    if (m.human == root_) root_scale_ = e.scale;
    entries_.push_back(e);
  }
  // Mark the joints whose FK is needed (the matched ones and their ancestors).
  for (const Entry& e : entries_) {
    for (int j = e.joint; j >= 0; j = parents_[j]) needed_[j] = true;
  }
  needed_[root_] = true;
}

void HumanTargets::fk(const double* pose, const Eigen::Vector3d& trans, Eigen::Vector3d* p,
                      Eigen::Matrix3d* R) const {
  for (int j = 0; j < kUsed; ++j) {
    if (!needed_[j]) continue;
    const Eigen::Vector3d aa(pose[3 * j], pose[3 * j + 1], pose[3 * j + 2]);
    const Eigen::Matrix3d local = motion::axis_angle_to_matrix(aa);
    const int par = parents_[j];
    if (par < 0) {
      R[j] = local;
      p[j] = rest_[j] + trans;
    } else {
      R[j] = R[par] * local;
      p[j] = p[par] + R[par] * (rest_[j] - rest_[par]);
    }
  }
  for (int j = 0; j < kUsed; ++j) {
    if (!needed_[j]) continue;
    p[j] = C_ * p[j] + shift_;
    R[j] = C_ * R[j];
  }
}

void HumanTargets::clear_canonical() {
  C_ = C0_;
  shift_.setZero();
  canonical_ = false;
  yaw_ = 0.0;
  origin_.setZero();
}

double HumanTargets::canonicalize_from(const double* pose, const Eigen::Vector3d& trans) {
  clear_canonical();
  std::array<Eigen::Vector3d, kUsed> p;
  std::array<Eigen::Matrix3d, kUsed> R;
  fk(pose, trans, p.data(), R.data());
  // SMPL-X's body frame: +X left, +Y up, +Z forward; in the Z-up world those are the columns
  // of R. Heading of the forward axis on the ground; if it points (nearly) straight up or
  // down, the left axis turned by -90 deg about Z gives it.
  const Eigen::Matrix3d& Rr = R[root_];
  Eigen::Vector2d h(Rr(0, 2), Rr(1, 2));
  if (h.norm() < 1e-6) h = Eigen::Vector2d(Rr(1, 0), -Rr(0, 0));
  yaw_ = h.norm() > 0 ? std::atan2(h.y(), h.x()) : 0.0;
  origin_ = Eigen::Vector3d(p[root_].x(), p[root_].y(), 0.0);
  // Rz(-psi0), written out so that the vertical row is exactly (0, 0, 1): heights untouched.
  const double c = std::cos(yaw_), s = std::sin(yaw_);
  Eigen::Matrix3d Rz;
  Rz << c, s, 0, -s, c, 0, 0, 0, 1;
  C_ = Rz * C0_;
  shift_ = -(Rz * origin_);
  canonical_ = true;
  return yaw_;
}

void HumanTargets::joints_z_up(const double* pose, const Eigen::Vector3d& trans,
                               std::vector<Eigen::Vector3d>* pos, std::vector<Eigen::Matrix3d>* rot) const {
  std::array<Eigen::Vector3d, kUsed> p;
  std::array<Eigen::Matrix3d, kUsed> R;
  fk(pose, trans, p.data(), R.data());
  pos->assign(p.begin(), p.end());
  rot->assign(R.begin(), R.end());
  for (int j = 0; j < kUsed; ++j) {
    if (!needed_[j]) {
      (*pos)[j].setConstant(std::numeric_limits<double>::quiet_NaN());
      (*rot)[j].setConstant(std::numeric_limits<double>::quiet_NaN());
    }
  }
}

void HumanTargets::compute(const double* pose, const Eigen::Vector3d& trans, TargetFrame* out) const {
  std::array<Eigen::Vector3d, kUsed> p;
  std::array<Eigen::Matrix3d, kUsed> R;
  fk(pose, trans, p.data(), R.data());
  const int n = num_targets();
  out->pos.resize(n);
  out->rot.resize(n);
  const Eigen::Vector3d root = p[root_];
  const Eigen::Vector3d root_scaled = root_scale_ * root;
  for (int i = 0; i < n; ++i) {
    const Entry& e = entries_[i];
    const Eigen::Matrix3d Rt = R[e.joint] * e.rot_offset;
    Eigen::Vector3d pt = e.joint == root_ ? root_scaled : Eigen::Vector3d(e.scale * (p[e.joint] - root) + root_scaled);
    pt += Rt * e.offset;
    pt.z() -= ground_;
    out->pos[i] = pt;
    out->rot[i] = Rt;
  }
}

}  // namespace sh::retarget
