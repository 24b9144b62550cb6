// StateFeedbackController: a static state-feedback law about an operating point —
// LQR with the full state measured (H = I, as in thesis ch. 3) or LQG with an
// estimator in the loop.
//
//     r̃ = r − r_e,   x_ref = x_e + Nx r̃,   u_ref = u_e + Nu r̃,
//     u = clamp(u_ref − K (x − x_ref), u_min, u_max),
// x the measured full state (y = x) or, with an estimator, its predictive estimate
// x̂(t_k) (the estimator is then updated with y_k and the command u_k). Nx, Nu map a
// reference to the model's steady state (steady_state_target.h), so a step in r moves
// the set-point state and the feed-forward torque together.
// Input delay d ≥ 1 (a real rig: the command computed from period k's sensors acts
// from period k + 1): the law acts on the state predicted for when u_k begins to act,
//     Δx̂_{k+d} = A_dᵈ Δx_k + Σ_{j<d} A_d^{d−1−j} B_d (u_{k−d+j} − u_e),
// with the d commands already sent but not yet acting (oldest first; u_e at reset,
// the previous command at a take-over), A_d, B_d the discrete model at the loop
// period. For a linear plant that makes the delayed loop's response the undelayed
// one's, d periods later. The estimator is then updated with the command acting now.
// Units: the model's (SI):
// x as the plant state, u [N·m], r the referenced outputs' units (rad).
#pragma once

#include <Eigen/Dense>
#include <memory>
#include <string>
#include <vector>

#include "control/controller.h"
#include "control/estimator.h"

namespace flexlab {

struct StateFeedbackParams {
  std::string name = "lqr";
  Eigen::MatrixXd K;          // m×n gain, u = −K Δx
  Eigen::VectorXd x_e, u_e;   // operating point (n, m)
  Eigen::VectorXd r_e;        // reference at the operating point (nr)
  Eigen::MatrixXd Nx, Nu;     // n×nr, m×nr: reference → set-point state / input
  Eigen::VectorXd u_min, u_max;  // absolute command limits (m); empty = none
  std::shared_ptr<Estimator> estimator{};  // empty: y is the full state
  int input_delay = 0;        // d: periods between a command and its action (0 … 100)
  Eigen::MatrixXd A_d, B_d;   // n×n, n×m discrete model at the loop period (required when d ≥ 1)
};

class StateFeedbackController final : public Controller {
 public:
  /// Validates shapes, finiteness and u_min < u_max (std::invalid_argument naming the field).
  explicit StateFeedbackController(StateFeedbackParams p);

  std::string name() const override { return p_.name; }
  int num_actuators() const override { return static_cast<int>(p_.K.rows()); }
  void reset(double t0) override;
  /// Seeds the estimator (if any) with the first n entries of x_hat_prev.
  void take_over(double t, const Eigen::VectorXd& u_prev, const Eigen::VectorXd& x_hat_prev) override;
  const Eigen::VectorXd& state_estimate() const override;
  /// No heap allocation (the estimator's own update aside: DiscreteKalmanFilter and
  /// KalmanObserver allocate nothing).
  const Eigen::VectorXd& update(double t, const Eigen::VectorXd& y,
                                const Eigen::VectorXd& reference) override;
  /// u = −K y for a full state measured without delay (y = x); with an estimator that
  /// is a linear filter (Estimator::linear_filter) the LQG's compensator; empty with an
  /// input delay (not provided yet).
  std::optional<StateSpace> linear_law(double Ts, int num_measurements) const override;
  std::vector<std::string> signal_labels() const override { return {p_.name + ".saturated"}; }
  const Eigen::VectorXd& signals() const override {
    signals_[0] = saturated_;
    return signals_;
  }

  const StateFeedbackParams& params() const { return p_; }

 private:
  void fill_pending(const Eigen::VectorXd& u);

  StateFeedbackParams p_;
  Eigen::VectorXd dx_, u_, acting_;
  Eigen::MatrixXd pending_;  // m × d: commands sent, not yet acting; column (head_ + j) % d is the j-th oldest
  Eigen::VectorXd du_, step_;  // prediction work space
  Eigen::VectorXd rt_, ref_u_, fb_u_, raw_;  // r − r_e, Nu r̃, K Δx, u before the clamp
  mutable Eigen::VectorXd signals_ = Eigen::VectorXd::Zero(1);
  int head_ = 0;
  double saturated_ = 0;
};

}  // namespace flexlab
