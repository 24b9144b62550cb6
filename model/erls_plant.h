// ErlsPlant: the nonlinear ERLS mechanism (erls_dynamics.h) integrated by CVODE
// (stiff BDF, Newton, direct linear solver), behind the Plant contract. Inputs
// are held (zero-order hold) between set_input() calls.
// State x = [u̇, q̇, u, q] in SI units; labels "du7" … "dq", "u7" … "q".
//
// Speed: a one-joint mechanism (the L-shape) is evaluated in the frame turning
// with the joint (erls_rotating_frame.h: constant operators, analytic
// Jacobian); any other through the general model with difference quotients.
// Either way the Newton systems use the second-order structure (p' = v) and
// are solved at half size (second_order_linear_solver.h).
#pragma once

#include <memory>

#include "model/erls_dynamics.h"
#include "model/erls_rotating_frame.h"
#include "model/mechanism.h"
#include "model/ode_cvode.h"
#include "model/plant.h"

namespace flexlab {

// Defaults: BDF of order ≤ 2. Orders 3…5 are not A-stable, and the mechanism's
// elastic modes are very lightly damped (ζ ≈ 1e-5 … 1e-2 with the thesis's
// Rayleigh coefficients), so their eigenvalues lie near the imaginary axis where
// BDF3…5 are unstable: CVODE then holds the step near 7 µs whatever the
// tolerance (measured: ~140 steps per ms while the arm swings, against ~15 for
// BDF2). The velocity tolerance decides how much high-frequency ringing is
// followed: 1e-4 m/s is a 1e-9 m vibration at 1e5 rad/s.
struct ErlsPlantOptions {
  double rtol = 1e-6;
  double atol_position = 1e-8;   // on u [m, rad] and q [rad]
  double atol_velocity = 1e-4;   // on u̇ and q̇ [m/s, rad/s]
  double max_step = 0.0;         // [s], 0 = no limit
  int max_order = 2;             // BDF order 1..5
  bool stability_limit_detection = false;
  bool reset_on_input_change = true;  // restart the BDF at an input jump
  double atol_joint_position = 0.0;   // on q [rad]; 0 = atol_position
  double atol_joint_velocity = 0.0;   // on q̇ [rad/s]; 0 = atol_velocity
  // > 0: the elastic rotations and their rates get atol_position / rotation_length [rad]
  // and atol_velocity / rotation_length [rad/s] (a section turned by θ moves its
  // edge by θ · half its width); 0: the same numbers as the translations.
  double rotation_length = 0.0;       // [m]
  bool rotating_frame = true;         // turning-frame evaluation when the mechanism allows it
  bool second_order_newton = true;    // half-size Newton systems (else CVODE's dense 2n × 2n)
  int max_steps_between_jacobians = 0;  // 0 = CVODE's default (51)
  double input_change_step = 0.0;     // > 0 (and no reset): first step after an input change [s]
};

class ErlsPlant : public Plant {
 public:
  ErlsPlant(Mechanism m, ErlsPlantOptions opt = {});
  int num_states() const override { return 2 * mech_.num_coords(); }
  int num_actuators() const override { return mech_.num_joints(); }
  std::vector<std::string> state_labels() const override { return mech_.state_labels(); }
  void reset(double t0, const Eigen::VectorXd& x0) override;
  void set_input(const Eigen::VectorXd& torque, const std::vector<NodalLoad>& loads) override;
  void advance_to(double t) override;
  double time() const override { return ode_->time(); }
  const Eigen::VectorXd& state() const override { return ode_->state(); }

  const Mechanism& mechanism() const { return mech_; }
  OdeStats solver_stats() const { return ode_->stats(); }
  /// True when the turning-frame form is in use.
  bool uses_rotating_frame() const { return rf_ != nullptr; }

 private:
  Mechanism mech_;
  ErlsInput input_;
  ErlsWorkspace ws_;
  ErlsPlantOptions opt_;
  std::unique_ptr<RotatingFrameModel> rf_;
  std::unique_ptr<RotatingFrameWorkspace> rws_;
  std::unique_ptr<CvodeIntegrator> ode_;
};

}  // namespace flexlab
