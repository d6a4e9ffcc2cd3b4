// The wire format against byte vectors made by make_wire_vectors.py from the published packing
// formats and Unitree's bit-by-bit CRC (an implementation independent of lib/deploy's).
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "sh/deploy/wire.h"
#include "sh/testing/testing.h"

namespace sh::deploy {
namespace {

nlohmann::json vectors() {
  std::ifstream in(SH_WIRE_VECTORS);
  EXPECT_TRUE(in.good()) << SH_WIRE_VECTORS;
  return nlohmann::json::parse(in);
}

std::vector<uint8_t> unhex(const std::string& hex) {
  std::vector<uint8_t> b(hex.size() / 2);
  for (size_t i = 0; i < b.size(); ++i) b[i] = static_cast<uint8_t>(std::stoi(hex.substr(2 * i, 2), nullptr, 16));
  return b;
}

template <class Msg>
std::vector<uint8_t> bytes_of(const Msg& m) {
  std::vector<uint8_t> b(sizeof m);
  std::memcpy(b.data(), &m, sizeof m);
  return b;
}

// The command make_wire_vectors.py packs: motor i of 29 with distinct values.
robot::MotorCommand reference_command() {
  robot::MotorCommand c = robot::MotorCommand::zero(29);
  for (int i = 0; i < 29; ++i) {
    c.q[i] = 0.01 * i - 0.1;
    c.dq[i] = 0.002 * i;
    c.tau[i] = 0.5 - 0.03 * i;
    c.kp[i] = 40.0 + 2.0 * i;
    c.kd[i] = 1.0 + 0.05 * i;
  }
  return c;
}

robot::LowState reference_state() {
  robot::LowState s;
  s.mode_machine = 5;
  s.tick = 123456;
  s.q.resize(29);
  s.dq.resize(29);
  s.tau_est.resize(29);
  s.temperature.resize(29);
  s.motor_error = Eigen::VectorXi::Zero(29);
  for (int i = 0; i < 29; ++i) {
    s.q[i] = 0.02 * i - 0.3;
    s.dq[i] = -0.01 * i;
    s.tau_est[i] = 0.25 * i - 3.0;
    s.temperature[i] = 30 + i;
  }
  s.motor_error[11] = 7;
  s.imu_quat = Eigen::Vector4d(1, 0, 0, 0);
  s.imu_gyro = Eigen::Vector3d(0.01, -0.02, 0.03);
  s.imu_acc = Eigen::Vector3d(0.1, -0.2, 9.81);
  return s;
}

TEST(Wire, SizesAndOffsetsAreTheVendorLayout) {
  const nlohmann::json v = vectors();
  EXPECT_EQ(sizeof(LowCmdMsg), 1004u);
  EXPECT_EQ(sizeof(LowStateMsg), 2092u);
  EXPECT_EQ(v["sizes"]["LowCmd_"], sizeof(LowCmdMsg));
  EXPECT_EQ(v["sizes"]["LowState_"], sizeof(LowStateMsg));
  EXPECT_EQ(v["sizes"]["MotorCmd_"], sizeof(unitree_hg_msg_dds__MotorCmd_));
  EXPECT_EQ(v["sizes"]["MotorState_"], sizeof(unitree_hg_msg_dds__MotorState_));
  EXPECT_EQ(v["sizes"]["IMUState_"], sizeof(ImuStateMsg));
  const nlohmann::json& o = v["offsets"];
  EXPECT_EQ(o["LowCmd_.motor_cmd"], offsetof(LowCmdMsg, motor_cmd));
  EXPECT_EQ(o["LowCmd_.reserve"], offsetof(LowCmdMsg, reserve));
  EXPECT_EQ(o["LowCmd_.crc"], offsetof(LowCmdMsg, crc));
  EXPECT_EQ(o["MotorCmd_.q"], offsetof(unitree_hg_msg_dds__MotorCmd_, q));
  EXPECT_EQ(o["MotorCmd_.kp"], offsetof(unitree_hg_msg_dds__MotorCmd_, kp));
  EXPECT_EQ(o["MotorCmd_.reserve"], offsetof(unitree_hg_msg_dds__MotorCmd_, reserve));
  EXPECT_EQ(o["LowState_.tick"], offsetof(LowStateMsg, tick));
  EXPECT_EQ(o["LowState_.imu_state"], offsetof(LowStateMsg, imu_state));
  EXPECT_EQ(o["IMUState_.temperature"], offsetof(ImuStateMsg, temperature));
  EXPECT_EQ(o["LowState_.motor_state"], offsetof(LowStateMsg, motor_state));
  EXPECT_EQ(o["MotorState_.tau_est"], offsetof(unitree_hg_msg_dds__MotorState_, tau_est));
  EXPECT_EQ(o["MotorState_.temperature"], offsetof(unitree_hg_msg_dds__MotorState_, temperature));
  EXPECT_EQ(o["MotorState_.motorstate"], offsetof(unitree_hg_msg_dds__MotorState_, motorstate));
  EXPECT_EQ(o["LowState_.wireless_remote"], offsetof(LowStateMsg, wireless_remote));
  EXPECT_EQ(o["LowState_.crc"], offsetof(LowStateMsg, crc));
}

TEST(Wire, CrcMatchesUnitreesBitwiseCrc32Core) {
  const nlohmann::json v = vectors();
  std::vector<uint32_t> counting(250), ones(250, 0xFFFFFFFFu);
  for (uint32_t i = 0; i < 250; ++i) counting[i] = i;
  EXPECT_EQ(crc32_core(counting.data(), counting.size()), v["crc_counting_250"].get<uint32_t>());
  EXPECT_EQ(crc32_core(ones.data(), ones.size()), v["crc_ones_250"].get<uint32_t>());
  EXPECT_EQ(crc32_core(nullptr, 0), 0xFFFFFFFFu);  // no words: the initial value
}

TEST(Wire, LowCmdBytesEqualTheReferenceVector) {
  const nlohmann::json v = vectors();
  LowCmdMsg msg;
  pack_low_cmd(reference_command(), 0, 5, &msg);
  EXPECT_EQ(msg.crc, v["low_cmd"]["crc"].get<uint32_t>());
  EXPECT_EQ(bytes_of(msg), unhex(v["low_cmd"]["hex"]));
  EXPECT_TRUE(crc_ok(msg));
  msg.motor_cmd[3].kp += 1.0f;  // any change breaks the CRC
  EXPECT_FALSE(crc_ok(msg));
}

TEST(Wire, LowStateBytesEqualTheReferenceVectorBothWays) {
  const nlohmann::json v = vectors();
  LowStateMsg msg;
  pack_low_state(reference_state(), LowStateExtras{}, &msg);
  EXPECT_EQ(msg.crc, v["low_state"]["crc"].get<uint32_t>());
  EXPECT_EQ(bytes_of(msg), unhex(v["low_state"]["hex"]));

  const std::vector<uint8_t> b = unhex(v["low_state"]["hex"]);
  ASSERT_EQ(b.size(), sizeof(LowStateMsg));
  LowStateMsg in;
  std::memcpy(&in, b.data(), b.size());
  EXPECT_TRUE(crc_ok(in));
  const robot::LowState s = unpack_low_state(in, 29, 42.0);
  const robot::LowState ref = reference_state();
  EXPECT_EQ(s.tick, 123456u);
  EXPECT_DOUBLE_EQ(s.time, 123.456);
  EXPECT_EQ(s.received, 42.0);
  EXPECT_EQ(s.mode_machine, 5);
  for (int i = 0; i < 29; ++i) {
    EXPECT_FLOAT_EQ(s.q[i], ref.q[i]) << i;
    EXPECT_FLOAT_EQ(s.dq[i], ref.dq[i]) << i;
    EXPECT_FLOAT_EQ(s.tau_est[i], ref.tau_est[i]) << i;
    EXPECT_EQ(s.temperature[i], 30 + i);
    EXPECT_EQ(s.motor_error[i], i == 11 ? 7 : 0);
  }
  EXPECT_FLOAT_EQ(s.imu_acc.z(), 9.81f);
  EXPECT_FLOAT_EQ(s.imu_gyro.y(), -0.02f);
  in.motor_state[28].q = 1.0f;
  EXPECT_FALSE(crc_ok(in));
}

TEST(Wire, CommandsRoundTripAndDisabledMotorsAreFree) {
  const robot::MotorCommand c = reference_command();
  std::vector<bool> enabled(29, true);
  for (int i = 0; i < 12; ++i) enabled[i] = false;  // the legs, as rt/arm_sdk sends them
  LowCmdMsg msg;
  pack_low_cmd(c, 0, 5, &msg, &enabled);
  EXPECT_TRUE(crc_ok(msg));
  const robot::MotorCommand back = unpack_low_cmd(msg, 29);
  for (int i = 0; i < 29; ++i) {
    EXPECT_EQ(msg.motor_cmd[i].mode, i < 12 ? 0 : 1);
    EXPECT_FLOAT_EQ(back.kp[i], i < 12 ? 0.0f : static_cast<float>(c.kp[i]));
    EXPECT_FLOAT_EQ(back.tau[i], i < 12 ? 0.0f : static_cast<float>(c.tau[i]));
  }
  for (int i = 29; i < kMotorSlots; ++i) EXPECT_EQ(msg.motor_cmd[i].mode, 0);
  robot::MotorCommand bad = c;
  bad.kd.resize(3);
  EXPECT_THROW(pack_low_cmd(bad, 0, 5, &msg), std::invalid_argument);
}

TEST(Wire, RemoteButtonsAreBytesTwoAndThree) {
  uint8_t remote[40] = {};
  set_remote_buttons(kStart | kA | kLeft, remote);
  EXPECT_EQ(remote[2], 0x04);
  EXPECT_EQ(remote[3], 0x81);
  EXPECT_EQ(remote_buttons(remote), kStart | kA | kLeft);
}

TEST(Wire, TheCommittedVectorsAreWhatTheScriptMakes) {
  const std::string out = (sh::testing::temp_dir("wire_vectors") / "v.json").string();
  const std::string cmd = std::string(SH_TEST_PYTHON3) + " " + SH_WIRE_SCRIPT + " " + out;
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream a(out), b(SH_WIRE_VECTORS);
  std::stringstream sa, sb;
  sa << a.rdbuf();
  sb << b.rdbuf();
  EXPECT_EQ(sa.str(), sb.str());
}

}  // namespace
}  // namespace sh::deploy
