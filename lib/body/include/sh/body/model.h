// Body models: the user's SMPL-X npz, or the built-in stand-in from the public-domain
// MakeHuman rig. A BodyModel is read-only after loading (one model serves many threads);
// per-call results live in BodyState (forward.h).
//
// Conventions as SMPL-X: Y up, the body faces +Z, +X is the body's left, metres. Vertices are
// optional: the skeleton alone is enough for FK; skinning needs them.
#pragma once

#include <array>
#include <filesystem>
#include <string>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "sh/motion/skeleton.h"
#include "sh/motion/types.h"

namespace sh::body {

using motion::RowMatrixXd;

struct BodyModel {
  std::string name;    // "standin" or the file it was loaded from
  std::string gender;  // "neutral", "male", "female"
  std::array<int, motion::kNumJoints> parents = motion::kParents;

  // Mesh, V vertices (may be V = 0: skeleton only).
  RowMatrixXd v_template;                           // V x 3
  Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor> faces;  // F x 3
  // Blend shapes, flattened as rows of (vertex, xyz): 3V x K.
  Eigen::MatrixXd shapedirs;  // 3V x num_betas
  Eigen::MatrixXd exprdirs;   // 3V x num_expressions
  Eigen::MatrixXd posedirs;   // 3V x 486 (54 joints x 9, pose feature vec(R_j - I) for j >= 1),
                              // or 3V x 0: no pose blend shapes
  Eigen::SparseMatrix<double, Eigen::RowMajor> j_regressor;  // 55 x V
  Eigen::SparseMatrix<double, Eigen::RowMajor> weights;      // V x 55 skinning weights

  // Rest joints for betas = 0 (55 x 3) and how they move per beta (165 x num_betas, rows x,y,z
  // per joint); for a mesh model these are J_regressor applied to v_template and shapedirs.
  RowMatrixXd rest_joints;
  Eigen::MatrixXd joint_shapedirs;

  // Mean hand pose (axis-angle, 15 joints each) added to the pose unless flat_hand_mean.
  Eigen::VectorXd hands_mean_left = Eigen::VectorXd::Zero(45);
  Eigen::VectorXd hands_mean_right = Eigen::VectorXd::Zero(45);
  bool flat_hand_mean = false;

  int num_vertices() const { return static_cast<int>(v_template.rows()); }
  int num_betas() const { return static_cast<int>(joint_shapedirs.cols()); }
  int num_expressions() const { return static_cast<int>(exprdirs.cols()); }
  bool has_mesh() const { return num_vertices() > 0; }
};

struct SmplxOptions {
  int num_betas = 300;        // capped at what the file has
  int num_expressions = 100;  // capped likewise
  // The reference SMPL-X layer's default is False: hand poses are offsets from the MANO mean
  // hand (BEAT2, EMAGE and GMR rely on this).
  bool flat_hand_mean = false;
};

// Loads SMPLX_{NEUTRAL,MALE,FEMALE}.npz (v1.0: 10 shape + 10 expression columns in shapedirs;
// v1.1/2020: 300 + 100). Validates keys, shapes and finiteness; sh::Error names the file and key.
BodyModel load_smplx(const std::filesystem::path& path, const SmplxOptions& options = {});

// The built-in stand-in: 55 rest joints from the MakeHuman (CC0) game_engine/default rigs
// mapped to SMPL-X joints, about 1.67 m tall, with a procedural capsule mesh, smooth skinning
// weights, a joint regressor that reproduces the rest joints exactly, and two shape directions
// (beta 0: height, about +0.1 m per unit as GMR's 1.66 + 0.1 * beta0 heuristic; beta 1: girth).
// Placed so its soles are 1.30 m below the model origin: BEAT2 root translations then stand it
// on y = 0 as they do SMPL-X. No pose blend shapes (posedirs has 0 columns: a zero 3V x 486
// block would cost memory and time for nothing), no expressions, no mean hand (all zero).
const BodyModel& standin_body();

// A body model from the user's file if `path` is non-empty, the stand-in otherwise.
BodyModel load_body(const std::filesystem::path& path, const SmplxOptions& options = {});

}  // namespace sh::body
