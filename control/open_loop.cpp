#include "control/open_loop.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace flexlab {

namespace {

void check_torque(const Eigen::VectorXd& torque) {
  if (torque.size() == 0) {
    throw std::invalid_argument("open_loop.torque: must have at least one actuator");
  }
  for (Eigen::Index i = 0; i < torque.size(); ++i) {
    if (!std::isfinite(torque[i])) {
      throw std::invalid_argument("open_loop.torque[" + std::to_string(i) + "]: must be finite");
    }
  }
}

}  // namespace

OpenLoopController::OpenLoopController(int num_actuators) {
  if (num_actuators < 1) {
    throw std::invalid_argument("open_loop.num_actuators: must be >= 1, got " +
                                std::to_string(num_actuators));
  }
  torque_ = Eigen::VectorXd::Zero(num_actuators);
}

OpenLoopController::OpenLoopController(Eigen::VectorXd torque) : torque_(std::move(torque)) {
  check_torque(torque_);
}

const Eigen::VectorXd& OpenLoopController::update(double, const Eigen::VectorXd&,
                                                  const Eigen::VectorXd&) {
  return torque_;
}

void OpenLoopController::set_torque(const Eigen::VectorXd& torque) {
  check_torque(torque);
  if (torque.size() != torque_.size()) {
    throw std::invalid_argument("open_loop.torque: has " + std::to_string(torque.size()) +
                                " entries, the controller has " +
                                std::to_string(torque_.size()) + " actuators");
  }
  torque_ = torque;
}

}  // namespace flexlab
