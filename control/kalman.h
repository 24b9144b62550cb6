// Steady-state Kalman observer (thesis §2.5, eqs. 2-34…2-37).
//
// Linear model about an operating point (x_e, u_e, y_e), deviations Δ· = · − ·_e:
//     Δẋ = F Δx + G Δu + Gw w,   Δy = H Δx + v,   E[wwᵀ] = Qn δ, E[vvᵀ] = Rn δ.
// Observer:  Δx̂' = F Δx̂ + G Δu + L (Δy − H Δx̂),   x̂ = x_e + Δx̂,   e = Δx̂ − Δx.
// Gain: L = P Hᵀ Rn⁻¹, P the stabilizing solution of the filter ARE
//     F P + P Fᵀ − P Hᵀ Rn⁻¹ H P + Gw Qn Gwᵀ = 0
// (the dual CARE: P = solve_care(Fᵀ, Hᵀ, Gw Qn Gwᵀ, Rn)); error dynamics ė = (F − LH) e.
//
// Sampling: over one period Ts the input u and the measurement y are held, and the
// observer ODE is integrated exactly (zero-order hold, matrix exponential):
//     exp([F−LH  G  L; 0 0 0; 0 0 0] Ts) = [Φ Γu Γy; 0 I 0; 0 0 I],
//     Δx̂(t+Ts) = Φ Δx̂(t) + Γu Δu + Γy Δy(t).
// Φ = e^{(F−LH)Ts} is stable for every Ts (stiff models are fine; the exponential is
// taken after an exact power-of-two balancing, so entries of 1e10 cost no accuracy).
// Because the measurement is held rather than known over the period, a moving plant
// is tracked with an O(Ts) lag even with a perfect model and a perfect initial
// estimate; a plant at rest (or settled under constant input) is tracked exactly.
// Units: those of the model (SI); Ts in s, L in [x]/[y], P in [x]².
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "control/estimator.h"

namespace flexlab {

struct KalmanGain {
  Eigen::MatrixXd L;                // n×p observer gain
  Eigen::MatrixXd P;                // n×n steady-state error covariance
  Eigen::VectorXcd observer_poles;  // eig(F − LH) [rad/s]
};

/// Steady-state Kalman gain for (F, Gw, H) with process noise intensity Qn (w×w,
/// ≥ 0) and measurement noise intensity Rn (p×p, > 0). Throws std::invalid_argument
/// for bad shapes/values (naming the argument), std::runtime_error if (F, H) is not
/// detectable or the filter ARE has no stabilizing solution.
KalmanGain kalman_gain(const Eigen::MatrixXd& F, const Eigen::MatrixXd& Gw,
                       const Eigen::MatrixXd& H, const Eigen::MatrixXd& Qn,
                       const Eigen::MatrixXd& Rn);

struct KalmanObserverParams {
  Eigen::MatrixXd F;  // n×n
  Eigen::MatrixXd G;  // n×m input matrix
  Eigen::MatrixXd H;  // p×n output matrix
  Eigen::MatrixXd L;  // n×p observer gain (e.g. kalman_gain(...).L)
  Eigen::VectorXd x_e;  // operating-point state (n)
  Eigen::VectorXd u_e;  // operating-point input (m)
  Eigen::VectorXd y_e;  // operating-point output (p)
  double Ts = 0;        // sample period [s]
  std::vector<std::string> state_labels;  // optional, n names; default "x_hat[i]"
};

class KalmanObserver final : public Estimator {
 public:
  /// Validates (std::invalid_argument naming the field: shapes, non-finite entries,
  /// Ts ≤ 0, F − LH not stable) and precomputes Φ, Γu, Γy. Initial estimate x_e, t = 0.
  explicit KalmanObserver(KalmanObserverParams params);

  std::string name() const override { return "kalman"; }
  void reset(double t0, const Eigen::VectorXd& x0_hat) override;
  /// x̂ ← x_e + Φ(x̂ − x_e) + Γu(u − u_e) + Γy(y − y_e). No heap allocation.
  /// Throws std::invalid_argument on wrong sizes or non-finite y / u.
  void update(double t, const Eigen::VectorXd& y, const Eigen::VectorXd& u_applied) override;
  const Eigen::VectorXd& estimate() const override { return x_hat_; }
  std::vector<std::string> labels() const override;

  /// Time [s] the current estimate refers to (t + Ts after update(t, ...)).
  double time() const { return t_; }
  const KalmanObserverParams& params() const { return p_; }
  Eigen::MatrixXd Phi() const;      // e^{(F−LH)Ts}, n×n
  Eigen::MatrixXd Gamma_u() const;  // ∫₀^Ts e^{(F−LH)s} ds G, n×m
  Eigen::MatrixXd Gamma_y() const;  // ∫₀^Ts e^{(F−LH)s} ds L, n×p

 private:
  KalmanObserverParams p_;
  Eigen::Index n_ = 0, m_ = 0, q_ = 0;  // states, inputs, outputs
  Eigen::MatrixXd M_;                   // [Φ Γu Γy], n × (n+m+p)
  Eigen::VectorXd z_;                   // workspace [Δx̂; Δu; Δy]
  Eigen::VectorXd x_hat_;               // absolute estimate
  double t_ = 0;
};

}  // namespace flexlab
