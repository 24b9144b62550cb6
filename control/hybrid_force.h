// HybridForceController: hybrid position/force control of a one-joint arm (thesis
// §6.3, eq. 6-7). An inner position controller (any Controller: PID, LQR …) tracks
// a reference shifted by the estimated tip force:
//   f̂        ForceEstimator (control/force_estimator.h) from the joint angle (and an
//            accelerometer if there is one), the inner controller's previous command
//            and the gravity torque τ_g(q) = a cos q + b sin q (exact for a rigid
//            body about a fixed axis; a = τ_g(0), b = τ_g(π/2));
//   f_d      f̂ through a dead-band: 0 for |f̂| ≤ band, else f̂ ∓ band (no creep on noise);
//   Δ̇        = Θ f_d, clamped to |Δ̇| ≤ rate_limit                   (eq. 6-7)
//   r_inner  = r + Δ on the joint-angle entry of the reference; the inner
//            controller's command is the output (its own torque limits apply).
// A positive tangential force is one that pushes towards increasing q, so the arm
// yields: −2 N for 1 s with Θ = 5 deg/(N·s) moves it by −10°.
// Signals: force.raw, force.estimate [N], hybrid.delta [rad].
// Units: Θ rad/(N·s), band N, rate_limit rad/s, angles rad, torques N·m.
#pragma once

#include <memory>

#include "control/controller.h"
#include "control/force_estimator.h"

namespace flexlab {

struct HybridForceParams {
  ForceEstimatorParams estimator;
  double theta = 5.0 * 3.14159265358979323846 / 180.0;  // Θ [rad/(N·s)] (5 deg/(N·s))
  double band = 0.0;                                    // dead-band [N]
  double rate_limit = 1.0;                              // |Δ̇| max [rad/s]
  double gravity_cos = 0.0, gravity_sin = 0.0;          // a, b of τ_g(q) [N·m]
  int q_index = 0;                                      // joint angle in the measurements
  int acc_index = -1;                                   // accelerometer in the measurements (−1: none)
  int reference_index = 0;                              // joint-angle entry of the reference
};

class HybridForceController : public Controller {
 public:
  /// std::invalid_argument naming the field ("theta", "band", "rate_limit",
  /// "estimator.J" …, "acc_index" when the estimator wants an accelerometer).
  HybridForceController(std::shared_ptr<Controller> inner, const HybridForceParams& p);

  std::string name() const override { return "hybrid(" + inner_->name() + ")"; }
  int num_actuators() const override { return inner_->num_actuators(); }
  void reset(double t0) override;
  /// The inner controller's command (no allocation of its own).
  const Eigen::VectorXd& update(double t, const Eigen::VectorXd& y, const Eigen::VectorXd& reference) override;
  void take_over(double t, const Eigen::VectorXd& u_prev, const Eigen::VectorXd& x_hat_prev) override;
  const Eigen::VectorXd& state_estimate() const override { return inner_->state_estimate(); }
  std::vector<std::string> signal_labels() const override;
  /// Its own signals, before the inner controller's: force.raw, force.estimate [N], hybrid.delta.
  static std::vector<std::string> own_signal_names();
  const Eigen::VectorXd& signals() const override;

  double delta() const { return delta_; }
  const ForceEstimator& estimator() const { return est_; }

 private:
  std::shared_ptr<Controller> inner_;
  HybridForceParams p_;
  ForceEstimator est_;
  double delta_ = 0, tau_prev_ = 0;
  Eigen::VectorXd ref_;  // scratch: the shifted reference
  mutable Eigen::VectorXd signals_;  // signals()'s values (sized on first use)
};

}  // namespace flexlab
