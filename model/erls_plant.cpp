#include "model/erls_plant.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace flexlab {

ErlsPlant::ErlsPlant(Mechanism m, ErlsPlantOptions opt)
    : mech_(std::move(m)), ws_(mech_), opt_(opt) {
  if (!(opt.rtol > 0) || !(opt.atol_position > 0) || !(opt.atol_velocity > 0)) {
    throw std::invalid_argument("solver: rtol, atol_position and atol_velocity must be > 0");
  }
  if (!(opt.jacobian_max_rotation >= 0) || !(opt.atol_joint_position >= 0) || !(opt.atol_joint_velocity >= 0)) {
    throw std::invalid_argument("solver: jacobian_max_rotation and the joint tolerances must be >= 0");
  }
  const int n = mech_.num_coords();
  const int nf = mech_.num_free(), nq = mech_.num_joints();
  input_.torque = Eigen::VectorXd::Zero(nq);
  J_inv_ = Eigen::MatrixXd::Zero(nq, nq);
  s_k_ = Eigen::VectorXd::Zero(nq);
  s_ = Eigen::VectorXd::Zero(nq);
  c_ = Eigen::VectorXd::Zero(nq);
  xs_ = Eigen::VectorXd::Zero(2 * n);
  x_ = Eigen::VectorXd::Zero(2 * n);

  OdeOptions o;
  o.rtol = opt.rtol;
  o.max_step = opt.max_step;
  o.max_order = opt.max_order;
  o.stability_limit_detection = opt.stability_limit_detection;
  o.atol_vector.resize(2 * n);
  o.atol_vector.head(n).setConstant(opt.atol_velocity);
  o.atol_vector.tail(n).setConstant(opt.atol_position);
  if (opt.atol_joint_velocity > 0) o.atol_vector.segment(nf, nq).setConstant(opt.atol_joint_velocity);
  if (opt.atol_joint_position > 0) o.atol_vector.segment(n + nf, nq).setConstant(opt.atol_joint_position);
  o.second_order = opt.second_order_newton;
  o.max_steps_between_jacobians = opt.max_steps_between_jacobians;
  if (opt.jacobian_max_rotation > 0 && opt.input_compensation) o.max_steps_between_setups = 5;  // see the header

  // CVODE integrates z = x − [0; c(t); 0; 0]: ż = ẋ(x) − [0; ċ; 0; 0] and, x − z
  // depending on t only, ∂ż/∂z = ∂ẋ/∂x at x.
  const bool turning = opt.rotating_frame && rotating_frame_obstacle(mech_).empty();
  if (turning) {
    rf_ = std::make_unique<RotatingFrameModel>(rotating_frame_model(mech_));
    rws_ = std::make_unique<RotatingFrameWorkspace>(*rf_);
  }
  OdeRhs rhs = [this, nf, nq](double t, const Eigen::Ref<const Eigen::VectorXd>& z, Eigen::Ref<Eigen::VectorXd> zdot) {
    physical_state(t, z, xs_);
    if (rf_) {
      rotating_frame_state_derivative(*rf_, mech_, xs_, input_, *rws_, zdot);
    } else {
      erls_state_derivative(mech_, xs_, input_, ws_, zdot);
    }
    if (opt_.input_compensation) zdot.segment(nf, nq).noalias() -= J_inv_ * input_.torque;  // ċ = J⁻¹ τ
  };
  OdeJacobian jac;
  if (turning) {
    jac = [this](double t, const Eigen::Ref<const Eigen::VectorXd>& z, Eigen::Ref<Eigen::MatrixXd> J) {
      physical_state(t, z, xs_);
      rotating_frame_jacobian(*rf_, mech_, xs_, input_, *rws_, J);
    };
  }
  // The tolerances mean the physical state, not the shifted one CVODE integrates.
  OdeToleranceMap tol_map;
  if (opt.input_compensation) {
    tol_map = [this](double t, const Eigen::Ref<const Eigen::VectorXd>& z, Eigen::Ref<Eigen::VectorXd> y) {
      physical_state(t, z, y);
    };
  }
  OdeJacobianValid jac_valid;
  if (opt.jacobian_max_rotation > 0) {
    jac_valid = [this, n, nf, nq](const Eigen::Ref<const Eigen::VectorXd>& z_jac,
                                  const Eigen::Ref<const Eigen::VectorXd>& z) {
      return (z.segment(n + nf, nq) - z_jac.segment(n + nf, nq)).cwiseAbs().maxCoeff() <=
             opt_.jacobian_max_rotation;
    };
  }
  ode_ = std::make_unique<CvodeIntegrator>(2 * n, rhs, o, jac, tol_map, jac_valid);
}

void ErlsPlant::compensation_at(double t) {
  s_ = s_k_;
  s_.noalias() += (t - t_k_) * input_.torque;
  c_.noalias() = J_inv_ * s_;
}

void ErlsPlant::physical_state(double t, const Eigen::Ref<const Eigen::VectorXd>& z, Eigen::Ref<Eigen::VectorXd> out) {
  out = z;
  if (!opt_.input_compensation) return;
  compensation_at(t);
  out.segment(mech_.num_free(), mech_.num_joints()) += c_;
}

void ErlsPlant::reset(double t0, const Eigen::VectorXd& x0) {
  if (x0.size() != num_states()) {
    throw std::invalid_argument("x0: expected " + std::to_string(num_states()) + " states, got " +
                                std::to_string(x0.size()));
  }
  input_.torque.setZero();
  input_.loads.clear();
  // The joint inertia here; as the mechanism moves it changes, and c(t) then
  // removes a little less than the whole rigid part of a step: only the size
  // of the remaining (small) kink depends on it, never the solution.
  const int nf = mech_.num_free(), nq = mech_.num_joints();
  erls_mass_and_force(mech_, x0, input_, ws_);
  J_inv_ = ws_.M.block(nf, nf, nq, nq).inverse();
  s_k_.setZero();
  t_k_ = t0;
  x_ = x0;  // s = 0: z = x
  ode_->reset(t0, x0);
}

void ErlsPlant::set_input(const Eigen::VectorXd& torque, const std::vector<NodalLoad>& loads) {
  ErlsInput in{torque, loads};
  validate_erls_input(mech_, in);
  auto same_load = [](const NodalLoad& a, const NodalLoad& b) {
    return a.node == b.node && a.force == b.force && a.moment == b.moment;
  };
  const bool torque_changed = in.torque != input_.torque;
  const bool loads_changed = in.loads.size() != input_.loads.size() ||
                             !std::equal(in.loads.begin(), in.loads.end(), input_.loads.begin(), same_load);
  if (opt_.input_compensation && torque_changed) {
    compensation_at(ode_->time());  // s(t_k) under the old torque
    s_k_ = s_;
    t_k_ = ode_->time();
  }
  input_ = std::move(in);
  // Any other jump of the right-hand side: restart the BDF there (with the
  // step size it had: the jump is in the accelerations only). Restart too
  // when c has grown large (a torque held for long): z = x − c would lose
  // digits. A restart costs about ten short steps.
  const bool kink = loads_changed || (torque_changed && !opt_.input_compensation);
  const bool large_offset = opt_.input_compensation && c_.size() && c_.cwiseAbs().maxCoeff() > 100.0;  // [rad/s]
  if ((kink && opt_.reset_on_input_change) || large_offset) restart();
}

void ErlsPlant::restart() {
  s_k_.setZero();
  t_k_ = ode_->time();
  c_.setZero();
  const Eigen::VectorXd x = x_;
  ode_->reset(ode_->time(), x, ode_->last_step());
}

void ErlsPlant::advance_to(double t) {
  try {
    ode_->advance_to(t);
  } catch (...) {
    physical_state(ode_->time(), ode_->state(), x_);  // the last accepted step
    throw;
  }
  physical_state(ode_->time(), ode_->state(), x_);
}

}  // namespace flexlab
