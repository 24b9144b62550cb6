// CvodeIntegrator: a thin wrapper over SUNDIALS CVODE (v6) for stiff ODEs
// x' = f(t, x): variable-order, variable-step BDF with Newton iterations and a
// dense direct linear solver (analytic Jacobian if given, else CVODE's
// difference quotients). For second-order systems x = [v; p], p' = v
// (OdeOptions::second_order) the Newton systems are solved at half size
// (second_order_linear_solver.h), only the v' rows of J are used (and, without
// an analytic J, computed by difference quotients), and J is kept through
// restarts and error-test failures. Time in [s]; state units are the caller's.
//
// advance_to(t) never steps past t (CVODE stop time), so the caller can change
// inputs between calls. After an input change, continuing keeps step size and
// order, but BDF's history from before the jump makes the new input act about
// half a step late (a first-order error the error test does not see: on the
// L-shape, q drifts by 0.1 rad in 10 s at ~1 step per ms); reset() restarts at
// order 1, exact at the jump but with short steps. Measured (4 states, 1 kHz):
// constant input, continuing is ~2.7x cheaper; input changing every call,
// reset() is ~1.5x cheaper. So reset() when the input changed, continue when
// it did not — or remove the jump by a change of variables (erls_plant.h).
// advance_to() allocates nothing (CVODE's difference-quotient Jacobian does).
#pragma once

#include <Eigen/Dense>
#include <functional>
#include <memory>

#include "model/plant.h"  // DivergenceError

namespace flexlab {

struct OdeOptions {
  double rtol = 1e-6;             // relative tolerance
  double atol = 1e-9;             // scalar absolute tolerance, used when atol_vector is empty
  Eigen::VectorXd atol_vector;    // per-component absolute tolerances (optional, size n)
  double max_step = 0.0;          // largest step [s]; 0 = no limit
  long max_steps = 500000;        // internal steps allowed per advance_to() call
  int max_order = 5;              // BDF order, 1..5
  bool stability_limit_detection = false;  // CVodeSetStabLimDet: lower the order when BDF is unstable for lightly damped modes
  double divergence_bound = 1e8;  // |x|_inf above this on an accepted step is divergence
  // x = [v; p] with p' = v exactly (n even): Newton systems reduced to n/2 unknowns.
  // Only the upper half rows of jac's J are read; the lower ones are [I 0] by definition.
  bool second_order = false;
  int max_steps_between_jacobians = 0;  // CVodeSetJacEvalFrequency; 0 = CVODE's default (51)
  int max_steps_between_setups = 0;     // CVodeSetLSetupFrequency; 0 = CVODE's default (20)
};

/// Writes xdot = f(t, x). May throw; the exception comes back out of advance_to().
using OdeRhs = std::function<void(double t, const Eigen::Ref<const Eigen::VectorXd>& x,
                                  Eigen::Ref<Eigen::VectorXd> xdot)>;
/// Writes J = df/dx (n x n, zeroed on entry). Optional.
using OdeJacobian = std::function<void(double t, const Eigen::Ref<const Eigen::VectorXd>& x,
                                       Eigen::Ref<Eigen::MatrixXd> J)>;

/// y = map(t, x) (n → n), optional: the tolerances then apply to |y| (weights
/// 1/(rtol |y_i| + atol_i)) instead of |x| — for a change of variables, where
/// x is what CVODE integrates and y the state whose accuracy is meant.
using OdeToleranceMap = std::function<void(double t, const Eigen::Ref<const Eigen::VectorXd>& x,
                                           Eigen::Ref<Eigen::VectorXd> y)>;

/// Optional, second-order mode: false when the Jacobian made at x_jac may no
/// longer be reused at x (beyond CVODE's own rules: age in steps, failures).
using OdeJacobianValid = std::function<bool(const Eigen::Ref<const Eigen::VectorXd>& x_jac,
                                            const Eigen::Ref<const Eigen::VectorXd>& x)>;

/// Counters, cumulative since construction (across reset()). rhs_evals counts
/// every call of the RHS, including those for difference-quotient Jacobians.
struct OdeStats {
  long steps = 0;
  long rhs_evals = 0;
  long jac_evals = 0;
  long newton_iters = 0;
  long error_test_fails = 0;
  long nonlinear_conv_fails = 0;
  long linear_setups = 0;  // factorizations of the Newton matrix
};

class CvodeIntegrator {
 public:
  /// n states; starts at t = 0, x = 0. Throws std::invalid_argument on bad
  /// options (naming the field), std::runtime_error if CVODE cannot be set up.
  CvodeIntegrator(int n, OdeRhs rhs, OdeOptions opt = {}, OdeJacobian jac = {}, OdeToleranceMap tol_map = {},
                  OdeJacobianValid jac_valid = {});
  ~CvodeIntegrator();
  CvodeIntegrator(const CvodeIntegrator&) = delete;
  CvodeIntegrator& operator=(const CvodeIntegrator&) = delete;
  CvodeIntegrator(CvodeIntegrator&&) noexcept;  // the moved-from object may only be destroyed or assigned
  CvodeIntegrator& operator=(CvodeIntegrator&&) noexcept;

  /// Full restart at (t0, x0) (CVodeReInit). Throws std::invalid_argument on a
  /// wrong size or a non-finite x0.
  /// initial_step > 0 sets the first step (e.g. last_step() when restarting
  /// after an input jump); 0 lets CVODE estimate it.
  void reset(double t0, const Eigen::VectorXd& x0, double initial_step = 0.0);
  /// Size of the last step taken [s] (0 before the first).
  double last_step() const;
  /// Integrates to exactly t_out (>= time(), else std::invalid_argument). On
  /// failure throws DivergenceError naming the time and the cause (CVODE flag
  /// and message, NaN/Inf from the RHS, divergence_bound exceeded, max_steps,
  /// or an exception from the RHS/Jacobian, which is nested inside it);
  /// time()/state() are then the last accepted step; call reset() to go on.
  void advance_to(double t_out);

  int size() const;
  double time() const;
  const Eigen::VectorXd& state() const;
  OdeStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace flexlab
