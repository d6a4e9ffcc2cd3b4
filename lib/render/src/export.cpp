// BVH and GLB skeleton animation, robot npz / CSV (export.h).
#include "sh/render/export.h"

#include <assimp/Exporter.hpp>
#include <assimp/scene.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <cstdio>
#include <map>
#include <sstream>

#include "sh/body/forward.h"
#include "sh/core/error.h"
#include "sh/core/files.h"
#include "sh/io/npy.h"
#include "sh/motion/rotation.h"
#include "sh/retarget/output.h"

namespace sh::render {
namespace fs = std::filesystem;
namespace {

constexpr int kJ = motion::kNumJoints;
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

void check_clip(const fs::path& out, const motion::Clip& clip) {
  if (clip.frames() == 0) throw Error(out.string(), "the clip has no frames");
  if (clip.poses.cols() != motion::kPoseDims) throw Error(out.string(), "the clip's poses are not T x 165");
  if (clip.trans.rows() != clip.frames() || clip.trans.cols() != 3) throw Error(out.string(), "the clip's trans is not T x 3");
  if (!(clip.fps > 0)) throw Error(out.string(), "the clip has no frame rate");
}

// The local rotation the body model applies to joint j in frame k: the axis-angle of the clip,
// plus the mean hand pose unless the model uses flat hands (as lib/body's FK does).
Eigen::Matrix3d local_rotation(const body::BodyModel& body, const motion::Clip& clip, int k, int j) {
  Eigen::Vector3d aa = clip.poses.block<1, 3>(k, 3 * j).transpose();
  if (!body.flat_hand_mean) {
    if (j >= 25 && j < 40) aa += body.hands_mean_left.segment<3>(3 * (j - 25));
    if (j >= 40 && j < 55) aa += body.hands_mean_right.segment<3>(3 * (j - 40));
  }
  return motion::axis_angle_to_matrix(aa);
}

// R = Rz(a) Rx(b) Ry(c): returns (a, b, c) in radians.
Eigen::Vector3d euler_zxy(const Eigen::Matrix3d& R) {
  const double sb = std::clamp(R(2, 1), -1.0, 1.0);
  const double b = std::asin(sb);
  if (std::abs(sb) < 1 - 1e-12) {
    return {std::atan2(-R(0, 1), R(1, 1)), b, std::atan2(-R(2, 0), R(2, 2))};
  }
  // Gimbal lock (b = +-90 deg): only a + c (or a - c) is defined; put it all in a.
  return {std::atan2(R(1, 0), R(0, 0)), b, 0.0};
}

double unwrap_deg(double value, double previous) {
  return value + 360.0 * std::round((previous - value) / 360.0);
}

std::vector<std::vector<int>> children_of(const body::BodyModel& body) {
  std::vector<std::vector<int>> ch(kJ);
  for (int j = 1; j < kJ; ++j) ch[body.parents[j]].push_back(j);
  return ch;
}

}  // namespace

void write_bvh(const fs::path& path, const motion::Clip& clip, const body::BodyModel& body, const BvhOptions& options) {
  check_clip(path, clip);
  if (!(options.scale > 0)) throw Error(path.string(), "the BVH scale must be > 0");
  const motion::RowMatrixXd J = body::shaped_joints(body, clip.betas);
  const auto children = children_of(body);
  const double s = options.scale;
  std::ostringstream out;
  out.precision(6);
  out << std::fixed;
  out << "HIERARCHY\n";
  // Depth-first, children in joint order; channels are written in the same order below.
  std::vector<int> order;
  std::function<void(int, int)> write_joint = [&](int j, int depth) {
    order.push_back(j);
    const std::string ind(2 * depth, ' ');
    const int p = body.parents[j];
    const Eigen::Vector3d off = p < 0 ? Eigen::Vector3d(J.row(j).transpose()) : Eigen::Vector3d((J.row(j) - J.row(p)).transpose());
    out << ind << (p < 0 ? "ROOT " : "JOINT ") << motion::kJointNames[j] << "\n" << ind << "{\n";
    out << ind << "  OFFSET " << s * off.x() << " " << s * off.y() << " " << s * off.z() << "\n";
    out << ind << "  CHANNELS " << (p < 0 ? "6 Xposition Yposition Zposition " : "3 ") << "Zrotation Xrotation Yrotation\n";
    if (children[j].empty()) {
      // End Site: a short stub along the incoming bone (up for a joint with no bone).
      Eigen::Vector3d tip = p < 0 ? Eigen::Vector3d(0, 0.1, 0) : Eigen::Vector3d((J.row(j) - J.row(p)).transpose());
      if (tip.norm() > 1e-9) tip *= std::min(0.5, 0.05 / tip.norm());
      out << ind << "  End Site\n" << ind << "  {\n"
          << ind << "    OFFSET " << s * tip.x() << " " << s * tip.y() << " " << s * tip.z() << "\n"
          << ind << "  }\n";
    }
    for (int c : children[j]) write_joint(c, depth + 1);
    out << ind << "}\n";
  };
  write_joint(0, 0);
  out << "MOTION\nFrames: " << clip.frames() << "\n";
  out.precision(8);
  out << "Frame Time: " << 1.0 / clip.fps << "\n";
  out.precision(6);
  std::vector<Eigen::Vector3d> previous(kJ, Eigen::Vector3d::Zero());
  for (int k = 0; k < clip.frames(); ++k) {
    const Eigen::Vector3d root = J.row(0).transpose() + clip.trans.row(k).transpose();
    out << s * root.x() << " " << s * root.y() << " " << s * root.z();
    for (int j : order) {
      Eigen::Vector3d e = euler_zxy(local_rotation(body, clip, k, j)) * kRadToDeg;
      if (k > 0) {
        for (int a = 0; a < 3; ++a) e[a] = unwrap_deg(e[a], previous[j][a]);
      }
      previous[j] = e;
      out << " " << e.x() << " " << e.y() << " " << e.z();
    }
    out << "\n";
  }
  write_file_atomic(path, out.str());
}

void write_glb(const fs::path& path, const motion::Clip& clip, const body::BodyModel& body) {
  check_clip(path, clip);
  const motion::RowMatrixXd J = body::shaped_joints(body, clip.betas);
  const auto children = children_of(body);
  const int T = clip.frames();

  // The scene owns everything allocated here (aiScene's destructor deletes with delete[]).
  aiScene scene;
  scene.mRootNode = new aiNode("Scene");
  std::vector<aiNode*> nodes(kJ, nullptr);
  for (int j = 0; j < kJ; ++j) nodes[j] = new aiNode(std::string(motion::kJointNames[j]));
  for (int j = 0; j < kJ; ++j) {
    const int p = body.parents[j];
    const Eigen::Vector3d off = p < 0 ? Eigen::Vector3d(J.row(j).transpose()) : Eigen::Vector3d((J.row(j) - J.row(p)).transpose());
    aiMatrix4x4 m;
    m.a4 = static_cast<float>(off.x());
    m.b4 = static_cast<float>(off.y());
    m.c4 = static_cast<float>(off.z());
    nodes[j]->mTransformation = m;
    if (!children[j].empty()) {
      nodes[j]->mNumChildren = static_cast<unsigned>(children[j].size());
      nodes[j]->mChildren = new aiNode*[children[j].size()];
      for (size_t c = 0; c < children[j].size(); ++c) {
        nodes[j]->mChildren[c] = nodes[children[j][c]];
        nodes[children[j][c]]->mParent = nodes[j];
      }
    }
  }
  scene.mRootNode->mNumChildren = 1;
  scene.mRootNode->mChildren = new aiNode*[1]{nodes[0]};
  nodes[0]->mParent = scene.mRootNode;
  // glTF wants a material list even without meshes in some exporter paths: one default.
  scene.mNumMaterials = 1;
  scene.mMaterials = new aiMaterial*[1]{new aiMaterial()};

  auto* anim = new aiAnimation();
  anim->mName = aiString(clip.id.empty() ? std::string("motion") : clip.id);
  anim->mTicksPerSecond = clip.fps;
  anim->mDuration = std::max(0, T - 1);
  anim->mNumChannels = kJ;
  anim->mChannels = new aiNodeAnim*[kJ];
  for (int j = 0; j < kJ; ++j) {
    auto* ch = new aiNodeAnim();
    ch->mNodeName = aiString(std::string(motion::kJointNames[j]));
    ch->mNumRotationKeys = T;
    ch->mRotationKeys = new aiQuatKey[T];
    for (int k = 0; k < T; ++k) {
      const motion::Quat q = motion::matrix_to_quat(local_rotation(body, clip, k, j));
      ch->mRotationKeys[k] = aiQuatKey(k, aiQuaternion(float(q[0]), float(q[1]), float(q[2]), float(q[3])));
    }
    const int p = body.parents[j];
    const Eigen::Vector3d off = p < 0 ? Eigen::Vector3d(J.row(j).transpose()) : Eigen::Vector3d((J.row(j) - J.row(p)).transpose());
    const int npos = p < 0 ? T : 1;
    ch->mNumPositionKeys = npos;
    ch->mPositionKeys = new aiVectorKey[npos];
    for (int k = 0; k < npos; ++k) {
      const Eigen::Vector3d v = p < 0 ? Eigen::Vector3d(off + clip.trans.row(k).transpose()) : off;
      ch->mPositionKeys[k] = aiVectorKey(k, aiVector3D(float(v.x()), float(v.y()), float(v.z())));
    }
    ch->mNumScalingKeys = 1;
    ch->mScalingKeys = new aiVectorKey[1]{aiVectorKey(0, aiVector3D(1, 1, 1))};
    anim->mChannels[j] = ch;
  }
  scene.mNumAnimations = 1;
  scene.mAnimations = new aiAnimation*[1]{anim};

  AtomicFile file(path);
  Assimp::Exporter exporter;
  if (exporter.Export(&scene, "glb2", file.temp_path().string()) != AI_SUCCESS)
    throw Error(path.string(), std::string("assimp's glTF 2 exporter failed: ") + exporter.GetErrorString());
  file.commit();
}

retarget::RobotMotion read_robot_npz(const fs::path& path, const robot::RobotModel& model) {
  const io::NpzFile npz = io::read_npz(path);
  const std::string where = path.string();
  const motion::RowMatrixXd root_pos = npz.at("root_pos").to_matrix();
  const motion::RowMatrixXd root_rot = npz.at("root_rot").to_matrix();
  const motion::RowMatrixXd dof = npz.at("dof_pos").to_matrix();
  const int T = static_cast<int>(dof.rows());
  if (T == 0) throw Error(where, "array 'dof_pos' has no frames");
  io::require_shape(npz.at("root_pos"), {T, 3}, where, "root_pos");
  io::require_shape(npz.at("root_rot"), {T, 4}, where, "root_rot");
  motion::RowMatrixXd vel;
  if (npz.has("dof_vel")) {
    vel = npz.at("dof_vel").to_matrix();
    io::require_shape(npz.at("dof_vel"), {T, dof.cols()}, where, "dof_vel");
  }
  retarget::RobotMotion m;
  m.fps = npz.has("fps") ? npz.at("fps").to_scalar() : 50.0;
  if (!(m.fps > 0) || !std::isfinite(m.fps)) throw Error(where, "'fps' must be a positive number");
  // Column c of the file goes to model joint column[c].
  std::vector<int> column(dof.cols());
  if (npz.has("joint_names")) {
    const auto names = npz.at("joint_names").to_strings();
    if (static_cast<Eigen::Index>(names.size()) != dof.cols())
      throw Error(where, "'joint_names' has " + std::to_string(names.size()) + " names for " +
                             std::to_string(dof.cols()) + " dof_pos columns");
    if (static_cast<int>(names.size()) != model.nq())
      throw Error(where, "has " + std::to_string(names.size()) + " joints, the robot model '" + model.name + "' " +
                             std::to_string(model.nq()));
    std::vector<bool> seen(model.nq(), false);
    for (size_t c = 0; c < names.size(); ++c) {
      const int j = model.joint_index(names[c]);
      if (j < 0) throw Error(where, "joint '" + names[c] + "' is not a joint of the robot model '" + model.name + "'");
      if (seen[j]) throw Error(where, "joint '" + names[c] + "' is listed twice");
      seen[j] = true;
      column[c] = j;
    }
  } else {
    if (dof.cols() != model.nq())
      throw Error(where, "array 'dof_pos' has " + std::to_string(dof.cols()) + " columns, the robot model '" +
                             model.name + "' has " + std::to_string(model.nq()) + " joints");
    for (int c = 0; c < model.nq(); ++c) column[c] = c;
  }
  if (!root_pos.allFinite() || !root_rot.allFinite() || !dof.allFinite() || (vel.size() && !vel.allFinite()))
    throw Error(where, "non-finite values in the motion");
  m.frames.resize(T);
  for (int k = 0; k < T; ++k) {
    retarget::RobotFrame& f = m.frames[k];
    f.root_pos = root_pos.row(k).transpose();
    Eigen::Vector4d q = root_rot.row(k).transpose();
    if (q.norm() < 1e-9) throw Error(where, "root_rot of frame " + std::to_string(k) + " is zero");
    q.normalize();
    if (q[0] < 0) q = -q;
    f.root_rot = q;
    f.dof_pos.resize(model.nq());
    f.dof_vel = Eigen::VectorXd::Zero(model.nq());
    for (Eigen::Index c = 0; c < dof.cols(); ++c) {
      f.dof_pos[column[c]] = dof(k, c);
      if (vel.size()) f.dof_vel[column[c]] = vel(k, c);
    }
  }
  return m;
}

void write_robot_csv(const fs::path& path, const retarget::RobotMotion& motion, const robot::RobotModel& model) {
  retarget::write_motion_csv(path, motion, model);
}

}  // namespace sh::render
