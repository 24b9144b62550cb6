// Estimator: the contract for a state estimator run once per sample period.
//
// Discrete-time, predictive: update(t, y, u) takes the measurement y sampled at
// time t and the input u applied (zero-order hold) over [t, t + Ts), and leaves
// estimate() = x̂(t + Ts), the estimate of the state at the next sample. All
// vectors are absolute (not deviations) in the plant's own SI units and state
// layout; labels() names the estimated states for recording and plots.
#pragma once

#include <Eigen/Dense>
#include <optional>
#include <string>
#include <vector>

namespace flexlab {

class Estimator {
 public:
  virtual ~Estimator() = default;
  virtual std::string name() const { return "estimator"; }
  /// Start a run at time t0 [s] with initial estimate x0_hat.
  virtual void reset(double t0, const Eigen::VectorXd& x0_hat) = 0;
  /// Advance the estimate by one sample period using measurement y taken at t [s]
  /// and the input u_applied held over the next period.
  virtual void update(double t, const Eigen::VectorXd& y, const Eigen::VectorXd& u_applied) = 0;
  /// Current estimate (valid at the time of the next sample after update()).
  virtual const Eigen::VectorXd& estimate() const = 0;
  /// The estimate of x(t) that also uses the measurement y taken at t (a "current"
  /// estimator's measurement update). A controller calls filtered(t, y), computes its
  /// command u, then update(t, y, u), which then only predicts. Default: an estimator
  /// without a measurement update returns estimate(), ignoring y.
  virtual const Eigen::VectorXd& filtered(double t, const Eigen::VectorXd& y) {
    (void)t;
    (void)y;
    return estimate();
  }
  /// The estimator as a linear predictor–corrector filter about its operating point at
  /// period Ts, where it is one (deviations):
  ///   filtered = x̂ + M (y − C x̂),   x̂⁺ = A · filtered + B u;
  /// empty otherwise (the default). For the loop analysis (Controller::linear_law).
  struct LinearFilter {
    Eigen::MatrixXd A, B, C, M;
    double Ts = 0;
  };
  virtual std::optional<LinearFilter> linear_filter() const { return std::nullopt; }
  /// Names of the estimated states; default "x_hat[0]", "x_hat[1]", ...
  virtual std::vector<std::string> labels() const {
    std::vector<std::string> out;
    const Eigen::Index n = estimate().size();
    out.reserve(static_cast<std::size_t>(n));
    for (Eigen::Index i = 0; i < n; ++i) out.push_back("x_hat[" + std::to_string(i) + "]");
    return out;
  }
};

}  // namespace flexlab
