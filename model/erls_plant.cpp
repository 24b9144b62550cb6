#include "model/erls_plant.h"

#include <algorithm>
#include <stdexcept>

namespace flexlab {

ErlsPlant::ErlsPlant(Mechanism m, ErlsPlantOptions opt)
    : mech_(std::move(m)), ws_(mech_), opt_(opt) {
  if (!(opt.rtol > 0) || !(opt.atol_position > 0) || !(opt.atol_velocity > 0) || !(opt.rotation_length >= 0)) {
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
  const int nf = mech_.num_free(), nq = mech_.num_joints();
  if (opt.rotation_length > 0) {
    for (int f = 0; f < nf; ++f) {
      if (mech_.free_to_dof[f] % 6 < 3) continue;
      o.atol_vector[f] /= opt.rotation_length;
      o.atol_vector[n + f] /= opt.rotation_length;
    }
  }
  if (opt.atol_joint_velocity > 0) o.atol_vector.segment(nf, nq).setConstant(opt.atol_joint_velocity);
  if (opt.atol_joint_position > 0) o.atol_vector.segment(n + nf, nq).setConstant(opt.atol_joint_position);
  o.second_order = opt.second_order_newton;
  o.max_steps_between_jacobians = opt.max_steps_between_jacobians;
  OdeRhs rhs;
  OdeJacobian jac;
  if (opt.rotating_frame && rotating_frame_obstacle(mech_).empty()) {
    rf_ = std::make_unique<RotatingFrameModel>(rotating_frame_model(mech_));
    rws_ = std::make_unique<RotatingFrameWorkspace>(*rf_);
    rhs = [this](double, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> xdot) {
      rotating_frame_state_derivative(*rf_, mech_, x, input_, *rws_, xdot);
    };
    jac = [this](double, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::MatrixXd> J) {
      rotating_frame_jacobian(*rf_, mech_, x, input_, *rws_, J);
    };
  } else {
    rhs = [this](double, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> xdot) {
      erls_state_derivative(mech_, x, input_, ws_, xdot);
    };
  }
  ode_ = std::make_unique<CvodeIntegrator>(2 * n, rhs, o, jac);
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
    ode_->reset(ode_->time(), x, opt_.input_change_step > 0 ? opt_.input_change_step : ode_->last_step());
  } else if (changed && opt_.input_change_step > 0) {
    ode_->shorten_next_step(opt_.input_change_step);
  }
}

void ErlsPlant::advance_to(double t) { ode_->advance_to(t); }

}  // namespace flexlab
