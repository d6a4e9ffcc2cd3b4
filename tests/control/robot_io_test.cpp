// The closed loop needs only robot::RobotIO: here a kinematic stand-in (each joint settles on its
// command with a 20 ms time constant; no MuJoCo, no ground truth) runs the queue, a controller
// and the safety monitor exactly as the simulator and a DDS bridge do.
#include <gtest/gtest.h>

#include <cmath>

#include "sh/control/g1_gains.h"
#include "sh/control/loop.h"
#include "sh/robot/g1.h"
#include "sh/robot/robot_io.h"
#include "test_refs.h"

namespace sh::control {
namespace {

class KinematicRobot : public robot::RobotIO {
 public:
  explicit KinematicRobot(const robot::RobotModel& m) : model_(m) {}
  const robot::RobotModel& model() const override { return model_; }
  double period() const override { return 0.002; }
  double now() const override { return t_; }
  robot::LowState read() override { return s_; }
  void write(const robot::MotorCommand& cmd) override {
    ++writes;
    const double a = 1 - std::exp(-period() / 0.02);
    const Eigen::VectorXd q0 = s_.q;
    s_.q += a * (cmd.q - s_.q);
    s_.dq = (s_.q - q0) / period();
    t_ += period();
    s_.time = s_.received = t_;
  }
  void start(const Eigen::VectorXd& q) override {
    s_ = robot::LowState{};
    s_.q = q;
    s_.dq = Eigen::VectorXd::Zero(q.size());
    t_ = 0;
  }
  long writes = 0;

 private:
  const robot::RobotModel& model_;
  robot::LowState s_;
  double t_ = 0;
};

// Sends the reference itself as the action.
struct FollowTheReference : Controller {
  JointGains gains;
  explicit FollowTheReference(JointGains g) : gains(std::move(g)) {}
  std::string name() const override { return "follow"; }
  Eigen::VectorXd act(const robot::LowState&, const QueueOutput& refs) override {
    return command_to_action(gains, refs.window[0].q);
  }
};

TEST(RobotIo, TheLoopRunsWithoutASimulator) {
  const robot::RobotModel& model = robot::g1_model();
  KinematicRobot robot(model);
  const JointGains gains = g1_gains(model);
  FollowTheReference follow(gains);
  const RunResult r = run_closed_loop(robot, follow, gains, testing::arm_motion(gains, 3.0), RunOptions{});
  EXPECT_EQ(r.fault, Fault::kNone) << r.fault_detail;
  EXPECT_EQ(robot.writes, r.commands_sent);
  EXPECT_EQ(r.commands_sent, r.pd_steps);
  EXPECT_GT(r.tracking.at("arms").samples, 0);
  EXPECT_LT(r.tracking.at("arms").rms, 0.1);  // a 20 ms lag behind 0.3-0.8 Hz sinusoids
  EXPECT_FALSE(r.fell);                       // no ground truth: nothing to judge a fall by
  EXPECT_EQ(r.min_base_height_m, 0.0);
}

TEST(RobotIo, FaultsStillEndInDamping) {
  const robot::RobotModel& model = robot::g1_model();
  KinematicRobot robot(model);
  const JointGains gains = g1_gains(model);
  FollowTheReference follow(gains);
  RunOptions o;
  o.inject.stale_state_at_s = 1.0;
  o.safety = hardware_safety();  // a real robot's threshold: 0.1 s without a state
  const RunResult r = run_closed_loop(robot, follow, gains, testing::arm_motion(gains, 3.0), o);
  EXPECT_EQ(r.fault, Fault::kStaleState) << r.fault_detail;
  EXPECT_NEAR(r.first_damping_command_s - r.injection_time_s, 0.1, 0.004);
}

}  // namespace
}  // namespace sh::control
