// DiscreteKalmanFilter: the steady-state discrete-time Kalman filter in
// predictor–corrector form, for loops whose period is long against the dynamics
// (100 Hz MPC), where the continuous observer of kalman.h lags by a sample.
//
// Model about an operating point (deviations Δ· = · − ·_e), sampled at Ts:
//     Δx_{k+1} = A Δx_k + B Δu_k + w_k,   Δy_k = C Δx_k + v_k,
//     E[w wᵀ] = Qd,  E[v vᵀ] = Rd.
// Measurement update (filtered(t_k, y_k)):  x̂_{k|k} = x̂_{k|k−1} + M (Δy_k − C Δx̂_{k|k−1}),
// time update (update(t_k, y_k, u_k)):     x̂_{k+1|k} = A x̂_{k|k} + B Δu_k,
// M = P Cᵀ (C P Cᵀ + Rd)⁻¹, P the stabilizing solution of the filter DARE
//     P = A P Aᵀ − A P Cᵀ (C P Cᵀ + Rd)⁻¹ C P Aᵀ + Qd   (solve_dare(Aᵀ, Cᵀ, Qd, Rd)).
// Error dynamics e_{k+1} = (A − A M C) e_k (|λ| < 1). Units: the model's (SI).
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "control/estimator.h"

namespace flexlab {

struct DiscreteKalmanParams {
  Eigen::MatrixXd A, B, C;      // discrete model at Ts (n×n, n×m, p×n)
  Eigen::MatrixXd Qd, Rd;       // process (n×n, ≥ 0) and measurement (p×p, > 0) covariances
  Eigen::VectorXd x_e, u_e, y_e;  // operating point
  double Ts = 0;                // [s]
  std::vector<std::string> state_labels;  // optional
};

class DiscreteKalmanFilter final : public Estimator {
 public:
  /// Validates (std::invalid_argument naming the field) and solves the filter DARE
  /// (std::runtime_error if (A, C) is not detectable or the DARE has no solution).
  explicit DiscreteKalmanFilter(DiscreteKalmanParams p);

  std::string name() const override { return "discrete_kalman"; }
  void reset(double t0, const Eigen::VectorXd& x0_hat) override;
  void update(double t, const Eigen::VectorXd& y, const Eigen::VectorXd& u_applied) override;
  const Eigen::VectorXd& estimate() const override { return x_pred_; }
  const Eigen::VectorXd& filtered(double t, const Eigen::VectorXd& y) override;
  std::vector<std::string> labels() const override;

  const Eigen::MatrixXd& gain() const { return M_; }   // M, n×p
  std::optional<LinearFilter> linear_filter() const override { return LinearFilter{p_.A, p_.B, p_.C, M_, p_.Ts}; }
  const Eigen::MatrixXd& covariance() const { return P_; }

 private:
  DiscreteKalmanParams p_;
  Eigen::MatrixXd M_, P_;
  Eigen::VectorXd x_pred_, x_filt_, innov_, du_;  // filtered() and update() allocate nothing
  double t_filtered_ = -1e300;  // time of the last measurement update
};

}  // namespace flexlab
