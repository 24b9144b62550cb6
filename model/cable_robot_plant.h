// The cable robot as a Plant (model/plant.h), in two fidelities.
//
// Both plants share one state layout, so a rig, its sensors and a controller
// work with either (m cables, 6 + 2m states, SI units):
//   x = [x, y, θ, vx, vy, ω, φ_1 … φ_m, φ̇_1 … φ̇_m]
//   labels "x", "y", "theta", "vx", "vy", "omega", "phi1" …, "dphi1" …
// Inputs: one motor torque τ_i [N·m] per cable (positive winds the cable in);
// the end-effector is node 1: a NodalLoad on node 1 applies force.x, force.y [N]
// and moment.z [N·m] at the disc centre (force.z, moment.x/y act out of the plane
// and are ignored). Any other node is refused (std::invalid_argument naming it).
// End-effector: m p̈ = Σ T_i u_i + F_ext, I θ̈ = Σ rim_side_i r T_i + M_ext
// (the structure matrix at the present pose: [m p̈; I θ̈] = S(p) T + w_ext).
//
// RigidCablePlant — the thesis's model (eq. 7-6 with S(p)): massless, inextensible
// cables and massless drives, so the tension is the motor torque over the pulley
// radius, T_i = max(0, τ_i / r_p) (a cable cannot push: a negative command lets it
// go slack). φ and φ̇ follow the pose (inverse kinematics; φ̇ = Sᵀ v / r_p); in
// reset(x0) they are recomputed from x0's pose, whatever x0 holds there.
//
// ElasticCablePlant — cables as springs, drives with inertia:
//   stretch e_i = ℓ_i(p) − (ℓ_i(home) − r_p φ_i)      [m]
//   T_i = max(0, (EA e_i + c ė_i) / ℓ_free,i) if e_i > 0, else 0
//                                         (slack cables carry nothing, their damper included)
//   J_m φ̈_i = sat(τ_i) − r_p T_i − b_m φ̇_i            (sat: the robot's torque_limit)
// so the encoders (φ) see the stretch the rigid model ignores. cable_rest_state()
// gives the state at rest at a pose with chosen tensions.
//
// Integration: classical Runge–Kutta 4 with steps of at most max_step [s] (the cable
// modes are a few hundred Hz; max_step = 1e-4 s resolves them), exact at each
// advance_to(t). A non-finite state or |x| > 1e6 throws DivergenceError.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "model/cable_robot.h"
#include "model/plant.h"

namespace flexlab {

/// What a plant may differ in from the design model (robustness runs).
struct CablePlantOptions {
  double mass_scale = 1.0;     // the plant's m = robot.mass · mass_scale
  double inertia_scale = 1.0;  // its I = robot.inertia · inertia_scale
  double max_step = 1e-4;      // RK4 step bound [s]
};

/// The state labels of the shared layout.
std::vector<std::string> cable_state_labels(const CableRobot& robot);
/// Their units: m, m, rad, m/s, m/s, rad/s, then rad and rad/s per drum.
std::vector<std::string> cable_state_units(const CableRobot& robot);

/// The elastic plant's state at rest at `pose` with cable tensions T [N] (m entries,
/// ≥ 0): φ_i so that each stretch carries T_i, velocities zero. For the rigid
/// plant the same vector is valid (its φ are then recomputed).
Eigen::VectorXd cable_rest_state(const CableRobot& robot, const Eigen::Vector3d& pose,
                                 const Eigen::VectorXd& tensions);

/// What both plants share: the robot, the state of the common layout, the held inputs.
class CablePlant : public Plant {
 public:
  int num_states() const override { return 6 + 2 * robot_.num_cables(); }
  int num_actuators() const override { return robot_.num_cables(); }
  std::vector<std::string> state_labels() const override { return cable_state_labels(robot_); }
  double time() const override { return t_; }
  const Eigen::VectorXd& state() const override { return x_; }
  /// The cable tensions at the present state [N].
  const Eigen::VectorXd& tensions() const { return T_; }
  const CableRobot& robot() const { return robot_; }

 protected:
  /// Validates the robot and the options (std::invalid_argument naming the field),
  /// starts at rest at home.
  CablePlant(CableRobot robot, CablePlantOptions options);
  CableRobot robot_;
  CablePlantOptions opt_;
  double t_ = 0;
  Eigen::VectorXd x_, tau_, T_;
  Eigen::Vector3d w_ext_ = Eigen::Vector3d::Zero();
  // Workspace (sized once: advance_to does not allocate).
  double mass_ = 0, inertia_ = 0;  // the plant's m, I
  Eigen::VectorXd length_home_;    // ℓ(home) [m]
  CableGeometry geom_;
};

class RigidCablePlant final : public CablePlant {
 public:
  RigidCablePlant(CableRobot robot, CablePlantOptions options = {});
  void reset(double t0, const Eigen::VectorXd& x0) override;
  void set_input(const Eigen::VectorXd& actuator_torque, const std::vector<NodalLoad>& loads) override;
  void advance_to(double t) override;

 private:
  using Vector6d = Eigen::Matrix<double, 6, 1>;
  // d/dt [p; v] at [p; v] (the tensions T held).
  Vector6d derivative(const Vector6d& y);
  // φ, φ̇ of x_ from its pose and velocity.
  void update_motor_angles();
  // x_ = [y; φ, φ̇ of y] after a failed step (φ kept if y has no geometry).
  void keep_last_step(const Vector6d& y);
};

class ElasticCablePlant final : public CablePlant {
 public:
  ElasticCablePlant(CableRobot robot, CablePlantOptions options = {});
  void reset(double t0, const Eigen::VectorXd& x0) override;
  void set_input(const Eigen::VectorXd& actuator_torque, const std::vector<NodalLoad>& loads) override;
  void advance_to(double t) override;

 private:
  Eigen::VectorXd tau_sat_;  // sat(τ) [N·m]
  Eigen::VectorXd k1_, k2_, k3_, k4_, y_, T_stage_;
  // ẋ at x into xdot, the tensions there into T.
  void derivative(const Eigen::VectorXd& x, Eigen::VectorXd& xdot, Eigen::VectorXd& T);
  // T_ at x_ after a failed step (kept if x_ has no geometry).
  void update_tensions_quietly();
};

}  // namespace flexlab
