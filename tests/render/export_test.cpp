// BVH and GLB exports read back through assimp give the joint rotations they were written from;
// the robot npz reader and CSV writer.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>

#include <assimp/Importer.hpp>
#include <assimp/scene.h>
#include <gtest/gtest.h>

#include "fixtures.h"
#include "sh/body/forward.h"
#include "sh/body/model.h"
#include "sh/core/files.h"
#include "sh/io/npy.h"
#include "sh/motion/rotation.h"
#include "sh/render/export.h"
#include "sh/retarget/output.h"
#include "sh/robot/g1.h"
#include "sh/testing/testing.h"

namespace {
namespace fs = std::filesystem;
using sh::motion::RowMatrixXd;

// A numpy <U array (ASCII names, UTF-32LE as numpy stores them).
sh::io::NpyArray string_array(const std::vector<std::string>& v) {
  size_t len = 1;
  for (const auto& s : v) len = std::max(len, s.size());
  sh::io::NpyArray a;
  a.dtype = sh::io::DType::kUnicode;
  a.item_size = static_cast<int>(4 * len);
  a.shape = {static_cast<int64_t>(v.size())};
  a.data.assign(v.size() * 4 * len, 0);
  for (size_t i = 0; i < v.size(); ++i) {
    for (size_t c = 0; c < v[i].size(); ++c) a.data[i * 4 * len + 4 * c] = static_cast<uint8_t>(v[i][c]);
  }
  return a;
}

// Random rotations of every joint (angles up to 2.8 rad), plus frames at the Euler
// singularity (x = +-90 degrees) and near angle pi, and a moving root.
sh::motion::Clip random_clip(int frames, unsigned seed) {
  sh::motion::Clip c = sh::testing::render::standing_clip(frames);
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, 1);
  std::uniform_real_distribution<double> u(0, 2.8);
  for (int k = 0; k < frames; ++k) {
    for (int j = 0; j < sh::motion::kNumJoints; ++j) {
      Eigen::Vector3d axis(n(rng), n(rng), n(rng));
      axis.normalize();
      c.poses.block<1, 3>(k, 3 * j) = (u(rng) * axis).transpose();
    }
    c.trans.row(k) << 0.3 * std::sin(k * 0.1), 1.3 + 0.01 * k, -0.2 * k / frames;
  }
  c.poses.block<1, 3>(0, 3 * 18) << 3.14159265358979 / 2, 0, 0;   // gimbal lock in Z X Y
  c.poses.block<1, 3>(1, 3 * 18) << -3.14159265358979 / 2, 0, 0;
  c.poses.block<1, 3>(2, 3 * 5) << 0, 3.1415, 0;                   // near pi
  c.betas = Eigen::VectorXd::Zero(2);
  c.betas << 0.8, -0.5;  // a shaped skeleton: the offsets must follow the betas
  return c;
}

double angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return sh::motion::matrix_to_axis_angle(a.transpose() * b).norm();
}

Eigen::Matrix3d to_matrix(const aiQuaternion& q) {
  return sh::motion::quat_to_matrix(sh::motion::Quat(q.w, q.x, q.y, q.z));
}

const aiNodeAnim* channel(const aiAnimation* a, const std::string& name) {
  for (unsigned i = 0; i < a->mNumChannels; ++i) {
    if (name == a->mChannels[i]->mNodeName.C_Str()) return a->mChannels[i];
  }
  return nullptr;
}

const aiNode* find_node(const aiNode* n, const std::string& name) {
  if (name == n->mName.C_Str()) return n;
  for (unsigned i = 0; i < n->mNumChildren; ++i) {
    if (const aiNode* f = find_node(n->mChildren[i], name)) return f;
  }
  return nullptr;
}

// Every joint's rotation key k equals the clip's rotation within `tol`; the root's position keys
// are its rest position + trans, times `scale`; the joints' rest offsets are the shaped skeleton.
void expect_same_animation(const aiScene* scene, const sh::motion::Clip& clip, double scale, double tol) {
  ASSERT_NE(scene, nullptr);
  ASSERT_GE(scene->mNumAnimations, 1u);
  const aiAnimation* anim = scene->mAnimations[0];
  const sh::body::BodyModel& body = sh::body::standin_body();
  const RowMatrixXd J = sh::body::shaped_joints(body, clip.betas);
  double worst = 0;
  for (int j = 0; j < sh::motion::kNumJoints; ++j) {
    const std::string name(sh::motion::kJointNames[j]);
    const aiNodeAnim* ch = channel(anim, name);
    ASSERT_NE(ch, nullptr) << name;
    ASSERT_EQ(ch->mNumRotationKeys, static_cast<unsigned>(clip.frames())) << name;
    for (int k = 0; k < clip.frames(); ++k) {
      const Eigen::Matrix3d want = sh::motion::axis_angle_to_matrix(Eigen::Vector3d(clip.poses.block<1, 3>(k, 3 * j).transpose()));
      worst = std::max(worst, angle_between(want, to_matrix(ch->mRotationKeys[k].mValue)));
    }
    const aiNode* node = find_node(scene->mRootNode, name);
    ASSERT_NE(node, nullptr) << name;
    if (j > 0) {
      const Eigen::Vector3d off = (J.row(j) - J.row(body.parents[j])).transpose() * scale;
      const aiMatrix4x4& m = node->mTransformation;
      EXPECT_NEAR(m.a4, off.x(), 1e-4 * scale) << name;
      EXPECT_NEAR(m.b4, off.y(), 1e-4 * scale) << name;
      EXPECT_NEAR(m.c4, off.z(), 1e-4 * scale) << name;
    }
  }
  EXPECT_LT(worst, tol) << "largest joint rotation difference [rad]";
  std::printf("largest joint rotation difference after the round trip: %.3g rad\n", worst);
  const aiNodeAnim* root = channel(anim, "pelvis");
  ASSERT_EQ(root->mNumPositionKeys, static_cast<unsigned>(clip.frames()));
  for (int k = 0; k < clip.frames(); ++k) {
    const Eigen::Vector3d p = (J.row(0) + clip.trans.row(k)).transpose() * scale;
    const aiVector3D& v = root->mPositionKeys[k].mValue;
    EXPECT_NEAR(v.x, p.x(), 1e-5 * scale);
    EXPECT_NEAR(v.y, p.y(), 1e-5 * scale);
    EXPECT_NEAR(v.z, p.z(), 1e-5 * scale);
  }
}

// The Must-show check: BVH -> assimp gives the joint rotations within 1e-4 rad.
TEST(Bvh, ReadBackThroughAssimpGivesTheSameJointRotations) {
  const sh::motion::Clip clip = random_clip(40, 7);
  const fs::path bvh = sh::testing::temp_dir("bvh") / "clip.bvh";
  sh::render::write_bvh(bvh, clip, sh::body::standin_body());
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(bvh.string(), 0);
  ASSERT_NE(scene, nullptr) << importer.GetErrorString();
  expect_same_animation(scene, clip, 1.0, 1e-4);
  EXPECT_NEAR(scene->mAnimations[0]->mTicksPerSecond, 30.0, 1e-4);  // assimp keeps 1 / frame time as float
  const std::string text = sh::read_file(bvh);
  EXPECT_NE(text.find("Frames: 40"), std::string::npos);
  EXPECT_NE(text.find("End Site"), std::string::npos);
}

TEST(Bvh, CentimetreScaleScalesOffsetsAndRootOnly) {
  const sh::motion::Clip clip = random_clip(5, 3);
  const fs::path bvh = sh::testing::temp_dir("bvh_cm") / "clip.bvh";
  sh::render::BvhOptions o;
  o.scale = 100;
  sh::render::write_bvh(bvh, clip, sh::body::standin_body(), o);
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(bvh.string(), 0);
  ASSERT_NE(scene, nullptr) << importer.GetErrorString();
  expect_same_animation(scene, clip, 100.0, 1e-4);
}

TEST(Bvh, RejectsAnEmptyClipNamingTheOutput) {
  sh::motion::Clip clip = sh::testing::render::standing_clip(0);
  const fs::path bvh = sh::testing::temp_dir("bvh_bad") / "x.bvh";
  EXPECT_SH_ERROR(sh::render::write_bvh(bvh, clip, sh::body::standin_body()), bvh.string(), "no frames");
  EXPECT_FALSE(fs::exists(bvh));
}

TEST(Glb, SkeletonAnimationReadBackThroughAssimp) {
  const sh::motion::Clip clip = random_clip(12, 11);
  const fs::path glb = sh::testing::temp_dir("glb") / "clip.glb";
  sh::render::write_glb(glb, clip, sh::body::standin_body());
  const std::string bytes = sh::read_file(glb);
  ASSERT_GT(bytes.size(), 1000u);
  EXPECT_EQ(bytes.substr(0, 4), "glTF");
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(glb.string(), 0);
  ASSERT_NE(scene, nullptr) << importer.GetErrorString();
  EXPECT_EQ(scene->mNumMeshes, 0u) << "skeleton only, never a body mesh";
  expect_same_animation(scene, clip, 1.0, 1e-4);
}

TEST(RobotNpz, ReadsTheRetargetOutputAndReordersColumnsByName) {
  const auto& model = sh::robot::g1_model();
  const auto motion = sh::testing::render::standing_robot(model, 7);
  const fs::path dir = sh::testing::temp_dir("robot_npz");
  sh::retarget::write_motion_npz(dir / "a.npz", motion, model);
  const auto back = sh::render::read_robot_npz(dir / "a.npz", model);
  ASSERT_EQ(back.size(), 7);
  EXPECT_EQ(back.fps, 50.0);
  for (int k = 0; k < 7; ++k) {
    EXPECT_TRUE(back.frames[k].dof_pos.isApprox(motion.frames[k].dof_pos, 1e-12));
    EXPECT_TRUE(back.frames[k].root_pos.isApprox(motion.frames[k].root_pos, 1e-12));
  }
  // The same motion with the columns in reverse order and the names saying so.
  auto npz = sh::io::read_npz(dir / "a.npz").members;
  RowMatrixXd dof = npz.at("dof_pos").to_matrix();
  const RowMatrixXd reversed = dof.rowwise().reverse();
  auto names = npz.at("joint_names").to_strings();
  std::reverse(names.begin(), names.end());
  npz["dof_pos"] = sh::io::make_array(reversed, sh::io::DType::kF8);
  npz.erase("dof_vel");
  npz["joint_names"] = string_array(names);
  sh::io::write_npz(dir / "b.npz", npz);
  const auto reordered = sh::render::read_robot_npz(dir / "b.npz", model);
  for (int k = 0; k < 7; ++k) {
    EXPECT_TRUE(reordered.frames[k].dof_pos.isApprox(motion.frames[k].dof_pos, 1e-12)) << k;
  }
  // Without names the columns are taken as they are.
  npz.erase("joint_names");
  sh::io::write_npz(dir / "c.npz", npz);
  const auto unnamed = sh::render::read_robot_npz(dir / "c.npz", model);
  EXPECT_DOUBLE_EQ(unnamed.frames[3].dof_pos[0], motion.frames[3].dof_pos[model.nq() - 1]);
  // A name the model does not have.
  names[4] = "tail_joint";
  npz["joint_names"] = string_array(names);
  sh::io::write_npz(dir / "d.npz", npz);
  EXPECT_SH_ERROR(sh::render::read_robot_npz(dir / "d.npz", model), "d.npz", "tail_joint");
}

TEST(RobotNpz, BadFilesAreErrorsNamingTheFile) {
  const auto& model = sh::robot::g1_model();
  const fs::path dir = sh::testing::temp_dir("robot_npz_bad");
  EXPECT_SH_ERROR(sh::render::read_robot_npz(dir / "missing.npz", model), "missing.npz");
  const auto motion = sh::testing::render::standing_robot(model, 4);
  sh::retarget::write_motion_npz(dir / "a.npz", motion, model);
  auto npz = sh::io::read_npz(dir / "a.npz").members;
  auto no_dof = npz;
  no_dof.erase("dof_pos");
  sh::io::write_npz(dir / "no_dof.npz", no_dof);
  EXPECT_SH_ERROR(sh::render::read_robot_npz(dir / "no_dof.npz", model), "no_dof.npz", "dof_pos");
  auto short_root = npz;
  short_root["root_pos"] = sh::io::make_array(RowMatrixXd::Zero(3, 3), sh::io::DType::kF8);
  sh::io::write_npz(dir / "short.npz", short_root);
  EXPECT_SH_ERROR(sh::render::read_robot_npz(dir / "short.npz", model), "short.npz", "root_pos");
  auto nan = npz;
  RowMatrixXd d = npz.at("dof_pos").to_matrix();
  d(2, 5) = std::nan("");
  nan["dof_pos"] = sh::io::make_array(d, sh::io::DType::kF8);
  sh::io::write_npz(dir / "nan.npz", nan);
  EXPECT_SH_ERROR(sh::render::read_robot_npz(dir / "nan.npz", model), "nan.npz", "non-finite");
}

TEST(RobotCsv, OneRowPerFrameWithTheRetargetColumns) {
  const auto& model = sh::robot::g1_model();
  const auto motion = sh::testing::render::standing_robot(model, 9);
  const fs::path csv = sh::testing::temp_dir("robot_csv") / "g1.csv";
  sh::render::write_robot_csv(csv, motion, model);
  const std::string text = sh::read_file(csv);
  EXPECT_EQ(text.rfind("frame,time_s", 0), 0u) << text.substr(0, 80);
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 10);
  EXPECT_NE(text.find("left_elbow_joint"), std::string::npos);
}

}  // namespace
