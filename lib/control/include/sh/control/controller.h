// What the closed loop asks of a controller: one action per 50 Hz tick.
#pragma once

#include <string>

#include <Eigen/Core>

#include "sh/control/reference.h"
#include "sh/sim/robot_io.h"

namespace sh::control {

class Controller {
 public:
  virtual ~Controller() = default;
  virtual std::string name() const = 0;
  // Action in hardware order: q_cmd = q_default + scale * a (g1_gains.h).
  virtual Eigen::VectorXd act(const sim::LowState& state, const QueueOutput& refs) = 0;
  virtual void reset() {}
};

}  // namespace sh::control
