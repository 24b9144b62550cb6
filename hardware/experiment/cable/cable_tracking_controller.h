// CableTrackingController: trajectory tracking of a planar cable robot (thesis
// ch. 7, Fig. 7.2) — forward kinematics from the motor encoders, a pose and velocity
// estimate, inverse-dynamics feed-forward plus LQR feedback on the wrench, then the
// cable tension calculation, and the motor torques that make those tensions.
//
// Each period, with reference r = [p_ref (3), v_ref (3), a_ref (3)] (planar_trajectory.h)
// and measurement y (the encoder angles φ at `encoder_index`, [rad]):
//   p      = forward_kinematics(φ)                       (the design robot's geometry; with
//            stretch_compensation on the lengths stretched by the last tensions, T ℓ / EA)
//   x̂      = [p̂; v̂]: the pose and velocity estimate      ("kalman": a steady-state
//            discrete Kalman filter on the model 7-6 driven by the wrench S T the last
//            tensions made; "difference": p and its backward difference)
//   F      = M a_ref − K (x̂ − [p_ref; v_ref])              (M = diag(m, m, I), K 3 × 6)
//   T      = CTC(S(p̂), F)                                  (control/cable_tension.h)
//   τ_i    = r_p clamp(T_i, t_min, t_max)                  [N·m]
// Open loop (feedback = false): F = M a_ref and S at the reference pose — the
// feed-forward alone, the thesis's comparison.
// An infeasible wrench is not hidden: the period is flagged (ctrl.feasible = 0,
// ctrl.margin < 0, ctrl.T* the tension calculation's least violation) and the tensions
// sent are those clamped to [t_min, t_max] — a cable cannot push, nor be pulled beyond
// its drive — so the estimator is driven by the wrench S T_sent they really make. When the lengths fit no pose (a slack cable, spooled longer than
// the pose makes it: a pull stronger than the tensions), the pose comes from the other
// cables, leaving out the one that fits best (ctrl.slack_cable, 1-based); when none
// does, CableKinematicsError ends the run with its message.
// Recorded signals (ctrl.*): p_hat x/y/theta, v_hat vx/vy/omega, F Fx/Fy/M, T1…Tm,
// lambda, margin, feasible, fk_residual, slack_cable.
#pragma once

#include <Eigen/Dense>
#include <memory>
#include <string>
#include <vector>

#include "control/cable_tension.h"
#include "control/controller.h"
#include "control/discrete_kalman.h"
#include "model/cable_robot.h"

namespace flexlab {

/// The continuous model 7-6: ẋ = A x + B F, x = [p; v] (6), F = [Fx, Fy, M].
void cable_rigid_model(const CableRobot& robot, Eigen::MatrixXd& A, Eigen::MatrixXd& B);
/// LQR 7-9 … 7-12 on that model: K (3 × 6) for Q = diag(q) (6) and L = diag(l) (3);
/// with Ts > 0 the discrete LQR of the model sampled (ZOH) at Ts, same Q and L per
/// sample. std::invalid_argument naming "Q"/"L" for a wrong size, a negative or
/// non-finite entry (L > 0).
Eigen::MatrixXd cable_lqr_gain(const CableRobot& robot, const Eigen::VectorXd& q, const Eigen::VectorXd& l,
                               double Ts = 0);
/// True when u = −K x stabilises the model 7-6 sampled (ZOH) at Ts: a continuous gain
/// whose fast poles the period cannot follow is refused with this.
bool cable_sampled_loop_stable(const CableRobot& robot, const Eigen::MatrixXd& K, double Ts);

struct CableTrackingParams {
  CableRobot robot;                  // the design model (the plant may differ)
  bool feedback = true;              // false: feed-forward only (open loop)
  Eigen::MatrixXd K;                 // 3 × 6 (feedback)
  TensionLimits limits{};
  TensionMethod method = TensionMethod::closed_form;
  double Ts = 0.001;                 // [s]
  std::vector<int> encoder_index;    // y entries of φ_1 … φ_m
  bool kalman = true;                // false: backward differences
  double accel_std = 2.0;            // Kalman: white acceleration noise [m/s²] (θ: / r [rad/s²])
  Eigen::Vector3d pose_std{2e-5, 2e-5, 1e-3};  // Kalman: pose measurement noise [m, m, rad]
  double max_fk_residual = 1e-3;     // [m] lengths further from any pose are a fault
  bool stretch_compensation = false; // FK on the lengths the last tensions stretch the
                                     // cables to (T ℓ / EA of the design robot)
};

class CableTrackingController final : public Controller {
 public:
  /// std::invalid_argument naming the field for a wrong K, encoder count, Ts.
  explicit CableTrackingController(CableTrackingParams p);
  std::string name() const override { return p_.feedback ? "cable_lqr" : "cable_feedforward"; }
  int num_actuators() const override { return p_.robot.num_cables(); }
  void reset(double t0) override;
  /// Continues the estimate of the controller it replaces (x_hat_prev = [p̂; v̂], 6
  /// entries; otherwise as reset, the estimate then starting at the next measured pose).
  void take_over(double t, const Eigen::VectorXd& u_prev, const Eigen::VectorXd& x_hat_prev) override;
  const Eigen::VectorXd& update(double t, const Eigen::VectorXd& y, const Eigen::VectorXd& r) override;
  /// [p̂; v̂] predicted for the next period.
  const Eigen::VectorXd& state_estimate() const override { return x_next_; }
  std::vector<std::string> signal_labels() const override;
  const Eigen::VectorXd& signals() const override;
  const CableTrackingParams& params() const { return p_; }

 private:
  CableTrackingParams p_;
  std::unique_ptr<DiscreteKalmanFilter> kf_;
  Eigen::Vector3d pose_, pose_prev_;
  bool have_prev_ = false;
  Eigen::VectorXd phi_, x_hat_, x_next_, err_, F_, F_made_, T_sent_, tau_, meas_;
  mutable Eigen::VectorXd sig_;  // signals(): refreshed by the call
  Eigen::MatrixXd S_;
  CableTensions ct_;
  Eigen::VectorXd home_lengths_;  // ℓ(home): φ = 0 there
  double fk_residual_ = 0;
  int slack_cable_ = 0;           // the cable left out of this period's FK (1-based), 0: none
};

}  // namespace flexlab
