// ModalKalmanFilter: the discrete (zero-order-hold exact) Kalman filter at the loop
// period, designed and run on the minimal modal realisation of u → y
// (modal_realization.h) and reported in the plant's own state.
//
// Model about the operating point (deviations), continuous:  ẋ = A x + B (u + w),
// y = C x + v. The modes u does not reach or y does not see are dropped (their DARE
// would have eigenvalues on the unit circle: ζ ≈ 1e-5 modes of a mechanism); on the
// rest, z (x = T z), sampled at Ts with u and the noise held over each period:
//   z_{k+1} = Ad z_k + Bd u_k + w_k,   Qd = Bd Qn/Ts Bdᵀ + ε q̄ Γd Γdᵀ / Ts,
//   Γd = ∫₀^Ts e^{A_r s} ds,   q̄ = mean(diag Qn),   y_k = C_r z_k + v_k,   E[v vᵀ] = Rd.
// ε ≥ 0 (modal_noise) adds independent noise on every modal coordinate (unit-input
// scaled, so the same relative disturbance for each mode) for modelling error.
// The filter itself is discrete_kalman.h's predictor–corrector; estimate() and
// filtered() are x_e + T ẑ. Units: the model's (SI); Qn [input² · s], Rd [output²].
#pragma once

#include <Eigen/Dense>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "control/discrete_kalman.h"
#include "control/estimator.h"
#include "control/state_space.h"

namespace flexlab {

struct ModalKalmanParams {
  StateSpace model;               // continuous (A, B, C, D = 0) in deviations, n states
  Eigen::MatrixXd Qn;             // m × m input-noise intensity (≥ 0)
  double modal_noise = 0;         // ε ≥ 0
  Eigen::MatrixXd Rd;             // p × p measurement covariance (> 0)
  Eigen::VectorXd x_e, u_e, y_e;  // operating point
  double Ts = 0;                  // loop period [s]
  double tol = 1e-8;              // modal_realization's reach/seen tolerance
  std::vector<std::string> state_labels;  // of x (optional)
};

class ModalKalmanFilter final : public Estimator {
 public:
  /// Validates (std::invalid_argument naming the field: "modal_kalman.Qn" …) and
  /// solves the filter DARE on the reduced model (std::runtime_error if it fails).
  explicit ModalKalmanFilter(ModalKalmanParams p);

  std::string name() const override { return "modal_kalman"; }
  void reset(double t0, const Eigen::VectorXd& x0_hat) override;
  void update(double t, const Eigen::VectorXd& y, const Eigen::VectorXd& u_applied) override;
  const Eigen::VectorXd& estimate() const override { return x_pred_; }
  const Eigen::VectorXd& filtered(double t, const Eigen::VectorXd& y) override;
  std::vector<std::string> labels() const override;
  /// In the plant's coordinates: (T Ad T⁺, T Bd, C, T M), exact on range(T).
  std::optional<LinearFilter> linear_filter() const override;

  int order() const { return static_cast<int>(T_.cols()); }  // r, the kept states
  int dropped_modes() const { return dropped_; }
  const DiscreteKalmanFilter& reduced() const { return *kf_; }

 private:
  ModalKalmanParams p_;
  Eigen::MatrixXd T_, T_inv_;
  int dropped_ = 0;
  std::unique_ptr<DiscreteKalmanFilter> kf_;
  Eigen::VectorXd z0_, x_pred_, x_filt_;  // update() and filtered() allocate nothing
};

}  // namespace flexlab
