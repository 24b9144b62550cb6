#include "model/erls_plant.h"

#include <algorithm>
#include <stdexcept>

namespace flexlab {

ErlsPlant::ErlsPlant(Mechanism m, ErlsPlantOptions opt)
    : mech_(std::move(m)), ws_(mech_), opt_(opt) {
  if (!(opt.rtol > 0) || !(opt.atol_position > 0) || !(opt.atol_velocity > 0)) {
    throw std::invalid_argument("solver: rtol, atol_position and atol_velocity must be > 0");
  }
  const int n = mech_.num_coords();
  input_.torque = Eigen::VectorXd::Zero(mech_.num_joints());
  OdeOptions o;
  o.rtol = opt.rtol;
  o.max_step = opt.max_step;
  o.max_order = opt.max_order;
  o.stability_limit_detection = opt.stability_limit_detection;
  o.atol_vector.resize(2 * n);
  o.atol_vector.head(n).setConstant(opt.atol_velocity);
  o.atol_vector.tail(n).setConstant(opt.atol_position);
  auto rhs = [this](double, const Eigen::Ref<const Eigen::VectorXd>& x,
                    Eigen::Ref<Eigen::VectorXd> xdot) {
    erls_state_derivative(mech_, x, input_, ws_, xdot);
  };
  ode_ = std::make_unique<CvodeIntegrator>(2 * n, rhs, o);
}

void ErlsPlant::reset(double t0, const Eigen::VectorXd& x0) {
  if (x0.size() != num_states()) {
    throw std::invalid_argument("x0: expected " + std::to_string(num_states()) + " states, got " +
                                std::to_string(x0.size()));
  }
  input_.torque.setZero();
  input_.loads.clear();
  ode_->reset(t0, x0);
}

void ErlsPlant::set_input(const Eigen::VectorXd& torque, const std::vector<NodalLoad>& loads) {
  ErlsInput in{torque, loads};
  validate_erls_input(mech_, in);
  auto same_load = [](const NodalLoad& a, const NodalLoad& b) {
    return a.node == b.node && a.force == b.force && a.moment == b.moment;
  };
  const bool changed = in.torque != input_.torque || in.loads.size() != input_.loads.size() ||
                       !std::equal(in.loads.begin(), in.loads.end(), input_.loads.begin(), same_load);
  input_ = std::move(in);
  // A jump in the input is a discontinuity of the right-hand side: restarting
  // the BDF there is cheaper and more accurate than letting the error test find it.
  // Restart with the step size it had: the jump is in the accelerations only.
  if (changed && opt_.reset_on_input_change) {
    const Eigen::VectorXd x = ode_->state();
    ode_->reset(ode_->time(), x, ode_->last_step());
  }
}

void ErlsPlant::advance_to(double t) { ode_->advance_to(t); }

}  // namespace flexlab
