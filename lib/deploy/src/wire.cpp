// unitree_hg messages <-> robot structs, and the CRC (wire.h).
#include "sh/deploy/wire.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace sh::deploy {

// The wire's C layout (robot-side.md 4.1); a different size would break the CRC and the robot.
static_assert(sizeof(unitree_hg_msg_dds__MotorCmd_) == 28, "MotorCmd_ must be 28 bytes");
static_assert(sizeof(LowCmdMsg) == 1004, "LowCmd_ must be 1004 bytes");
static_assert(sizeof(ImuStateMsg) == 56, "IMUState_ must be 56 bytes");
static_assert(sizeof(unitree_hg_msg_dds__MotorState_) == 56, "MotorState_ must be 56 bytes");
static_assert(sizeof(LowStateMsg) == 2092, "LowState_ must be 2092 bytes");
static_assert(offsetof(LowCmdMsg, crc) == 1000 && offsetof(LowStateMsg, crc) == 2088, "CRC at the end");

namespace {

// CRC-32/MPEG-2 byte table; Crc32Core on a word equals MPEG-2 on the word's bytes, most
// significant first (a data bit set XORs the polynomial in after the shift, which is the same
// as XORing it into the top bit before).
struct CrcTable {
  uint32_t t[256];
  CrcTable() {
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i << 24;
      for (int k = 0; k < 8; ++k) c = (c & 0x80000000u) ? (c << 1) ^ 0x04C11DB7u : c << 1;
      t[i] = c;
    }
  }
};

float f(double v) { return static_cast<float>(v); }

template <class Msg>
uint32_t crc_of(const Msg& msg) {
  uint32_t words[sizeof(Msg) / 4];
  std::memcpy(words, &msg, sizeof words);
  return crc32_core(words, sizeof(Msg) / 4 - 1);
}

Eigen::Vector3d rpy_from_quat(const Eigen::Vector4d& q) {  // w x y z -> roll pitch yaw (ZYX)
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  const double roll = std::atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y));
  const double s = std::clamp(2 * (w * y - z * x), -1.0, 1.0);
  const double yaw = std::atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z));
  return {roll, std::asin(s), yaw};
}

double at(const Eigen::VectorXd& v, int i) { return i < v.size() ? v[i] : 0.0; }

}  // namespace

uint32_t crc32_core(const uint32_t* words, size_t n) {
  static const CrcTable table;
  uint32_t crc = 0xFFFFFFFFu;
  for (size_t i = 0; i < n; ++i) {
    const uint32_t w = words[i];
    for (int shift = 24; shift >= 0; shift -= 8)
      crc = (crc << 8) ^ table.t[((crc >> 24) ^ (w >> shift)) & 0xFFu];
  }
  return crc;
}

uint32_t compute_crc(const LowCmdMsg& msg) { return crc_of(msg); }
uint32_t compute_crc(const LowStateMsg& msg) { return crc_of(msg); }
bool crc_ok(const LowCmdMsg& msg) { return compute_crc(msg) == msg.crc; }
bool crc_ok(const LowStateMsg& msg) { return compute_crc(msg) == msg.crc; }

void pack_low_cmd(const robot::MotorCommand& cmd, uint8_t mode_pr, uint8_t mode_machine, LowCmdMsg* out,
                  const std::vector<bool>* enabled) {
  const int n = static_cast<int>(cmd.q.size());
  if (n > kMotorSlots || cmd.dq.size() != n || cmd.kp.size() != n || cmd.kd.size() != n || cmd.tau.size() != n)
    throw std::invalid_argument("pack_low_cmd: a command needs q, dq, kp, kd, tau of one length <= 35");
  std::memset(out, 0, sizeof *out);
  out->mode_pr = mode_pr;
  out->mode_machine = mode_machine;
  for (int i = 0; i < n; ++i) {
    if (enabled && i < static_cast<int>(enabled->size()) && !(*enabled)[i]) continue;
    auto& m = out->motor_cmd[i];
    m.mode = 1;
    m.q = f(cmd.q[i]);
    m.dq = f(cmd.dq[i]);
    m.tau = f(cmd.tau[i]);
    m.kp = f(cmd.kp[i]);
    m.kd = f(cmd.kd[i]);
  }
  out->crc = compute_crc(*out);
}

robot::MotorCommand unpack_low_cmd(const LowCmdMsg& msg, int n) {
  if (n < 0 || n > kMotorSlots) throw std::invalid_argument("unpack_low_cmd: 0..35 motors");
  robot::MotorCommand c = robot::MotorCommand::zero(n);
  for (int i = 0; i < n; ++i) {
    const auto& m = msg.motor_cmd[i];
    c.q[i] = m.q;  // a disabled motor's target is kept (the gains make it inert)
    if (m.mode != 1) continue;
    c.dq[i] = m.dq;
    c.tau[i] = m.tau;
    c.kp[i] = m.kp;
    c.kd[i] = m.kd;
  }
  return c;
}

void pack_low_state(const robot::LowState& s, const LowStateExtras& extras, LowStateMsg* out) {
  const int n = static_cast<int>(s.q.size());
  if (n > kMotorSlots || s.dq.size() != n) throw std::invalid_argument("pack_low_state: q and dq of one length <= 35");
  std::memset(out, 0, sizeof *out);
  out->mode_pr = extras.mode_pr;
  out->mode_machine = s.mode_machine;
  out->tick = s.tick;
  auto& imu = out->imu_state;
  for (int k = 0; k < 4; ++k) imu.quaternion[k] = f(s.imu_quat[k]);
  const Eigen::Vector3d rpy = rpy_from_quat(s.imu_quat);
  for (int k = 0; k < 3; ++k) {
    imu.gyroscope[k] = f(s.imu_gyro[k]);
    imu.accelerometer[k] = f(s.imu_acc[k]);
    imu.rpy[k] = f(rpy[k]);
  }
  for (int i = 0; i < n; ++i) {
    auto& m = out->motor_state[i];
    m.mode = 1;
    m.q = f(s.q[i]);
    m.dq = f(s.dq[i]);
    m.tau_est = f(at(s.tau_est, i));
    const double temp = at(s.temperature, i);
    m.temperature[0] = m.temperature[1] = static_cast<int16_t>(std::lround(std::isfinite(temp) ? temp : 0.0));
    m.motorstate = i < s.motor_error.size() ? static_cast<uint32_t>(s.motor_error[i]) : 0u;
  }
  std::memcpy(out->wireless_remote, extras.wireless_remote, sizeof out->wireless_remote);
  out->crc = compute_crc(*out);
}

robot::LowState unpack_low_state(const LowStateMsg& msg, int n, double received) {
  if (n < 0 || n > kMotorSlots) throw std::invalid_argument("unpack_low_state: 0..35 motors");
  robot::LowState s;
  s.tick = msg.tick;
  s.time = msg.tick / 1000.0;
  s.received = received;
  s.mode_machine = msg.mode_machine;
  s.q.resize(n);
  s.dq.resize(n);
  s.tau_est.resize(n);
  s.temperature.resize(n);
  s.motor_error.resize(n);
  for (int i = 0; i < n; ++i) {
    const auto& m = msg.motor_state[i];
    s.q[i] = m.q;
    s.dq[i] = m.dq;
    s.tau_est[i] = m.tau_est;
    s.temperature[i] = std::max(m.temperature[0], m.temperature[1]);  // the hotter sensor
    s.motor_error[i] = static_cast<int>(m.motorstate);
  }
  const auto& imu = msg.imu_state;
  for (int k = 0; k < 4; ++k) s.imu_quat[k] = imu.quaternion[k];
  for (int k = 0; k < 3; ++k) {
    s.imu_gyro[k] = imu.gyroscope[k];
    s.imu_acc[k] = imu.accelerometer[k];
  }
  return s;
}

uint16_t remote_buttons(const uint8_t (&r)[40]) { return static_cast<uint16_t>(r[2] | (r[3] << 8)); }

void set_remote_buttons(uint16_t buttons, uint8_t (&r)[40]) {
  r[2] = static_cast<uint8_t>(buttons & 0xFF);
  r[3] = static_cast<uint8_t>(buttons >> 8);
}

}  // namespace sh::deploy
