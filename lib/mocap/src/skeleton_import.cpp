// BVH, glove and AMASS inputs into SMPL-X (skeleton_import.h).
#include "sh/mocap/skeleton_import.h"

#include <cmath>
#include <stdexcept>

#include "sh/body/forward.h"
#include "sh/core/error.h"
#include "sh/io/npy.h"
#include "sh/motion/resample.h"
#include "sh/motion/rotation.h"
#include "sh/motion/skeleton.h"

namespace sh::mocap {
namespace {

JointMap sided(const std::vector<std::pair<std::string, std::string>>& mid,
               const std::vector<std::pair<std::string, std::string>>& left_right) {
  JointMap m = mid;
  for (const auto& [bvh, smplx] : left_right) {
    m.emplace_back("Left" + bvh, "left_" + smplx);
    m.emplace_back("Right" + bvh, "right_" + smplx);
  }
  return m;
}

}  // namespace

JointMap builtin_joint_map(const std::string& name) {
  if (name == "cmu") {
    return sided({{"Hips", "pelvis"}, {"LowerBack", "spine1"}, {"Spine", "spine2"}, {"Spine1", "spine3"},
                  {"Neck1", "neck"}, {"Head", "head"}},
                 {{"UpLeg", "hip"}, {"Leg", "knee"}, {"Foot", "ankle"}, {"ToeBase", "foot"}, {"Shoulder", "collar"},
                  {"Arm", "shoulder"}, {"ForeArm", "elbow"}, {"Hand", "wrist"}});
  }
  if (name == "lafan1") {
    return sided({{"Hips", "pelvis"}, {"Spine", "spine1"}, {"Spine1", "spine2"}, {"Spine2", "spine3"}, {"Neck", "neck"},
                  {"Head", "head"}},
                 {{"UpLeg", "hip"}, {"Leg", "knee"}, {"Foot", "ankle"}, {"Toe", "foot"}, {"Shoulder", "collar"},
                  {"Arm", "shoulder"}, {"ForeArm", "elbow"}, {"Hand", "wrist"}});
  }
  if (name == "mixamo") {
    return sided({{"Hips", "pelvis"}, {"Spine", "spine1"}, {"Spine1", "spine2"}, {"Spine2", "spine3"}, {"Neck", "neck"},
                  {"Head", "head"}},
                 {{"UpLeg", "hip"}, {"Leg", "knee"}, {"Foot", "ankle"}, {"ToeBase", "foot"}, {"Shoulder", "collar"},
                  {"Arm", "shoulder"}, {"ForeArm", "elbow"}, {"Hand", "wrist"}});
  }
  throw std::invalid_argument("unknown BVH joint map '" + name + "' (built in: cmu, lafan1, mixamo)");
}

JointMap detect_joint_map(const io::BvhMotion& bvh) {
  JointMap best;
  int best_found = 0;
  for (const char* name : {"cmu", "mixamo", "lafan1"}) {
    JointMap m = builtin_joint_map(name);
    int found = 0;
    for (const auto& entry : m) found += bvh.find(entry.first) >= 0 ? 1 : 0;
    if (found > best_found) best_found = found, best = m;
  }
  if (best_found < 8) {
    throw std::invalid_argument("the BVH's joint names match no built-in map (cmu, lafan1, mixamo): " +
                                std::to_string(best_found) + " joints found");
  }
  return best;
}

io::MarkerTrajectories bvh_joint_markers(const io::BvhMotion& bvh, const JointMap& map, double scale,
                                         const body::BodyModel& body) {
  std::vector<int> bvh_joint;
  io::MarkerTrajectories out;
  for (const auto& [bvh_name, smplx_name] : map) {
    const int j = bvh.find(bvh_name);
    if (j < 0 || motion::joint_index(smplx_name) < 0) continue;
    bvh_joint.push_back(j);
    out.labels.push_back(smplx_name);
  }
  if (out.labels.size() < 8) throw std::invalid_argument("fewer than 8 BVH joints are mapped to SMPL-X joints");
  const motion::RowMatrixXd all = io::bvh_world_positions(bvh, 1.0);
  if (scale <= 0.0) {
    // Metres per unit from the leg (hip -> knee -> ankle) at frame 0 against the body's.
    auto leg_of = [&](const char* hip, const char* knee, const char* ankle) {
      int idx[3] = {-1, -1, -1};
      const char* names[3] = {hip, knee, ankle};
      for (size_t i = 0; i < out.labels.size(); ++i) {
        for (int k = 0; k < 3; ++k) {
          if (out.labels[i] == names[k]) idx[k] = bvh_joint[i];
        }
      }
      if (idx[0] < 0 || idx[1] < 0 || idx[2] < 0) return -1.0;
      const auto p = [&](int j) { return Eigen::Vector3d(all(0, 3 * j), all(0, 3 * j + 1), all(0, 3 * j + 2)); };
      return (p(idx[0]) - p(idx[1])).norm() + (p(idx[1]) - p(idx[2])).norm();
    };
    const double bvh_leg = leg_of("left_hip", "left_knee", "left_ankle");
    const motion::RowMatrixXd J = body::shaped_joints(body, {});
    const double body_leg = (J.row(1) - J.row(4)).norm() + (J.row(4) - J.row(7)).norm();
    if (!(bvh_leg > 0.0)) throw std::invalid_argument("cannot measure the BVH's leg for its scale: pass a scale");
    scale = body_leg / bvh_leg;
  }
  out.descriptions.assign(out.labels.size(), "");
  out.rate_hz = bvh.rate_hz();
  out.source_units = "bvh";
  out.up_axis = 'y';
  const int T = bvh.num_frames();
  out.positions.resize(T, 3 * static_cast<int>(out.labels.size()));
  for (int t = 0; t < T; ++t) {
    for (size_t m = 0; m < bvh_joint.size(); ++m) {
      for (int c = 0; c < 3; ++c) out.positions(t, 3 * static_cast<int>(m) + c) = scale * all(t, 3 * bvh_joint[m] + c);
    }
  }
  return out;
}

MarkerLayout joint_marker_layout(const JointMap& map) {
  MarkerLayout l;
  l.name = "joints";
  l.skin_distance = 0.0;
  for (const auto& entry : map) {
    const int j = motion::joint_index(entry.second);
    if (j < 0 || l.find(entry.second) >= 0) continue;
    MarkerSpec s;
    s.name = entry.second;
    s.joint = j;
    l.markers.push_back(s);
  }
  return l;
}

motion::RowMatrixXd glove_hand_poses(const io::BvhMotion& bvh, int calibration_frame) {
  const int T = bvh.num_frames();
  if (calibration_frame < 0 || calibration_frame >= T) {
    throw std::invalid_argument("glove calibration frame " + std::to_string(calibration_frame) + " is outside 0.." +
                                std::to_string(T - 1));
  }
  motion::RowMatrixXd out = motion::RowMatrixXd::Zero(T, 90);
  // SMPL-X's finger order inside a hand: index, middle, pinky, ring, thumb.
  const char* fingers[5] = {"Index", "Middle", "Pinky", "Ring", "Thumb"};
  for (int side = 0; side < 2; ++side) {
    for (int f = 0; f < 5; ++f) {
      for (int k = 1; k <= 3; ++k) {
        const std::string name = std::string(side == 0 ? "Left" : "Right") + "Hand" + fingers[f] + std::to_string(k);
        const int j = bvh.find(name);
        if (j < 0) continue;
        const Eigen::Matrix3d calib = io::bvh_local_rotation(bvh, calibration_frame, j);
        const int col = 45 * side + 3 * (3 * f + (k - 1));
        for (int t = 0; t < T; ++t) {
          const Eigen::Matrix3d R = calib.transpose() * io::bvh_local_rotation(bvh, t, j);
          out.block<1, 3>(t, col) = motion::matrix_to_axis_angle(R).transpose();
        }
      }
    }
  }
  return out;
}

motion::Clip read_amass_npz(const std::filesystem::path& path, const body::BodyModel& body) {
  const io::NpzFile npz = io::read_npz(path);
  const std::string where = path.string();
  const motion::RowMatrixXd poses_in = npz.at("poses").to_matrix();
  const int T = static_cast<int>(poses_in.rows());
  if (T == 0) throw Error(where, "array 'poses' has no frames");
  motion::RowMatrixXd poses = motion::RowMatrixXd::Zero(T, motion::kPoseDims);
  if (poses_in.cols() == 165) {
    poses = poses_in;
  } else if (poses_in.cols() == 156) {  // SMPL+H: hands start at 66, no jaw or eyes
    poses.leftCols(66) = poses_in.leftCols(66);
    poses.rightCols(90) = poses_in.rightCols(90);
  } else {
    throw Error(where, "array 'poses' has " + std::to_string(poses_in.cols()) +
                           " columns; AMASS files have 165 (SMPL-X) or 156 (SMPL+H)");
  }
  const motion::RowMatrixXd trans = npz.at("trans").to_matrix();
  if (trans.rows() != T || trans.cols() != 3) throw Error(where, "array 'trans' must be " + std::to_string(T) + " x 3");
  double fps = 0.0;
  for (const char* key : {"mocap_frame_rate", "mocap_framerate"}) {
    if (npz.has(key)) fps = npz.at(key).to_scalar();
  }
  if (!(fps > 0.0) || !std::isfinite(fps)) throw Error(where, "no positive mocap_frame_rate (or mocap_framerate)");
  if (!poses.allFinite() || !trans.allFinite()) throw Error(where, "poses or trans hold NaN or infinite values");
  Eigen::VectorXd betas;
  if (npz.has("betas")) {
    const auto b = npz.at("betas").to_doubles();
    betas = Eigen::Map<const Eigen::VectorXd>(b.data(), static_cast<Eigen::Index>(b.size()));
  }
  // Z up -> Y up: every point p becomes Q p, Q = -90 degrees about X. The root rotation turns by
  // Q; the pelvis (J0 + t) must land at Q (J0 + t), so t' = Q (J0 + t) - J0.
  Eigen::Matrix3d Q;
  Q << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  const Eigen::Vector3d J0 = body::shaped_joints(body, betas).row(0).transpose();
  motion::RowMatrixXd trans_y(T, 3);
  for (int t = 0; t < T; ++t) {
    const Eigen::Vector3d aa = poses.block<1, 3>(t, 0).transpose();
    poses.block<1, 3>(t, 0) = motion::matrix_to_axis_angle(Q * motion::axis_angle_to_matrix(aa)).transpose();
    trans_y.row(t) = (Q * (J0 + trans.row(t).transpose()) - J0).transpose();
  }
  motion::Clip clip;
  clip.id = path.stem().string();
  clip.fps = 30.0;
  clip.poses = motion::resample_axis_angle(poses, fps, 30.0);
  clip.trans = motion::resample_linear(trans_y, fps, 30.0);
  clip.betas = betas;
  if (npz.has("gender")) clip.gender = npz.at("gender").to_string();
  return clip;
}

}  // namespace sh::mocap
