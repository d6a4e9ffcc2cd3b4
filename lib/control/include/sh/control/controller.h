// What the closed loop asks of a controller: one motor command per 50 Hz tick.
#pragma once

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
