// The ONNX policy runner: the observation layout (SONIC's terms, IsaacLab order), and networks
// made by make_tiny_policy.py (Debian's python3-torch / python3-onnx; skipped when absent) run
// through OpenCV's dnn module, compared with the same network evaluated here.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <sstream>

#include <unistd.h>

#include "sh/control/g1_gains.h"
#include "sh/control/loop.h"
#include "sh/control/policy.h"
#include "sh/core/error.h"
#include "sh/core/files.h"
#include "sh/io/npy.h"
#include "sh/robot/g1.h"
#include "sh/sim/simulator.h"
#include "sh/testing/testing.h"
#include "test_refs.h"

namespace sh::control {
namespace {

using robot::kG1IsaacLabToHardware;

QueueOutput window_of(const Eigen::VectorXd& base) {
  QueueOutput refs;
  for (int k = 0; k < kPolicyFrames; ++k) {
    RefFrame f;
    f.q = base + Eigen::VectorXd::Constant(29, 0.01 * k);
    f.dq = Eigen::VectorXd::LinSpaced(29, 0, 2.8) * (k + 1);
    refs.window.push_back(f);
  }
  return refs;
}

sim::LowState some_state(const JointGains& g) {
  sim::LowState s;
  s.q = g.default_q + Eigen::VectorXd::LinSpaced(29, -0.1, 0.1);
  s.dq = Eigen::VectorXd::LinSpaced(29, 1, 29);
  s.imu_gyro = Eigen::Vector3d(0.1, 0.2, 0.3);
  return s;
}

TEST(PolicyObservation, LayoutFollowsSonicTermsInIsaacLabOrder) {
  const robot::RobotModel& model = robot::g1_model();
  const JointGains g = g1_gains(model);
  PolicyObservation builder(model, g);
  const QueueOutput refs = window_of(g.default_q);
  const sim::LowState s = some_state(g);
  const Eigen::VectorXd last_a = Eigen::VectorXd::LinSpaced(29, -1, 1);
  const Eigen::VectorXf obs = builder.build(s, refs, last_a);
  ASSERT_EQ(obs.size(), kPolicyObsSize);
  EXPECT_EQ(obs[0], 1.0f);
  EXPECT_EQ(obs.segment<3>(1).norm(), 0.0f);
  for (int i = 0; i < 29; ++i) {
    const int h = kG1IsaacLabToHardware[i];
    EXPECT_FLOAT_EQ(obs[4 + 29 * 3 + i], static_cast<float>(refs.window[3].q[h])) << i;   // future jp
    EXPECT_FLOAT_EQ(obs[294 + 29 * 2 + i], static_cast<float>(refs.window[2].dq[h])) << i;  // future jv
    EXPECT_FLOAT_EQ(obs[674 + 29 * 9 + i], static_cast<float>(s.q[h] - g.default_q[h])) << i;  // newest jp
    EXPECT_FLOAT_EQ(obs[964 + 29 * 9 + i], static_cast<float>(s.dq[h])) << i;
    EXPECT_FLOAT_EQ(obs[1254 + 29 * 9 + i], static_cast<float>(last_a[i])) << i;  // actions stay IsaacLab
  }
  // Upright robot, upright reference: anchor features (1 0 0 1 0 0), gravity (0 0 -1).
  for (int k = 0; k < 10; ++k) {
    const float expect[6] = {1, 0, 0, 1, 0, 0};
    for (int c = 0; c < 6; ++c) EXPECT_NEAR(obs[584 + 6 * k + c], expect[c], 1e-6);
  }
  EXPECT_NEAR(obs[1544 + 27 + 2], -1.0f, 1e-6);
  EXPECT_NEAR(obs[644 + 27 + 1], 0.2f, 1e-6);
  // History: before the first tick every slot holds the first value; then oldest first.
  EXPECT_FLOAT_EQ(obs[674 + 3], obs[674 + 29 * 9 + 3]);
  sim::LowState s2 = s;
  s2.q[0] += 0.5;  // hardware 0 = IsaacLab 0 (left hip pitch)
  const Eigen::VectorXf obs2 = builder.build(s2, refs, last_a);
  EXPECT_NEAR(obs2[674 + 29 * 9] - obs2[674 + 29 * 8], 0.5f, 1e-6);
  // A robot yawed by 90 degrees: heading aligned at the first tick, so the anchor stays identity.
  PolicyObservation yawed(model, g);
  sim::LowState s3 = s;
  s3.imu_quat = Eigen::Vector4d(std::cos(M_PI / 4), 0, 0, std::sin(M_PI / 4));
  const Eigen::VectorXf obs3 = yawed.build(s3, refs, last_a);
  EXPECT_NEAR(obs3[584], 1.0f, 1e-6);
  EXPECT_NEAR(obs3[586], 0.0f, 1e-6);
  EXPECT_THROW(builder.build(s, QueueOutput{}, last_a), std::invalid_argument);
}

// Runs make_tiny_policy.py into a temp folder; empty path when python's torch / onnx are absent.
// Made once and kept in the build tree (importing torch takes seconds and ctest runs every test
// in its own process): SH_ONNX_CACHE_DIR/nets-<hash of script and arguments>, created under a
// temporary name and renamed, so parallel tests never see half-written files.
std::filesystem::path make_nets(const JointGains& g) {
  namespace fs = std::filesystem;
  const robot::RobotModel& model = robot::g1_model();
  const Eigen::VectorXd d = robot::to_isaaclab(model, g.default_q), s = robot::to_isaaclab(model, g.action_scale);
  std::ostringstream ds, ss;
  ds.precision(17);
  ss.precision(17);
  for (int i = 0; i < 29; ++i) {
    ds << (i ? "," : "") << d[i];
    ss << (i ? "," : "") << s[i];
  }
  const std::string script = sh::read_file(SH_TINY_POLICY_SCRIPT);
  const std::size_t key = std::hash<std::string>{}(script + ds.str() + ss.str());
  const fs::path dir = fs::path(SH_ONNX_CACHE_DIR) / ("nets-" + std::to_string(key));
  if (fs::is_regular_file(dir / "track.onnx")) return dir;
  fs::create_directories(SH_ONNX_CACHE_DIR);
  const fs::path tmp = fs::path(SH_ONNX_CACHE_DIR) / (".tmp-" + std::to_string(key) + "-" + std::to_string(::getpid()));
  fs::remove_all(tmp);
  const std::string cmd = std::string("'") + SH_TEST_PYTHON3 + "' '" + SH_TINY_POLICY_SCRIPT + "' '" + tmp.string() +
                          "' " + ds.str() + " " + ss.str() + " > '" + tmp.string() + ".log' 2>&1";
  const int rc = std::system(cmd.c_str());
  fs::remove(tmp.string() + ".log");
  if (rc != 0) {
    fs::remove_all(tmp);
    return {};
  }
  std::error_code ec;
  fs::rename(tmp, dir, ec);  // fails harmlessly if another test got there first
  fs::remove_all(tmp);
  return fs::is_regular_file(dir / "track.onnx") ? dir : fs::path();
}

#define SH_REQUIRE_NETS(dir, gains)                                                         \
  const std::filesystem::path dir = make_nets(gains);                                       \
  if (dir.empty()) GTEST_SKIP() << "python3 with torch and onnx not available (" SH_TEST_PYTHON3 ")";

Eigen::MatrixXf load(const std::filesystem::path& p) {
  const motion::RowMatrixXd m = io::read_npy(p).to_matrix();
  return m.cast<float>();
}

TEST(OnnxPolicy, OpenCvRunsTheExportedMlpExactly) {
  const robot::RobotModel& model = robot::g1_model();
  const JointGains g = g1_gains(model);
  SH_REQUIRE_NETS(dir, g);
  OnnxPolicy policy(dir / "mlp.onnx", model, g);
  const Eigen::MatrixXf w1 = load(dir / "mlp_w1.npy"), w2 = load(dir / "mlp_w2.npy");
  const Eigen::VectorXf b1 = load(dir / "mlp_b1.npy").transpose(), b2 = load(dir / "mlp_b2.npy").transpose();
  ASSERT_EQ(w1.rows(), 32);
  ASSERT_EQ(w1.cols(), kPolicyObsSize);
  const Eigen::VectorXd a = policy.act(some_state(g), window_of(g.default_q));
  const Eigen::VectorXf obs = policy.last_observation();
  const Eigen::VectorXf expect = w2 * (w1 * obs + b1).array().tanh().matrix() + b2;
  const Eigen::VectorXd expect_hw = robot::from_isaaclab(model, expect.cast<double>());
  EXPECT_LT((a - expect_hw).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_GT(a.cwiseAbs().maxCoeff(), 1e-3);  // not trivially zero
}

TEST(OnnxPolicy, ActionsComeBackInHardwareOrder) {
  const robot::RobotModel& model = robot::g1_model();
  const JointGains g = g1_gains(model);
  SH_REQUIRE_NETS(dir, g);
  OnnxPolicy policy(dir / "select.onnx", model, g);
  const QueueOutput refs = window_of(Eigen::VectorXd::LinSpaced(29, 0, 2.8));
  const Eigen::VectorXd a = policy.act(some_state(g), refs);  // = first frame's angles, per joint
  EXPECT_LT((a - refs.window[0].q).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(OnnxPolicy, RunsInTheClosedLoop) {
  sim::Simulator sim;
  const JointGains g = g1_gains(sim.robot());
  SH_REQUIRE_NETS(dir, g);
  OnnxPolicy policy(dir / "track.onnx", sim.robot(), g);
  RunOptions o;
  o.queue.window_step = kPolicyWindowStep;
  o.queue.blend_in_s = 0.2;
  o.settle_s = 0.1;
  o.tail_s = 0.05;
  // A joint-space follower has no balance: keep it short (the G1 topples in ~1.2 s without it;
  // the run lasts 1.05 s).
  const RunResult r = run_closed_loop(sim, policy, g, testing::arm_motion(g, 0.4, 0.3), o);
  std::printf("[onnx follower] %ld ticks, RMS arms %.4f rad, RTF %.1f, fault %s\n", r.control_ticks,
              r.tracking.at("arms").rms, r.real_time_factor, fault_name(r.fault));
  EXPECT_EQ(r.fault, Fault::kNone) << r.fault_detail;
  EXPECT_GT(r.control_ticks, 50);
  EXPECT_LT(r.tracking.at("arms").rms, 0.15);
  EXPECT_EQ(r.commands_outside_limits, 0);
}

TEST(OnnxPolicy, BadNetworksAreNamedErrors) {
  const robot::RobotModel& model = robot::g1_model();
  const JointGains g = g1_gains(model);
  const auto dir = sh::testing::temp_dir("control_onnx_bad");
  EXPECT_THROW(OnnxPolicy(dir / "missing.onnx", model, g), sh::Error);
  sh::write_file_atomic(dir / "junk.onnx", "this is not a protobuf");
  try {
    OnnxPolicy p(dir / "junk.onnx", model, g);
    FAIL() << "accepted junk";
  } catch (const sh::Error& e) {
    EXPECT_NE(std::string(e.what()).find("junk.onnx"), std::string::npos);
  }
}

}  // namespace
}  // namespace sh::control
