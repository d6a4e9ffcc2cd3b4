// Shared pieces of the body tests: an independent FK/LBS written the textbook way (4 x 4
// matrices composed joint by joint, Eigen's AngleAxis for the rotations), and a small
// procedural model file with the exact keys, dtypes and shapes of SMPLX_NEUTRAL_2020.npz.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "sh/body/model.h"
#include "sh/io/npy.h"
#include "sh/motion/skeleton.h"

namespace sh::body::test {

using motion::RowMatrixXd;
constexpr int kJ = motion::kNumJoints;

inline Eigen::Matrix3d reference_rotation(const Eigen::Vector3d& aa) {
  const double angle = aa.norm();
  if (angle == 0.0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, aa / angle).toRotationMatrix();
}

// The pose the model applies: mean hands added unless flat.
inline Eigen::VectorXd with_mean_hands(const BodyModel& m, Eigen::VectorXd pose) {
  if (!m.flat_hand_mean) {
    pose.segment(75, 45) += m.hands_mean_left;
    pose.segment(120, 45) += m.hands_mean_right;
  }
  return pose;
}

// G_i as 4 x 4 matrices: G_0 = [R_0 | J_0], G_i = G_parent [R_i | J_i - J_parent].
inline std::array<Eigen::Matrix4d, kJ> reference_fk(const RowMatrixXd& J,
                                                    const Eigen::VectorXd& full_pose) {
  std::array<Eigen::Matrix4d, kJ> G;
  for (int j = 0; j < kJ; ++j) {
    Eigen::Matrix4d local = Eigen::Matrix4d::Identity();
    local.topLeftCorner<3, 3>() = reference_rotation(full_pose.segment<3>(3 * j));
    const int p = motion::kParents[j];
    local.topRightCorner<3, 1>() = p < 0 ? Eigen::Vector3d(J.row(j).transpose())
                                         : Eigen::Vector3d((J.row(j) - J.row(p)).transpose());
    G[j] = p < 0 ? local : Eigen::Matrix4d(G[p] * local);
  }
  return G;
}

// Textbook LBS over dense arrays: v_posed = v_shaped + P vec(R - I), v' = sum_i w_i A_i v.
inline RowMatrixXd reference_lbs(const RowMatrixXd& v_shaped, const RowMatrixXd& J,
                                 const Eigen::MatrixXd& posedirs /* 3V x 486 or empty */,
                                 const RowMatrixXd& weights /* V x 55 */,
                                 const Eigen::VectorXd& full_pose, const Eigen::Vector3d& trans) {
  const int V = static_cast<int>(v_shaped.rows());
  RowMatrixXd v_posed = v_shaped;
  if (posedirs.cols() > 0) {
    Eigen::VectorXd feature(486);
    for (int j = 1; j < kJ; ++j) {
      const Eigen::Matrix3d D =
          reference_rotation(full_pose.segment<3>(3 * j)) - Eigen::Matrix3d::Identity();
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) feature(9 * (j - 1) + 3 * r + c) = D(r, c);
    }
    for (int v = 0; v < V; ++v)
      for (int c = 0; c < 3; ++c) v_posed(v, c) += posedirs.row(3 * v + c).dot(feature);
  }
  const auto G = reference_fk(J, full_pose);
  std::array<Eigen::Matrix4d, kJ> A;
  for (int j = 0; j < kJ; ++j) {
    Eigen::Matrix4d rest_inv = Eigen::Matrix4d::Identity();
    rest_inv.topRightCorner<3, 1>() = -J.row(j).transpose();
    A[j] = G[j] * rest_inv;
  }
  RowMatrixXd out(V, 3);
  for (int v = 0; v < V; ++v) {
    Eigen::Matrix4d T = Eigen::Matrix4d::Zero();
    for (int j = 0; j < kJ; ++j) T += weights(v, j) * A[j];
    const Eigen::Vector4d p(v_posed(v, 0), v_posed(v, 1), v_posed(v, 2), 1.0);
    const Eigen::Vector4d q = T * p;
    for (int c = 0; c < 3; ++c) out(v, c) = q(c) + trans(c);
  }
  return out;
}

inline Eigen::VectorXd random_vector(std::mt19937* rng, int n, double scale) {
  std::normal_distribution<double> N(0.0, scale);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v(i) = N(*rng);
  return v;
}

inline double as_float(double x) { return static_cast<double>(static_cast<float>(x)); }

// The arrays of a small procedural SMPL-X-shaped model (values already rounded to float32,
// as they will be stored). V = 4 vertices around each stand-in joint; the regressor averages
// each joint's 4, so J_regressor * v_template gives back those joints.
struct SyntheticModel {
  int V = 0;
  RowMatrixXd v_template;  // V x 3
  Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor> f;
  RowMatrixXd shapedirs;                     // 3V x K (rows = vertex, xyz)
  RowMatrixXd posedirs;                      // 3V x 486
  RowMatrixXd j_regressor;                   // 55 x V
  RowMatrixXd weights;                       // V x 55
  Eigen::VectorXd hands_meanl, hands_meanr;  // 45
};

inline SyntheticModel make_synthetic(const RowMatrixXd& joints, int K, unsigned seed) {
  std::mt19937 rng(seed);
  SyntheticModel m;
  m.V = 4 * kJ;
  m.v_template.resize(m.V, 3);
  m.f.resize(2 * kJ, 3);
  m.j_regressor = RowMatrixXd::Zero(kJ, m.V);
  m.weights = RowMatrixXd::Zero(m.V, kJ);
  const double d = 0.01;
  const double offsets[4][3] = {{d, 0, 0}, {0, 0, d}, {-d, 0, 0}, {0, 0, -d}};
  for (int j = 0; j < kJ; ++j) {
    for (int k = 0; k < 4; ++k) {
      const int v = 4 * j + k;
      for (int c = 0; c < 3; ++c) m.v_template(v, c) = as_float(joints(j, c) + offsets[k][c]);
      m.j_regressor(j, v) = 0.25;
      const int p = motion::kParents[j];
      if (p < 0) {
        m.weights(v, j) = 1.0;
      } else {
        m.weights(v, j) = 0.75;
        m.weights(v, p) = 0.25;
      }
    }
    m.f.row(2 * j) << 4 * j, 4 * j + 1, 4 * j + 2;
    m.f.row(2 * j + 1) << 4 * j, 4 * j + 2, 4 * j + 3;
  }
  const Eigen::VectorXd s = random_vector(&rng, 3 * m.V * K, 0.01).unaryExpr(&as_float);
  m.shapedirs = Eigen::Map<const RowMatrixXd>(s.data(), 3 * m.V, K);
  const Eigen::VectorXd p = random_vector(&rng, 3 * m.V * 486, 0.002).unaryExpr(&as_float);
  m.posedirs = Eigen::Map<const RowMatrixXd>(p.data(), 3 * m.V, 486);
  m.hands_meanl = random_vector(&rng, 45, 0.2).unaryExpr(&as_float);
  m.hands_meanr = random_vector(&rng, 45, 0.2).unaryExpr(&as_float);
  return m;
}

inline std::vector<double> flat(const RowMatrixXd& m) {
  return std::vector<double>(m.data(), m.data() + m.size());
}

// The members of SMPLX_*_2020.npz with their dtypes: floats as <f4, f as <i4, kintree_table
// as <i8 with the root 4294967295, plus landmark members the loader must ignore.
inline io::NpzMembers to_members(const SyntheticModel& m) {
  using io::DType;
  const int64_t V = m.V;
  const int64_t K = m.shapedirs.cols();
  io::NpzMembers out;
  out["v_template"] = io::make_array(m.v_template, DType::kF4);
  std::vector<double> f(m.f.data(), m.f.data() + m.f.size());
  out["f"] = io::make_array(f, {m.f.rows(), 3}, DType::kI4);
  out["shapedirs"] = io::make_array(flat(m.shapedirs), {V, 3, K}, DType::kF4);
  out["posedirs"] = io::make_array(flat(m.posedirs), {V, 3, 486}, DType::kF4);
  out["J_regressor"] = io::make_array(m.j_regressor, DType::kF4);
  out["weights"] = io::make_array(m.weights, DType::kF4);
  std::vector<double> kintree(2 * kJ);
  for (int j = 0; j < kJ; ++j) {
    kintree[j] = j == 0 ? 4294967295.0 : motion::kParents[j];
    kintree[kJ + j] = j;
  }
  out["kintree_table"] = io::make_array(kintree, {2, kJ}, DType::kI8);
  out["hands_meanl"] = io::make_array(
      std::vector<double>(m.hands_meanl.data(), m.hands_meanl.data() + 45), {45}, DType::kF4);
  out["hands_meanr"] = io::make_array(
      std::vector<double>(m.hands_meanr.data(), m.hands_meanr.data() + 45), {45}, DType::kF4);
  const RowMatrixXd I = RowMatrixXd::Identity(45, 45);
  out["hands_componentsl"] = io::make_array(I, DType::kF4);
  out["hands_componentsr"] = io::make_array(I, DType::kF4);
  out["hands_coeffsl"] = io::make_array(RowMatrixXd::Zero(4, 45), DType::kF4);
  out["hands_coeffsr"] = io::make_array(RowMatrixXd::Zero(4, 45), DType::kF4);
  out["lmk_faces_idx"] = io::make_array(std::vector<double>(51, 0.0), {51}, DType::kI4);
  out["lmk_bary_coords"] = io::make_array(RowMatrixXd::Constant(51, 3, 1.0 / 3.0), DType::kF4);
  return out;
}

}  // namespace sh::body::test
