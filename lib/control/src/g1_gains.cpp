// SONIC's per-motor-class gains for the G1 (robot-side.md 3.2).
#include "sh/control/g1_gains.h"

#include <cmath>
#include <stdexcept>

#include "sh/robot/g1.h"

namespace sh::control {
namespace {

constexpr double kOmega = 2 * M_PI * 10.0;  // rad/s
constexpr double kZeta = 2.0;

struct MotorClass {
  const char* name;
  double armature;
  double effort;  // for the action scale
};
constexpr MotorClass k7520_22{"7520-22", 0.025101925, 139.0};
constexpr MotorClass k7520_14{"7520-14", 0.010177520, 88.0};
constexpr MotorClass k5020{"5020", 0.003609725, 25.0};
constexpr MotorClass k2x5020{"2x5020", 2 * 0.003609725, 25.0};  // two motors, single-5020 scale
constexpr MotorClass k4010{"4010", 0.00425, 5.0};

struct JointSpec {
  const char* name;
  const MotorClass* motor;
  JointGroup group;
};

const JointSpec kSpecs[] = {
    {"left_hip_pitch_joint", &k7520_22, JointGroup::kLegs},
    {"left_hip_roll_joint", &k7520_22, JointGroup::kLegs},
    {"left_hip_yaw_joint", &k7520_14, JointGroup::kLegs},
    {"left_knee_joint", &k7520_22, JointGroup::kLegs},
    {"left_ankle_pitch_joint", &k2x5020, JointGroup::kLegs},
    {"left_ankle_roll_joint", &k2x5020, JointGroup::kLegs},
    {"right_hip_pitch_joint", &k7520_22, JointGroup::kLegs},
    {"right_hip_roll_joint", &k7520_22, JointGroup::kLegs},
    {"right_hip_yaw_joint", &k7520_14, JointGroup::kLegs},
    {"right_knee_joint", &k7520_22, JointGroup::kLegs},
    {"right_ankle_pitch_joint", &k2x5020, JointGroup::kLegs},
    {"right_ankle_roll_joint", &k2x5020, JointGroup::kLegs},
    {"waist_yaw_joint", &k7520_14, JointGroup::kWaist},
    {"waist_roll_joint", &k2x5020, JointGroup::kWaist},
    {"waist_pitch_joint", &k2x5020, JointGroup::kWaist},
    {"left_shoulder_pitch_joint", &k5020, JointGroup::kArms},
    {"left_shoulder_roll_joint", &k5020, JointGroup::kArms},
    {"left_shoulder_yaw_joint", &k5020, JointGroup::kArms},
    {"left_elbow_joint", &k5020, JointGroup::kArms},
    {"left_wrist_roll_joint", &k5020, JointGroup::kArms},
    {"left_wrist_pitch_joint", &k4010, JointGroup::kArms},
    {"left_wrist_yaw_joint", &k4010, JointGroup::kArms},
    {"right_shoulder_pitch_joint", &k5020, JointGroup::kArms},
    {"right_shoulder_roll_joint", &k5020, JointGroup::kArms},
    {"right_shoulder_yaw_joint", &k5020, JointGroup::kArms},
    {"right_elbow_joint", &k5020, JointGroup::kArms},
    {"right_wrist_roll_joint", &k5020, JointGroup::kArms},
    {"right_wrist_pitch_joint", &k4010, JointGroup::kArms},
    {"right_wrist_yaw_joint", &k4010, JointGroup::kArms},
};

}  // namespace

const char* group_name(JointGroup g) {
  switch (g) {
    case JointGroup::kLegs: return "legs";
    case JointGroup::kWaist: return "waist";
    case JointGroup::kArms: return "arms";
  }
  return "?";
}

JointGains g1_gains(const robot::RobotModel& model) {
  const int n = model.nq();
  JointGains g;
  g.kp.resize(n);
  g.kd.resize(n);
  g.action_scale.resize(n);
  g.armature.resize(n);
  for (int j = 0; j < n; ++j) {
    const JointSpec* spec = nullptr;
    for (const JointSpec& s : kSpecs)
      if (model.joints[j].name == s.name) spec = &s;
    if (!spec) throw std::invalid_argument("joint '" + model.joints[j].name + "' is not a G1 joint");
    const MotorClass& m = *spec->motor;
    g.kp[j] = m.armature * kOmega * kOmega;
    g.kd[j] = 2 * kZeta * m.armature * kOmega;
    const double single_kp = (spec->motor == &k2x5020 ? k5020.armature : m.armature) * kOmega * kOmega;
    g.action_scale[j] = 0.25 * m.effort / single_kp;
    g.armature[j] = m.armature;
    g.motor_class.push_back(m.name);
    g.group.push_back(spec->group);
  }
  g.default_q = robot::g1_default_pose(model);  // the one definition (sh/robot/g1.h)
  return g;
}

robot::MotorCommand action_to_command(const JointGains& gains, const Eigen::VectorXd& action) {
  const int n = static_cast<int>(gains.kp.size());
  if (action.size() != n) throw std::invalid_argument("action has the wrong size");
  robot::MotorCommand c = robot::MotorCommand::zero(n);
  c.q = gains.default_q + gains.action_scale.cwiseProduct(action);
  c.kp = gains.kp;
  c.kd = gains.kd;
  return c;
}

Eigen::VectorXd command_to_action(const JointGains& gains, const Eigen::VectorXd& q_cmd) {
  return (q_cmd - gains.default_q).cwiseQuotient(gains.action_scale);
}

}  // namespace sh::control
