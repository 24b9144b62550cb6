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
//
// Torque steps. A held torque that changes every period is a kink of the
// solution; a BDF that steps across it with its old history applies the new
// torque about half a step late, which makes q drift (measured: 0.1 rad in
// 10 s of the benchmark swing with ~1 step per ms). Restarting CVODE at every
// change avoids that but costs ~10 steps per ms (order 1, small steps). Instead
// CVODE integrates z = x − [0; c(t); 0; 0]: w = q̇ − c(t) in place of q̇, with
// c = J⁻¹ s, s(t) = ∫ τ dt since the last restart (J the joint inertia M_qq at
// reset()). The rigid-body part of each torque step moves into the known c(t),
// so what CVODE integrates has no jump along the rigid motion (only the
// elastic part of the step is left), and the drift goes (measured: 2e-5 rad
// over the same 10 s); c is piecewise linear, which BDF2 integrates exactly.
// Only a change of variables: state() is x = z + [0; c; 0; 0], and the
// tolerances apply to x. When |c| passes 100 rad/s (a torque held for long)
// CVODE restarts from x with s = 0, so z never loses digits to c.
//
// Newton: x turns with q, and so does the Jacobian in the global frame; it is
// renewed when q has moved by more than jacobian_max_rotation since it was
// made (a stale one rotated by ~0.03 rad stops the Newton iteration from
// converging), and the Newton matrix at least every 5 steps.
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
// followed: 1e-4 m/s is a 1e-9 m vibration at 1e5 rad/s. With a torque held
// for 1 ms periods CVODE takes about one step per period whatever rtol (the
// step is capped by the period), so rtol = 1e-8 costs nothing there and keeps
// q within 2e-5 rad of a tight reference over the 10 s benchmark swing
// (1e-6: 2e-3 rad); u19's error, ~2e-6 m of a 3e-4 m swing, is BDF2 at 1 ms.
struct ErlsPlantOptions {
  double rtol = 1e-8;
  double atol_position = 1e-8;   // on u [m, rad] and q [rad]
  double atol_velocity = 1e-4;   // on u̇ and q̇ [m/s, rad/s]
  double max_step = 0.0;         // [s], 0 = no limit
  int max_order = 2;             // BDF order 1..5
  bool stability_limit_detection = false;
  // Restart CVODE at an input change the torque compensation does not absorb
  // (nodal loads; every change when input_compensation is off).
  bool reset_on_input_change = true;
  double atol_joint_position = 0.0;   // on q [rad]; 0 = atol_position
  double atol_joint_velocity = 0.0;   // on q̇ [rad/s]; 0 = atol_velocity
  bool rotating_frame = true;         // turning-frame evaluation when the mechanism allows it
  bool second_order_newton = true;    // half-size Newton systems (else CVODE's dense 2n × 2n)
  int max_steps_between_jacobians = 0;  // 0 = CVODE's default (51)
  bool input_compensation = true;     // torque steps through c(t) (see above), no restart
  double jacobian_max_rotation = 0.01;  // [rad], see above; 0 = CVODE's rules only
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
  const Eigen::VectorXd& state() const override { return x_; }

  const Mechanism& mechanism() const { return mech_; }
  OdeStats solver_stats() const { return ode_->stats(); }
  /// True when the turning-frame form is in use.
  bool uses_rotating_frame() const { return rf_ != nullptr; }

 private:
  // s(t) and c(t) = J⁻¹ s(t) into s_, c_ (t within the current hold).
  void compensation_at(double t);
  // x = z + [0; c(t); 0; 0] into out.
  void physical_state(double t, const Eigen::Ref<const Eigen::VectorXd>& z, Eigen::Ref<Eigen::VectorXd> out);

  Mechanism mech_;
  ErlsInput input_;
  ErlsWorkspace ws_;
  ErlsPlantOptions opt_;
  std::unique_ptr<RotatingFrameModel> rf_;
  std::unique_ptr<RotatingFrameWorkspace> rws_;
  // Restarts CVODE at time() from state() (z = x, s = 0), step size kept.
  void restart();

  // Torque compensation: s(t) = s_k + τ (t − t_k) since the last torque change t_k.
  Eigen::MatrixXd J_inv_;  // nq × nq [1/(kg·m²)]
  Eigen::VectorXd s_k_;    // [N·m·s] at t_k
  double t_k_ = 0.0;
  Eigen::VectorXd s_, c_;  // scratch: s(t) [N·m·s], c(t) [rad/s]
  Eigen::VectorXd xs_;     // scratch physical state inside the RHS
  Eigen::VectorXd x_;      // physical state at time()
  std::unique_ptr<CvodeIntegrator> ode_;
};

}  // namespace flexlab
