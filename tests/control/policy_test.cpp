// SONIC's policy pair: the input layout (SONIC's terms, IsaacLab order, the 1762-wide encoder
// superset with unused slots zero), and encoder / decoder networks made by make_tiny_policy.py
// (Debian's python3-torch / python3-onnx; skipped when absent) run through OpenCV's dnn module,
// compared with what torch computed and with the same MLPs evaluated here.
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

namespace fs = std::filesystem;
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

robot::LowState some_state(const JointGains& g) {
  robot::LowState s;
  s.q = g.default_q + Eigen::VectorXd::LinSpaced(29, -0.1, 0.1);
  s.dq = Eigen::VectorXd::LinSpaced(29, 1, 29);
  s.imu_gyro = Eigen::Vector3d(0.1, 0.2, 0.3);
  return s;
}

int enc(const char* term) { return sonic_offset(kSonicEncoderTerms, term); }
int dec(const char* term) { return sonic_offset(kSonicDecoderTerms, term); }

// The offsets robot-side.md 3.2 lists (release observation_config.yaml), written out by hand.
TEST(SonicObservation, TablesGiveSonicsOffsets) {
  const std::pair<const char*, int> encoder[] = {
      {"encoder_mode_4", 0},
      {"motion_joint_positions_10frame_step5", 4},
      {"motion_joint_velocities_10frame_step5", 294},
      {"motion_root_z_position_10frame_step5", 584},
      {"motion_root_z_position", 594},
      {"motion_anchor_orientation", 595},
      {"motion_anchor_orientation_10frame_step5", 601},
      {"motion_lowerbody_joint_positions_10frame_step5", 661},
      {"motion_lowerbody_joint_velocities_10frame_step5", 781},
      {"vr_3point_local_target", 901},
      {"vr_3point_local_orn_target", 910},
      {"smpl_joints_10frame_step1", 922},
      {"smpl_anchor_orientation_10frame_step1", 1642},
      {"motion_joint_positions_wrists_10frame_step1", 1702}};
  ASSERT_EQ(std::size(kSonicEncoderTerms), std::size(encoder));
  for (std::size_t i = 0; i < std::size(encoder); ++i) {
    EXPECT_STREQ(kSonicEncoderTerms[i].name, encoder[i].first);
    EXPECT_EQ(enc(encoder[i].first), encoder[i].second) << encoder[i].first;
  }
  const std::pair<const char*, int> decoder[] = {{"token_state", 0},
                                                 {"his_base_angular_velocity_10frame_step1", 64},
                                                 {"his_body_joint_positions_10frame_step1", 94},
                                                 {"his_body_joint_velocities_10frame_step1", 384},
                                                 {"his_last_actions_10frame_step1", 674},
                                                 {"his_gravity_dir_10frame_step1", 964}};
  ASSERT_EQ(std::size(kSonicDecoderTerms), std::size(decoder));
  for (std::size_t i = 0; i < std::size(decoder); ++i) {
    EXPECT_STREQ(kSonicDecoderTerms[i].name, decoder[i].first);
    EXPECT_EQ(dec(decoder[i].first), decoder[i].second) << decoder[i].first;
  }
  EXPECT_EQ(kSonicEncoderInput, 1762);
  EXPECT_EQ(kSonicDecoderInput, 994);
  EXPECT_EQ(enc("no_such_term"), -1);
  // Mode 0 fills exactly the mode slot, future joint positions / velocities and anchor frames.
  std::vector<std::string> filled;
  for (const PolicyTerm& t : kSonicEncoderTerms)
    if (t.mode0) filled.push_back(t.name);
  EXPECT_EQ(filled, (std::vector<std::string>{"encoder_mode_4", "motion_joint_positions_10frame_step5",
                                              "motion_joint_velocities_10frame_step5",
                                              "motion_anchor_orientation_10frame_step5"}));
  const std::string table = sonic_layout_table();
  EXPECT_NE(table.find("| encoder | 601 | 60 | `motion_anchor_orientation_10frame_step5` | filled |"), std::string::npos)
      << table;
  EXPECT_NE(table.find("| decoder | 994 | | (total) | |"), std::string::npos) << table;
}

// docs/simulation.md carries sonic_layout_table()'s output verbatim.
TEST(SonicObservation, DocsShowTheTable) {
  const fs::path docs = fs::path(SH_TINY_POLICY_SCRIPT).parent_path() / "../../docs/simulation.md";
  if (!fs::is_regular_file(docs)) GTEST_SKIP() << "no " << docs;
  EXPECT_NE(sh::read_file(docs).find(sonic_layout_table()), std::string::npos)
      << "docs/simulation.md's ONNX section should hold:\n"
      << sonic_layout_table();
}

TEST(SonicObservation, LayoutFollowsSonicTermsInIsaacLabOrder) {
  const robot::RobotModel& model = robot::g1_model();
  const JointGains g = g1_gains(model);
  SonicObservation builder(model, g);
  EXPECT_THROW(builder.encoder_input(), std::logic_error);
  const QueueOutput refs = window_of(g.default_q);
  const robot::LowState s = some_state(g);
  const Eigen::VectorXd last_a = Eigen::VectorXd::LinSpaced(29, -1, 1);
  builder.update(s, refs, last_a);
  const Eigen::VectorXf e = builder.encoder_input();
  const Eigen::VectorXf token = Eigen::VectorXf::LinSpaced(64, 100, 163);
  const Eigen::VectorXf d = builder.decoder_input(token);
  ASSERT_EQ(e.size(), 1762);
  ASSERT_EQ(d.size(), 994);

  // Mode slot [0, 0, 0, 0] (SONIC's [mode_id, 0, 0, 0]); every term mode 0 does not use is zero.
  EXPECT_EQ(e.segment<4>(0), Eigen::Vector4f::Zero());
  int o = 0;
  for (const PolicyTerm& t : kSonicEncoderTerms) {
    if (!t.mode0) {
      EXPECT_EQ(e.segment(o, t.width).cwiseAbs().maxCoeff(), 0.0f) << t.name;
    } else if (o > 0) {
      EXPECT_GT(e.segment(o, t.width).cwiseAbs().maxCoeff(), 0.0f) << t.name;
    }
    o += t.width;
  }
  const int jp = enc("motion_joint_positions_10frame_step5"), jv = enc("motion_joint_velocities_10frame_step5");
  const int hq = dec("his_body_joint_positions_10frame_step1"), hdq = dec("his_body_joint_velocities_10frame_step1");
  const int ha = dec("his_last_actions_10frame_step1");
  for (int i = 0; i < 29; ++i) {
    const int h = kG1IsaacLabToHardware[i];
    EXPECT_FLOAT_EQ(e[jp + 29 * 3 + i], static_cast<float>(refs.window[3].q[h])) << i;   // future jp
    EXPECT_FLOAT_EQ(e[jv + 29 * 2 + i], static_cast<float>(refs.window[2].dq[h])) << i;  // future jv
    EXPECT_FLOAT_EQ(d[hq + 29 * 9 + i], static_cast<float>(s.q[h] - g.default_q[h])) << i;  // newest jp
    EXPECT_FLOAT_EQ(d[hdq + 29 * 9 + i], static_cast<float>(s.dq[h])) << i;
    EXPECT_FLOAT_EQ(d[ha + 29 * 9 + i], static_cast<float>(last_a[i])) << i;  // actions stay IsaacLab
  }
  // The token leads the decoder input.
  EXPECT_EQ(d.head(64), token);
  // Upright robot, upright reference: anchor features (1 0 0 1 0 0), gravity (0 0 -1).
  const int an = enc("motion_anchor_orientation_10frame_step5");
  for (int k = 0; k < 10; ++k) {
    const float expect[6] = {1, 0, 0, 1, 0, 0};
    for (int c = 0; c < 6; ++c) EXPECT_NEAR(e[an + 6 * k + c], expect[c], 1e-6);
  }
  EXPECT_NEAR(d[dec("his_gravity_dir_10frame_step1") + 27 + 2], -1.0f, 1e-6);
  EXPECT_NEAR(d[dec("his_base_angular_velocity_10frame_step1") + 27 + 1], 0.2f, 1e-6);
  // History: before the first tick every slot holds the first value; then oldest first.
  EXPECT_FLOAT_EQ(d[hq + 3], d[hq + 29 * 9 + 3]);
  robot::LowState s2 = s;
  s2.q[0] += 0.5;  // hardware 0 = IsaacLab 0 (left hip pitch)
  builder.update(s2, refs, last_a);
  const Eigen::VectorXf d2 = builder.decoder_input(token);
  EXPECT_NEAR(d2[hq + 29 * 9] - d2[hq + 29 * 8], 0.5f, 1e-6);
  EXPECT_NEAR(d2[hq + 29 * 8], d[hq + 29 * 9], 1e-7);  // the previous newest moved one slot back
  // reset() forgets the history.
  builder.reset();
  EXPECT_THROW(builder.decoder_input(token), std::logic_error);
  builder.update(s2, refs, last_a);
  EXPECT_FLOAT_EQ(builder.decoder_input(token)[hq], builder.decoder_input(token)[hq + 29 * 9]);
  // A robot yawed by 90 degrees: heading aligned at the first tick, so the anchor stays identity.
  SonicObservation yawed(model, g);
  robot::LowState s3 = s;
  s3.imu_quat = Eigen::Vector4d(std::cos(M_PI / 4), 0, 0, std::sin(M_PI / 4));
  yawed.update(s3, refs, last_a);
  EXPECT_NEAR(yawed.encoder_input()[an], 1.0f, 1e-6);
  EXPECT_NEAR(yawed.encoder_input()[an + 2], 0.0f, 1e-6);
  EXPECT_THROW(builder.update(s, QueueOutput{}, last_a), std::invalid_argument);
  EXPECT_THROW(builder.decoder_input(Eigen::VectorXf::Zero(63)), std::invalid_argument);
}

// Runs make_tiny_policy.py; empty path when python's torch / onnx are absent.
// Made once and kept in the build tree (importing torch takes seconds and ctest runs every test
// in its own process): SH_ONNX_CACHE_DIR/sonic-<hash of script and arguments>, created under a
// temporary name and renamed, so parallel tests never see half-written files.
fs::path make_nets(const JointGains& g) {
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
  const fs::path dir = fs::path(SH_ONNX_CACHE_DIR) / ("sonic-" + std::to_string(key));
  if (fs::is_regular_file(dir / "done")) return dir;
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
  return fs::is_regular_file(dir / "done") ? dir : fs::path();
}

#define SH_REQUIRE_NETS(dir, gains)                   \
  const fs::path dir = make_nets(gains);              \
  if (dir.empty()) GTEST_SKIP() << "python3 with torch and onnx not available (" SH_TEST_PYTHON3 ")";

Eigen::MatrixXf load(const fs::path& p) {
  const motion::RowMatrixXd m = io::read_npy(p).to_matrix();
  return m.cast<float>();
}
Eigen::VectorXf load_vector(const fs::path& p) { return load(p).transpose(); }

// The MLP make_tiny_policy.py saved as <prefix>_<i>_weight / _bias, evaluated here: SiLU after
// every layer but the last.
Eigen::VectorXf mlp_here(const fs::path& dir, const std::string& prefix, Eigen::VectorXf x) {
  for (int i = 0;; ++i) {
    const fs::path w = dir / (prefix + "_" + std::to_string(i) + "_weight.npy");
    if (!fs::is_regular_file(w)) break;
    if (i > 0) x = x.array() / (1.0f + (-x.array()).exp());
    x = load(w) * x + load_vector(dir / (prefix + "_" + std::to_string(i) + "_bias.npy"));
  }
  return x;
}

float max_abs_diff(const Eigen::VectorXf& a, const Eigen::VectorXf& b) {
  EXPECT_EQ(a.size(), b.size());
  return a.size() == b.size() ? (a - b).cwiseAbs().maxCoeff() : 1e9f;
}

TEST(SonicPolicy, OpenCvMatchesTorchOnAFixedInput) {
  const robot::RobotModel& model = robot::g1_model();
  const JointGains g = g1_gains(model);
  SH_REQUIRE_NETS(dir, g);
  const fs::path m = dir / "mlp";
  SonicPolicy policy(m / "model_encoder.onnx", m / "model_decoder.onnx", model, g);
  EXPECT_EQ(policy.name(), "sonic");
  const Eigen::VectorXf token = policy.encode(load_vector(m / "probe_encoder_in.npy"));
  const Eigen::VectorXf actions = policy.decode(load_vector(m / "probe_decoder_in.npy"));
  ASSERT_EQ(token.size(), 64);
  ASSERT_EQ(actions.size(), 29);
  EXPECT_LT(max_abs_diff(token, load_vector(m / "probe_token.npy")), 1e-5);
  EXPECT_LT(max_abs_diff(actions, load_vector(m / "probe_actions.npy")), 1e-5);
  EXPECT_GT(token.cwiseAbs().maxCoeff(), 1e-2);  // not trivially zero
  EXPECT_GT(actions.cwiseAbs().maxCoeff(), 1e-2);
  EXPECT_THROW(policy.encode(Eigen::VectorXf::Zero(994)), std::invalid_argument);
  EXPECT_THROW(policy.decode(Eigen::VectorXf::Zero(1762)), std::invalid_argument);
}

// One act(): the builder's encoder input -> token -> decoder input -> actions, against the same
// MLPs evaluated in C++ from the saved weights.
TEST(SonicPolicy, ActChainsEncoderAndDecoder) {
  const robot::RobotModel& model = robot::g1_model();
  const JointGains g = g1_gains(model);
  SH_REQUIRE_NETS(dir, g);
  const fs::path m = dir / "mlp";
  SonicPolicy policy(m / "model_encoder.onnx", m / "model_decoder.onnx", model, g);
  const robot::LowState s = some_state(g);
  const QueueOutput refs = window_of(g.default_q);
  const Eigen::VectorXd a = policy.act(s, refs);

  SonicObservation builder(model, g);
  builder.update(s, refs, Eigen::VectorXd::Zero(29));
  EXPECT_EQ(policy.observation().encoder_input(), builder.encoder_input());
  const Eigen::VectorXf token = mlp_here(m, "encoder", builder.encoder_input());
  EXPECT_LT(max_abs_diff(policy.last_token(), token), 1e-5 * (1 + token.cwiseAbs().maxCoeff()));
  const Eigen::VectorXf expect = mlp_here(m, "decoder", builder.decoder_input(policy.last_token()));
  const Eigen::VectorXd expect_hw = robot::from_isaaclab(model, expect.cast<double>());
  EXPECT_LT((a - expect_hw).cwiseAbs().maxCoeff(), 1e-5 * (1 + expect.cwiseAbs().maxCoeff()));

  // The next tick's history holds this tick's action (IsaacLab order) as the newest last action.
  policy.act(s, refs);
  const Eigen::VectorXf d = policy.observation().decoder_input(policy.last_token());
  const Eigen::VectorXf newest = d.segment(dec("his_last_actions_10frame_step1") + 29 * 9, 29);
  EXPECT_LT(max_abs_diff(newest, robot::to_isaaclab(model, a).cast<float>()), 1e-6);
  // reset() starts over: the same first tick gives the same action.
  policy.reset();
  EXPECT_LT((policy.act(s, refs) - a).cwiseAbs().maxCoeff(), 1e-6);
}

// The Hugging Face folder layout; the selector pair returns the first frame's reference angles.
TEST(SonicPolicy, FolderLayoutAndHardwareOrder) {
  const robot::RobotModel& model = robot::g1_model();
  const JointGains g = g1_gains(model);
  SH_REQUIRE_NETS(dir, g);
  const SonicPolicyFiles files = sonic_policy_files(dir / "select");
  EXPECT_EQ(files.encoder, dir / "select" / "model_encoder.onnx");
  EXPECT_EQ(files.decoder, dir / "select" / "model_decoder.onnx");
  SonicPolicy policy(dir / "select", model, g);
  const QueueOutput refs = window_of(Eigen::VectorXd::LinSpaced(29, 0, 2.8));
  const Eigen::VectorXd a = policy.act(some_state(g), refs);  // = first frame's angles, per joint
  EXPECT_LT((a - refs.window[0].q).cwiseAbs().maxCoeff(), 1e-6);

  // Folders lacking a file, and a single file, are named errors.
  const fs::path tmp = sh::testing::temp_dir("control_sonic_folder");
  EXPECT_SH_ERROR(sonic_policy_files(tmp / "nowhere"), "nowhere", "no such folder");
  EXPECT_SH_ERROR(sonic_policy_files(tmp), tmp.string(), "model_encoder.onnx and model_decoder.onnx");
  fs::copy_file(files.encoder, tmp / "model_encoder.onnx");
  EXPECT_SH_ERROR(sonic_policy_files(tmp), tmp.string(), "lacks model_decoder.onnx");
  EXPECT_SH_ERROR(SonicPolicy(tmp, model, g), tmp.string(), "lacks model_decoder.onnx");
  EXPECT_SH_ERROR(SonicPolicy(files.encoder, model, g), "model_encoder.onnx", "is one file", "folder");
}

TEST(SonicPolicy, WrongWidthsAreRefusedNamingTheFile) {
  const robot::RobotModel& model = robot::g1_model();
  const JointGains g = g1_gains(model);
  SH_REQUIRE_NETS(dir, g);
  const fs::path enc_ok = dir / "mlp" / "model_encoder.onnx", dec_ok = dir / "mlp" / "model_decoder.onnx";
  const fs::path bad = dir / "bad";
  EXPECT_SH_ERROR(SonicPolicy(bad / "encoder_1574.onnx", dec_ok, model, g), "encoder_1574.onnx", "takes 1 x 1574",
                  "1 x 1762 -> 64");
  EXPECT_SH_ERROR(SonicPolicy(bad / "encoder_32.onnx", dec_ok, model, g), "encoder_32.onnx", "maps 1 x 1762 -> 32",
                  "1 x 1762 -> 64");
  EXPECT_SH_ERROR(SonicPolicy(enc_ok, bad / "decoder_28.onnx", model, g), "decoder_28.onnx", "maps 1 x 994 -> 28",
                  "1 x 994 -> 29");
  // Swapped: the decoder given as the encoder.
  EXPECT_SH_ERROR(SonicPolicy(dec_ok, enc_ok, model, g), "model_decoder.onnx", "takes 1 x 994", "1 x 1762",
                  "is this the decoder?");
}

TEST(SonicPolicy, BadFilesAreNamedErrors) {
  const robot::RobotModel& model = robot::g1_model();
  const JointGains g = g1_gains(model);
  const auto dir = sh::testing::temp_dir("control_sonic_bad");
  EXPECT_SH_ERROR(SonicPolicy(dir / "missing.onnx", dir / "also_missing.onnx", model, g), "missing.onnx",
                  "no such ONNX file");
  sh::write_file_atomic(dir / "junk.onnx", "this is not a protobuf");
  EXPECT_SH_ERROR(SonicPolicy(dir / "junk.onnx", dir / "junk.onnx", model, g), "junk.onnx", "OpenCV cannot read");
}

TEST(SonicPolicy, RunsInTheClosedLoop) {
  sim::Simulator sim;
  const JointGains g = g1_gains(sim.robot());
  SH_REQUIRE_NETS(dir, g);
  SonicPolicy policy(dir / "track", sim.robot(), g);
  RunOptions o;
  o.queue.window_step = kPolicyWindowStep;
  o.queue.blend_in_s = 0.2;
  o.settle_s = 0.1;
  o.tail_s = 0.05;
  // A joint-space follower has no balance: keep it short (the G1 topples in ~1.2 s without it;
  // the run lasts 1.05 s).
  const RunResult r = run_closed_loop(sim, policy, g, testing::arm_motion(g, 0.4, 0.3), o);
  std::printf("[sonic follower] %ld ticks, RMS arms %.4f rad, RTF %.1f, fault %s\n", r.control_ticks,
              r.tracking.at("arms").rms, r.real_time_factor, fault_name(r.fault));
  EXPECT_EQ(r.fault, Fault::kNone) << r.fault_detail;
  EXPECT_GT(r.control_ticks, 50);
  EXPECT_LT(r.tracking.at("arms").rms, 0.15);
  EXPECT_EQ(r.commands_outside_limits, 0);
}

}  // namespace
}  // namespace sh::control
