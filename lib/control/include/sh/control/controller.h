// What the closed loop asks of a controller: one motor command per 50 Hz tick.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "sh/control/g1_gains.h"
#include "sh/control/reference.h"
#include "sh/robot/robot_io.h"

namespace sh::control {

class Controller {
 public:
  virtual ~Controller() = default;
  virtual std::string name() const = 0;
  // The paper's action, hardware order: q_cmd = q_default + scale * a (g1_gains.h). Controllers
  // that also command velocities or torques override command() instead.
  virtual Eigen::VectorXd act(const robot::LowState& state, const QueueOutput& refs) {
    (void)state, (void)refs;
    throw std::logic_error(name() + " has no action output: call command()");
  }
  // What the loop sends this tick; by default the action through the gains.
  virtual robot::MotorCommand command(const robot::LowState& state, const QueueOutput& refs,
                                      const JointGains& gains) {
    return action_to_command(gains, act(state, refs));
  }
  virtual void reset() {}
};

}  // namespace sh::control

namespace sh::control {

// A controller by its command-line name: "tsid" (the whole-body tracker), "baseline" (the
// arms-only balance controller) or "onnx:FOLDER" (SONIC's encoder/decoder pair). The ONNX policy
// reads its window every kPolicyWindowStep ticks: *window_step (may be null) receives the
// queue's window step the controller needs (1 for the others). std::invalid_argument for an
// unknown name; the policy's own errors name its files.
std::unique_ptr<Controller> make_controller(const std::string& spec, const robot::RobotModel& model,
                                            const JointGains& gains, int* window_step = nullptr);

}  // namespace sh::control
