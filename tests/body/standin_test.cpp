// The built-in stand-in: its committed skeleton against the CC0 rig it was derived from, body
// proportions and directions, and the procedural mesh, regressor and shape directions.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "body_testing.h"
#include "sh/body/forward.h"
#include "sh/body/model.h"
#include "sh/testing/testing.h"

namespace sh::body {
namespace {

using test::kJ;
using test::RowMatrixXd;

double max_abs(const Eigen::Ref<const Eigen::MatrixXd>& a) { return a.cwiseAbs().maxCoeff(); }
Eigen::Vector3d J(int j) { return standin_body().rest_joints.row(j).transpose(); }
int idx(const char* name) { return motion::joint_index(name); }

// Re-derives the 55 joints from the rig files in C++ (a second implementation of
// scripts/derive_standin.py, with Eigen's shortest-arc quaternion).
RowMatrixXd derive_from_rig(const std::filesystem::path& game_engine,
                            const std::filesystem::path& default_rig) {
  nlohmann::json ge, def;
  std::ifstream(game_engine) >> ge;
  std::ifstream(default_rig) >> def;
  auto point = [](const nlohmann::json& rig, const std::string& bone, const char* end) {
    const auto& p = rig.at(bone).at(end).at("default_position");
    return Eigen::Vector3d(p[0].get<double>(), p[2].get<double>(), -p[1].get<double>());
  };
  const std::map<std::string, std::string> body = {{"pelvis", "pelvis"},
                                                   {"left_hip", "thigh_l"},
                                                   {"right_hip", "thigh_r"},
                                                   {"spine1", "spine_01"},
                                                   {"left_knee", "calf_l"},
                                                   {"right_knee", "calf_r"},
                                                   {"spine2", "spine_03"},
                                                   {"left_ankle", "foot_l"},
                                                   {"right_ankle", "foot_r"},
                                                   {"left_foot", "ball_l"},
                                                   {"right_foot", "ball_r"},
                                                   {"neck", "neck_01"},
                                                   {"left_collar", "clavicle_l"},
                                                   {"right_collar", "clavicle_r"},
                                                   {"head", "head"},
                                                   {"left_shoulder", "upperarm_l"},
                                                   {"right_shoulder", "upperarm_r"},
                                                   {"left_elbow", "lowerarm_l"},
                                                   {"right_elbow", "lowerarm_r"},
                                                   {"left_wrist", "hand_l"},
                                                   {"right_wrist", "hand_r"}};
  RowMatrixXd out(kJ, 3);
  for (const auto& [name, bone] : body) out.row(idx(name.c_str())) = point(ge, bone, "head");
  out.row(idx("spine3")) = point(ge, "spine_03", "tail");
  out.row(idx("jaw")) = point(def, "jaw", "head");
  out.row(idx("left_eye_smplhf")) = point(def, "eye.L", "head");
  out.row(idx("right_eye_smplhf")) = point(def, "eye.R", "head");
  const char* fingers[] = {"index", "middle", "pinky", "ring", "thumb"};
  for (const char* side : {"left", "right"}) {
    for (const char* f : fingers) {
      for (int k = 1; k <= 3; ++k) {
        const std::string joint = std::string(side) + "_" + f + std::to_string(k);
        const std::string bone = std::string(f) + "_0" + std::to_string(k) + "_" + side[0];
        out.row(idx(joint.c_str())) = point(ge, bone, "head");
      }
    }
  }
  // A-pose -> T-pose: turn the arm about the shoulder, then the forearm about the elbow.
  for (const std::string side : {"left", "right"}) {
    const Eigen::Vector3d target(side == "left" ? 1.0 : -1.0, 0.0, 0.0);
    const int s = idx((side + "_shoulder").c_str()), e = idx((side + "_elbow").c_str()),
              w = idx((side + "_wrist").c_str());
    std::vector<int> arm = {e, w}, forearm = {w};
    for (int j = 0; j < kJ; ++j) {
      int a = j;  // is j below the wrist?
      while (a >= 0 && a != w) a = motion::kParents[a];
      if (a == w && j != w) {
        arm.push_back(j);
        forearm.push_back(j);
      }
    }
    const Eigen::Vector3d S = out.row(s).transpose();
    const Eigen::Matrix3d R1 =
        Eigen::Quaterniond::FromTwoVectors(out.row(e).transpose() - S, target).toRotationMatrix();
    for (int j : arm) out.row(j) = (S + R1 * (out.row(j).transpose() - S)).transpose();
    const Eigen::Vector3d E = out.row(e).transpose();
    const Eigen::Matrix3d R2 =
        Eigen::Quaterniond::FromTwoVectors(out.row(w).transpose() - E, target).toRotationMatrix();
    for (int j : forearm) out.row(j) = (E + R2 * (out.row(j).transpose() - E)).transpose();
  }
  return out;
}

TEST(BodyStandin, CommittedTableMatchesTheCc0Rig) {
  SH_REQUIRE_SHARED(ge, "skeleton-cc0/rigs/standard/rig.game_engine.json");
  SH_REQUIRE_SHARED(def, "skeleton-cc0/rigs/standard/rig.default.json");
  const RowMatrixXd derived = derive_from_rig(ge, def);
  // The model is the rig moved straight down (so BEAT2 clips stand on the floor): the same
  // vertical shift for every joint, nothing else.
  const double shift = standin_body().rest_joints(0, 1) - derived(0, 1);
  EXPECT_NEAR(shift, -0.463, 0.001);  // soles from the rig's -0.837 m to -1.30 m
  for (int j = 0; j < kJ; ++j) {
    const Eigen::RowVector3d expected = derived.row(j) + Eigen::RowVector3d(0, shift, 0);
    EXPECT_LT((expected - standin_body().rest_joints.row(j)).norm(), 1e-5)
        << motion::kJointNames[j];
  }
}

// The committed table is exactly what the derivation script prints (nobody edited it by hand).
TEST(BodyStandin, ScriptReproducesTheCommittedTable) {
  SH_REQUIRE_SHARED(ge, "skeleton-cc0/rigs/standard/rig.game_engine.json");
  if (std::system("/usr/bin/python3 -c 'import json' >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "needs /usr/bin/python3";
  }
  const std::filesystem::path root =
      std::filesystem::path(__FILE__).parent_path().parent_path().parent_path();
  const auto committed = root / "lib/body/src/standin_skeleton.cpp";
  const auto script = root / "scripts/derive_standin.py";
  if (!std::filesystem::exists(committed) || !std::filesystem::exists(script)) {
    GTEST_SKIP() << "source tree not found beside " << __FILE__;
  }
  const auto out = sh::testing::temp_dir("body_standin") / "table.cpp";
  const std::string cmd = "/usr/bin/python3 " + script.string() + " " + ge.parent_path().string() +
                          " > " + out.string();
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  auto slurp = [](const std::filesystem::path& p) {
    std::ifstream in(p);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  };
  EXPECT_EQ(slurp(out), slurp(committed));
}

TEST(BodyStandin, OffsetsAgreeWithTheReferenceTable) {
  // Parent-relative offsets of body-data-mocap.md 1.8 (rounded to mm there).
  const std::map<std::string, Eigen::Vector3d> table = {{"left_hip", {0.101, -0.008, -0.008}},
                                                        {"spine1", {0, 0.080, -0.039}},
                                                        {"left_knee", {0.041, -0.391, 0.032}},
                                                        {"spine2", {0, 0.141, 0.017}},
                                                        {"left_ankle", {0.038, -0.406, -0.015}},
                                                        {"spine3", {0, 0.144, -0.010}},
                                                        {"left_foot", {0.005, -0.060, 0.117}},
                                                        {"neck", {0, 0.175, 0.024}},
                                                        {"left_collar", {0.023, 0.104, 0.040}},
                                                        {"head", {0, 0.101, 0.039}},
                                                        {"left_shoulder", {0.147, -0.023, -0.002}},
                                                        {"left_elbow", {0.242, 0, 0}},
                                                        {"left_wrist", {0.239, 0, 0}},
                                                        {"jaw", {0, 0.006, 0.012}},
                                                        {"left_eye_smplhf", {0.029, 0.039, 0.074}},
                                                        {"left_index1", {0.100, -0.009, 0.036}},
                                                        {"left_middle3", {0.024, -0.013, 0}},
                                                        {"left_pinky1", {0.090, -0.009, -0.029}},
                                                        {"left_ring2", {0.027, -0.010, -0.006}},
                                                        {"left_thumb1", {0.034, -0.005, 0.028}},
                                                        {"left_thumb3", {0.022, -0.019, 0.021}}};
  for (const auto& [name, want] : table) {
    const int j = idx(name.c_str());
    const Eigen::Vector3d got = J(j) - J(motion::kParents[j]);
    EXPECT_LT((got - want).cwiseAbs().maxCoeff(), 0.0006) << name << ": " << got.transpose();
  }
  // The pelvis sits where the rig has it, in x and z; vertically the model is placed so its
  // soles are 1.30 m below the origin (BEAT2's standing root height).
  EXPECT_NEAR(J(0).x(), 0.0, 0.0006);
  EXPECT_NEAR(J(0).z(), 0.013, 0.0006);
  EXPECT_NEAR(standin_body().v_template.col(1).minCoeff(), -1.30, 1e-12);
}

TEST(BodyStandin, BodyPartsPointTheSmplxWay) {
  const BodyModel& m = standin_body();
  EXPECT_EQ(m.parents, motion::kParents);
  // Left at +x, mirrored on the right.
  for (const char* name :
       {"left_hip", "left_knee", "left_ankle", "left_foot", "left_collar", "left_shoulder",
        "left_elbow", "left_wrist", "left_index1", "left_thumb3", "left_eye_smplhf"}) {
    const int l = idx(name);
    const int r = idx(("right" + std::string(name).substr(4)).c_str());
    EXPECT_GT(J(l).x(), 0.0) << name;
    EXPECT_LT((J(r) - Eigen::Vector3d(-J(l).x(), J(l).y(), J(l).z())).norm(), 1e-9) << name;
  }
  // Facing +z: toes ahead of the ankles, eyes and jaw ahead of the head joint.
  for (const char* side : {"left", "right"}) {
    const std::string s(side);
    EXPECT_GT(J(idx((s + "_foot").c_str())).z() - J(idx((s + "_ankle").c_str())).z(), 0.08);
  }
  EXPECT_GT(J(idx("left_eye_smplhf")).z() - J(idx("head")).z(), 0.05);
  // Y up: head above the neck above the pelvis above the knees above the ankles.
  EXPECT_GT(J(idx("head")).y(), J(idx("neck")).y());
  EXPECT_GT(J(idx("neck")).y(), J(idx("spine3")).y());
  EXPECT_GT(J(0).y(), J(idx("left_knee")).y());
  EXPECT_GT(J(idx("left_knee")).y(), J(idx("left_ankle")).y());
  // T-pose: shoulder, elbow and wrist on one horizontal line along +-x.
  for (const char* side : {"left", "right"}) {
    const std::string s(side);
    const double sign = s == "left" ? 1.0 : -1.0;
    const Eigen::Vector3d sh = J(idx((s + "_shoulder").c_str()));
    const Eigen::Vector3d el = J(idx((s + "_elbow").c_str()));
    const Eigen::Vector3d wr = J(idx((s + "_wrist").c_str()));
    EXPECT_NEAR(el.y(), sh.y(), 1e-6);
    EXPECT_NEAR(wr.y(), sh.y(), 1e-6);
    EXPECT_NEAR(el.z(), sh.z(), 1e-6);
    EXPECT_NEAR(wr.z(), sh.z(), 1e-6);
    EXPECT_GT(sign * (el.x() - sh.x()), 0.2);
    EXPECT_GT(sign * (wr.x() - el.x()), 0.2);
    // Fingers beyond the wrist, hanging no more than a few cm (a relaxed hand).
    for (const char* f : {"_index3", "_middle3", "_ring3", "_pinky3"}) {
      const Eigen::Vector3d tip = J(idx((s + f).c_str()));
      EXPECT_GT(sign * (tip.x() - wr.x()), 0.1) << s << f;
      EXPECT_LT(std::abs(tip.y() - wr.y()), 0.05) << s << f;
    }
  }
  // Height: from the soles to the top of the head (about 0.15 m above the head joint).
  const double floor = m.v_template.col(1).minCoeff();
  const double top = m.v_template.col(1).maxCoeff();
  const double height = top - floor;
  EXPECT_GT(height, 1.60);
  EXPECT_LT(height, 1.75);
  EXPECT_NEAR(top - J(idx("head")).y(), 0.15, 0.02);
  EXPECT_LT(std::abs(floor - (J(idx("left_foot")).y() - 0.03)), 0.01);  // feet on the floor
  std::cout << "[ measure  ] stand-in: " << m.num_vertices() << " vertices, " << m.faces.rows()
            << " faces, height " << height << " m (floor y = " << floor << ", top y = " << top
            << "), pelvis at " << J(0).transpose() << "\n";
}

TEST(BodyStandin, MeshIsWellFormed) {
  const BodyModel& m = standin_body();
  const int V = m.num_vertices();
  EXPECT_GT(V, 1000);
  EXPECT_LT(V, 8000);
  EXPECT_GE(m.faces.minCoeff(), 0);
  EXPECT_LT(m.faces.maxCoeff(), V);
  // Every vertex used by some face, weights a partition of unity, no NaN anywhere.
  std::vector<int> used(V, 0);
  for (int f = 0; f < m.faces.rows(); ++f)
    for (int c = 0; c < 3; ++c) used[m.faces(f, c)] = 1;
  EXPECT_EQ(std::count(used.begin(), used.end(), 0), 0);
  const RowMatrixXd w(m.weights);
  EXPECT_LT((w.rowwise().sum().array() - 1.0).abs().maxCoeff(), 1e-12);
  EXPECT_GE(w.minCoeff(), 0.0);
  EXPECT_TRUE(m.v_template.allFinite());
  // Every joint drives some vertices (otherwise posing it would show nothing).
  for (int j = 0; j < kJ; ++j) EXPECT_GT(w.col(j).maxCoeff(), 0.4) << motion::kJointNames[j];
  EXPECT_EQ(m.posedirs.rows(), 3 * V);
  EXPECT_EQ(m.posedirs.cols(), 0);
  EXPECT_EQ(m.num_expressions(), 0);
  EXPECT_EQ(m.num_betas(), 2);

  // Total signed volume > 0: faces wound outward (each closed part adds its own volume).
  double volume = 0;
  for (int f = 0; f < m.faces.rows(); ++f) {
    const Eigen::Vector3d a = m.v_template.row(m.faces(f, 0)).transpose();
    const Eigen::Vector3d b = m.v_template.row(m.faces(f, 1)).transpose();
    const Eigen::Vector3d c = m.v_template.row(m.faces(f, 2)).transpose();
    volume += a.dot(b.cross(c)) / 6.0;
  }
  EXPECT_GT(volume, 0.03);  // a body is ~0.06 m^3; overlapping parts count more than once
}

TEST(BodyStandin, RegressorReproducesRestJoints) {
  const BodyModel& m = standin_body();
  EXPECT_LT(max_abs(RowMatrixXd(m.j_regressor * m.v_template) - m.rest_joints), 1e-12);
  // Each joint averages one ring: rows are convex combinations.
  const RowMatrixXd R(m.j_regressor);
  EXPECT_LT((R.rowwise().sum().array() - 1.0).abs().maxCoeff(), 1e-12);
  EXPECT_GE(R.minCoeff(), 0.0);
}

TEST(BodyStandin, BetaZeroIsHeightBetaOneIsGirth) {
  const BodyModel& m = standin_body();
  const double h0 = m.v_template.col(1).maxCoeff() - m.v_template.col(1).minCoeff();
  for (double b0 : {-2.0, 1.0, 3.0}) {
    const RowMatrixXd v = shaped_vertices(m, Eigen::Vector2d(b0, 0.0), Eigen::VectorXd());
    const double h = v.col(1).maxCoeff() - v.col(1).minCoeff();
    EXPECT_NEAR(h - h0, 0.1 * b0, 1e-9);
    EXPECT_NEAR(v.col(1).minCoeff(), m.v_template.col(1).minCoeff(), 1e-9);  // feet stay down
    // Joints scale with the body, and the skeleton path agrees with regressing the mesh.
    const RowMatrixXd Jb = shaped_joints(m, Eigen::Vector2d(b0, 0.0));
    EXPECT_LT(max_abs(Jb - RowMatrixXd(m.j_regressor * v)), 1e-12);
    const double s = 1.0 + 0.1 * b0 / h0;
    EXPECT_NEAR((Jb.row(18) - Jb.row(16)).norm(), s * (J(18) - J(16)).norm(), 1e-12);
  }
  // Girth: joints unchanged, vertices pushed out from the bones.
  const RowMatrixXd v = shaped_vertices(m, Eigen::Vector2d(0.0, 2.0), Eigen::VectorXd());
  EXPECT_LT(max_abs(shaped_joints(m, Eigen::Vector2d(0.0, 2.0)) - m.rest_joints), 1e-12);
  EXPECT_GT(max_abs(v - m.v_template), 0.02);
  const double width0 = m.v_template.col(2).maxCoeff() - m.v_template.col(2).minCoeff();
  const double width = v.col(2).maxCoeff() - v.col(2).minCoeff();
  EXPECT_GT(width, width0 + 0.01);
  // Extra betas (e.g. BEAT2's 300) are ignored, not an error.
  Eigen::VectorXd many = Eigen::VectorXd::Zero(300);
  many(0) = 1.0;
  EXPECT_EQ(max_abs(shaped_joints(m, many) - shaped_joints(m, Eigen::Vector2d(1.0, 0.0))), 0.0);
}

TEST(BodyStandin, PosedMeshFollowsTheSkeleton) {
  // Raise the left arm 90 degrees (a rotation about +z at the shoulder turns +x into +y):
  // the hand's vertices must end up above the shoulder, the right hand must stay put.
  const BodyModel& m = standin_body();
  Eigen::VectorXd pose = Eigen::VectorXd::Zero(165);
  pose.segment<3>(3 * idx("left_shoulder")) = Eigen::Vector3d(0, 0, 1.5707963267948966);
  BodyState st;
  skin(m, Eigen::VectorXd(), Eigen::VectorXd(), pose, Eigen::Vector3d::Zero(), &st);
  const Eigen::Vector3d wrist = st.joints.row(idx("left_wrist")).transpose();
  EXPECT_NEAR(wrist.x(), J(idx("left_shoulder")).x(), 1e-9);
  EXPECT_GT(wrist.y(), J(idx("left_shoulder")).y() + 0.45);
  const RowMatrixXd w(m.weights);
  for (int v = 0; v < m.num_vertices(); ++v) {
    if (w(v, idx("left_wrist")) > 0.99) {
      EXPECT_GT(st.vertices(v, 1), J(idx("left_shoulder")).y() + 0.35);
    }
    if (w(v, idx("right_wrist")) > 0.99) {
      EXPECT_LT((st.vertices.row(v) - m.v_template.row(v)).norm(), 1e-12);
    }
  }
}

}  // namespace
}  // namespace sh::body
