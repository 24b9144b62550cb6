// Small exact plants for the hardware tests: a linear plant x' = A x + B u + F f
// integrated by its exact zero-order-hold solution (matrix exponential of the
// augmented system), and a wrapper that diverges after a given time.
// f is the x-component of a force [N] on node 1, the only node these plants have.
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>
#include <vector>

#include "model/plant.h"

namespace flexlab::test {

class LtiPlant : public Plant {
 public:
  LtiPlant(Eigen::MatrixXd A, Eigen::MatrixXd B, Eigen::VectorXd F, std::vector<std::string> labels)
      : A_(std::move(A)), B_(std::move(B)), F_(std::move(F)), labels_(std::move(labels)) {
    x_ = Eigen::VectorXd::Zero(A_.rows());
    u_ = Eigen::VectorXd::Zero(B_.cols());
  }
  int num_states() const override { return static_cast<int>(A_.rows()); }
  int num_actuators() const override { return static_cast<int>(B_.cols()); }
  std::vector<std::string> state_labels() const override { return labels_; }
  void reset(double t0, const Eigen::VectorXd& x0) override {
    if (x0.size() != A_.rows()) throw std::invalid_argument("x0: wrong size");
    t_ = t0;
    x_ = x0;
    u_.setZero();
    f_ = 0.0;
  }
  void set_input(const Eigen::VectorXd& tau, const std::vector<NodalLoad>& loads) override {
    if (tau.size() != B_.cols()) throw std::invalid_argument("actuator_torque: wrong size");
    if (!tau.allFinite()) throw std::invalid_argument("actuator_torque: non-finite");
    double f = 0.0;
    for (const NodalLoad& l : loads) {
      if (l.node != 1) throw std::invalid_argument("loads: no node " + std::to_string(l.node));
      f += l.force.x();
    }
    u_ = tau;
    f_ = f;
  }
  void advance_to(double t) override {
    if (t < t_) throw std::invalid_argument("advance_to: going back in time");
    const double h = t - t_;
    if (h > 0.0) {
      const Eigen::Index n = A_.rows(), m = B_.cols();
      Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + m + 1, n + m + 1);
      M.topLeftCorner(n, n) = A_ * h;
      M.block(0, n, n, m) = B_ * h;
      M.block(0, n + m, n, 1) = F_ * h;
      const Eigen::MatrixXd E = M.exp();
      Eigen::VectorXd w(m + 1);
      w << u_, f_;
      x_ = E.topLeftCorner(n, n) * x_ + E.block(0, n, n, m + 1) * w;
    }
    t_ = t;
    ++advances;
  }
  double time() const override { return t_; }
  const Eigen::VectorXd& state() const override { return x_; }

  const Eigen::VectorXd& input() const { return u_; }
  int advances = 0;

 private:
  Eigen::MatrixXd A_, B_;
  Eigen::VectorXd F_;
  std::vector<std::string> labels_;
  double t_ = 0.0;
  Eigen::VectorXd x_, u_;
  double f_ = 0.0;
};

/// A free mass m [kg] pushed by actuator torque (read as a force [N]) and by the
/// x-force on node 1: x'' = (u + f) / m. State [v, x], labels {"v", "x"}.
inline std::shared_ptr<LtiPlant> free_mass(double m) {
  Eigen::MatrixXd A(2, 2);
  A << 0, 0, 1, 0;
  Eigen::MatrixXd B(2, 1);
  B << 1.0 / m, 0.0;
  Eigen::VectorXd F(2);
  F << 1.0 / m, 0.0;
  return std::make_shared<LtiPlant>(A, B, F, std::vector<std::string>{"v", "x"});
}

/// Spring–mass–damper m x'' + c x' + k x = u + f, state [v, x].
inline std::shared_ptr<LtiPlant> spring_mass_damper(double m, double c, double k) {
  Eigen::MatrixXd A(2, 2);
  A << -c / m, -k / m, 1, 0;
  Eigen::MatrixXd B(2, 1);
  B << 1.0 / m, 0.0;
  Eigen::VectorXd F(2);
  F << 1.0 / m, 0.0;
  return std::make_shared<LtiPlant>(A, B, F, std::vector<std::string>{"v", "x"});
}

/// Forwards to a plant but throws DivergenceError when asked to go past t_fail.
class DivergingPlant : public Plant {
 public:
  DivergingPlant(std::shared_ptr<Plant> inner, double t_fail)
      : inner_(std::move(inner)), t_fail_(t_fail) {}
  int num_states() const override { return inner_->num_states(); }
  int num_actuators() const override { return inner_->num_actuators(); }
  std::vector<std::string> state_labels() const override { return inner_->state_labels(); }
  void reset(double t0, const Eigen::VectorXd& x0) override { inner_->reset(t0, x0); }
  void set_input(const Eigen::VectorXd& u, const std::vector<NodalLoad>& l) override {
    inner_->set_input(u, l);
  }
  void advance_to(double t) override {
    if (t > t_fail_ + 1e-12) {
      inner_->advance_to(t_fail_);
      throw DivergenceError("test plant diverged at t=" + std::to_string(t_fail_));
    }
    inner_->advance_to(t);
  }
  double time() const override { return inner_->time(); }
  const Eigen::VectorXd& state() const override { return inner_->state(); }

 private:
  std::shared_ptr<Plant> inner_;
  double t_fail_;
};

}  // namespace flexlab::test
