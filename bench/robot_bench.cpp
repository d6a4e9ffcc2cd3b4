// Cost of the robot kinematics the retargeter runs every IK iteration: FK of the built-in G1,
// all 32 body Jacobians in one pass, and the 14 per-body Jacobians GMR's task set needs.
// For scale: MuJoCo 2.2.2 on this VM, mj_kinematics + mj_comPos + 14 mj_jacBody = 4.4-4.8 us
// (robot-side.md 2.3).
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "sh/robot/g1.h"
#include "sh/robot/kinematics.h"

namespace {

using sh::robot::Quat;
using sh::robot::RobotData;
using sh::robot::RobotModel;

struct Config {
  Eigen::Vector3d pos;
  Quat quat;
  Eigen::VectorXd q;
};

// 64 random configurations within the limits, cycled through so no call sees the same input.
std::vector<Config> configs(const RobotModel& m) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<Config> out(64);
  for (Config& c : out) {
    c.pos = Eigen::Vector3d(u(rng), u(rng), 0.8);
    c.quat = Quat(n(rng), n(rng), n(rng), n(rng)).normalized();
    c.q.resize(m.nq());
    for (int j = 0; j < m.nq(); ++j) {
      c.q[j] = m.joints[j].lower + u(rng) * (m.joints[j].upper - m.joints[j].lower);
    }
  }
  return out;
}

void BM_ForwardKinematics(benchmark::State& state) {
  const RobotModel& m = sh::robot::g1_model();
  const std::vector<Config> cs = configs(m);
  RobotData d = sh::robot::make_data(m);
  size_t i = 0;
  for (auto _ : state) {
    const Config& c = cs[i++ & 63];
    sh::robot::forward_kinematics(m, c.pos, c.quat, c.q, &d);
    benchmark::DoNotOptimize(d.xpos.data());
  }
  state.counters["calls/s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ForwardKinematics);

// FK + all body Jacobians (body_jacobians, one pass over the tree).
void BM_FkAndAllBodyJacobians(benchmark::State& state) {
  const RobotModel& m = sh::robot::g1_model();
  const std::vector<Config> cs = configs(m);
  RobotData d = sh::robot::make_data(m);
  size_t i = 0;
  for (auto _ : state) {
    const Config& c = cs[i++ & 63];
    sh::robot::forward_kinematics(m, c.pos, c.quat, c.q, &d);
    sh::robot::body_jacobians(m, &d);
    benchmark::DoNotOptimize(d.body_jac.data());
  }
  state.counters["calls/s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_FkAndAllBodyJacobians);

// body_jacobians alone (after one FK).
void BM_AllBodyJacobians(benchmark::State& state) {
  const RobotModel& m = sh::robot::g1_model();
  const std::vector<Config> cs = configs(m);
  RobotData d = sh::robot::make_data(m);
  sh::robot::forward_kinematics(m, cs[0].pos, cs[0].quat, cs[0].q, &d);
  for (auto _ : state) {
    sh::robot::body_jacobians(m, &d);
    benchmark::DoNotOptimize(d.body_jac.data());
  }
  state.counters["calls/s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_AllBodyJacobians);

// FK + 14 body_jacobian calls (GMR's SMPL-X -> G1 table matches 14 bodies), the same work as
// the MuJoCo figure above.
void BM_FkAnd14BodyJacobians(benchmark::State& state) {
  const RobotModel& m = sh::robot::g1_model();
  const std::vector<Config> cs = configs(m);
  RobotData d = sh::robot::make_data(m);
  const char* names[14] = {"pelvis", "left_hip_roll_link", "left_knee_link", "left_toe_link",
                           "right_hip_roll_link", "right_knee_link", "right_toe_link",
                           "torso_link", "left_shoulder_yaw_link", "left_elbow_link",
                           "left_wrist_yaw_link", "right_shoulder_yaw_link", "right_elbow_link",
                           "right_wrist_yaw_link"};
  std::vector<int> bodies;
  for (const char* n : names) bodies.push_back(m.body_index(n));
  std::vector<Eigen::MatrixXd> J(14, Eigen::MatrixXd(6, m.nv()));
  size_t i = 0;
  for (auto _ : state) {
    const Config& c = cs[i++ & 63];
    sh::robot::forward_kinematics(m, c.pos, c.quat, c.q, &d);
    for (int k = 0; k < 14; ++k) sh::robot::body_jacobian(m, d, bodies[k], J[k]);
    benchmark::DoNotOptimize(J.data());
  }
  state.counters["calls/s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_FkAnd14BodyJacobians);

}  // namespace


