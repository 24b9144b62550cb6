// CableRobot: a planar cable-driven parallel robot (the Feriba-3, thesis ch. 7) as
// plain data, and its kinematics.
//
// The end-effector is a disc of radius r with pose p = (x, y, θ) in the frame
// (x, y [m] in the horizontal plane, θ [rad] counter-clockwise; the disc floats on
// air, so no gravity and no friction act in the plane). Cable i is fixed to the
// disc's rim, wraps part of the rim, leaves it tangentially, runs straight to
// pulley i (centre c_i, radius r_p, on the frame), wraps part of the pulley and is
// spooled on it by motor i. The cable leaves the rim on the side rim_side_i = ±1,
// which makes its moment about the disc centre rim_side_i · r · T_i (eq. 7-3:
// +r, −r, +r, −r); it leaves the pulley on the same side (an external common
// tangent), so with r_p = r the cable is parallel to c_i − p, as the thesis notes.
//
// Cable length ℓ_i(p) = straight part + r·(rim wrap angle) + r_p·(pulley wrap angle,
// from the tangent point to the pulley's fixed reference ray), constant + a term in θ.
// Virtual work makes the structure matrix the negative transposed length Jacobian:
//     S(p) = −(∂ℓ/∂p)ᵀ   (3 × m),  column i = [u_i; rim_side_i · r],
// u_i the unit vector from the rim tangent point towards the pulley (cos η_i, sin η_i).
// Motor angle φ_i [rad], positive winding the cable in: the unstretched length
// between spool and rim is ℓ_i = ℓ_i(home) − r_p φ_i (φ = 0 at the home pose).
#pragma once

#include <Eigen/Dense>
#include <nlohmann/json_fwd.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace flexlab {

struct CableRobot {
  std::string name;
  std::string description;
  double mass = 0.1;             // end-effector m [kg]
  double inertia = 4.5e-5;       // end-effector I about its centre [kg·m²]
  double radius = 0.03;          // rim radius r [m]
  double pulley_radius = 0.03;   // r_p [m]
  std::vector<Eigen::Vector2d> pulleys;  // pulley centres c_i in the frame [m]
  std::vector<int> rim_side;     // ±1 per cable: the sign of its moment arm
  Eigen::Vector2d frame_min{-0.4, -0.4}, frame_max{0.4, 0.4};  // the frame's inner edges [m]
  Eigen::Vector3d home{0, 0, 0};         // home pose (x, y, θ): φ = 0 there
  // The elastic-cable plant (cable_robot_plant.h):
  double cable_EA = 5000;        // axial stiffness E·A [N]: a cable of free length ℓ has k = EA/ℓ
  double cable_damping = 2.0;    // c [N·s]: damping force c·ė/ℓ for stretch rate ė
  double motor_inertia = 2e-6;   // rotor + pulley about the motor axis [kg·m²]
  double motor_damping = 1e-5;   // viscous friction [N·m·s/rad]
  double torque_limit = 0.105;   // per motor [N·m] (3.5 N at the pulley rim)
  // Cable tension limits for the tension calculation [N] (thesis: 0.5 and 3.5).
  double tension_min = 0.5, tension_max = 3.5;

  int num_cables() const { return static_cast<int>(pulleys.size()); }
};

/// Parses config/robots/*.json; throws std::invalid_argument naming the field
/// ("robot.pulleys[2]: expected 2 numbers"). Needs ≥ 3 cables, positive m, I, r, r_p,
/// rim_side entries ±1 (one per pulley), pulleys outside the disc at home.
CableRobot cable_robot_from_json(const nlohmann::json& j, const std::string& path = "robot");
/// cable_robot_from_json of a file.
CableRobot load_cable_robot(const std::string& file);

/// Thrown when a pose or a set of cable lengths has no valid configuration
/// (a pulley inside the disc, forward kinematics not converging, a pose outside the frame).
struct CableKinematicsError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// The cables at one pose.
struct CableGeometry {
  Eigen::Matrix2Xd rim_point;     // where cable i leaves the rim (frame) [m]
  Eigen::Matrix2Xd pulley_point;  // where it leaves the pulley [m]
  Eigen::Matrix2Xd direction;     // u_i: unit, rim → pulley
  Eigen::VectorXd free_length;    // straight part |pulley_point − rim_point| [m]
  Eigen::VectorXd length;         // ℓ_i(p): straight part + both wraps [m]
  Eigen::MatrixXd S;              // structure matrix, 3 × m (eq. 7-3)
};

/// Throws CableKinematicsError if a pulley overlaps the disc.
CableGeometry cable_geometry(const CableRobot& robot, const Eigen::Vector3d& pose);
/// The same into `out`: no allocation once out has the robot's sizes (the plants' form).
void cable_geometry(const CableRobot& robot, const Eigen::Vector3d& pose, CableGeometry& out);
Eigen::VectorXd cable_lengths(const CableRobot& robot, const Eigen::Vector3d& pose);
Eigen::MatrixXd structure_matrix(const CableRobot& robot, const Eigen::Vector3d& pose);

/// Inverse kinematics to the encoders: φ_i = (ℓ_i(home) − ℓ_i(p)) / r_p [rad].
Eigen::VectorXd motor_angles(const CableRobot& robot, const Eigen::Vector3d& pose);

struct ForwardKinematics {
  Eigen::Vector3d pose = Eigen::Vector3d::Zero();
  double residual = 0;  // ‖ℓ(pose) − ℓ_measured‖₂ [m]
  int iterations = 0;
};
/// The pose whose motor angles are φ (least squares over the m cables), by
/// Gauss–Newton from `guess` (the last pose; home if none) with ℓ's Jacobian −Sᵀ.
/// Converges to 1e-12 m (1e-10 m when the lengths leave a residual above 1e-9 m: no
/// pose has them exactly); throws CableKinematicsError when it does not within
/// 50 iterations, when the residual stays above `max_residual` [m] (lengths no pose
/// has), or when the pose leaves the frame.
/// skip_cable ≥ 0 leaves that cable out (a slack cable's length says nothing of the pose).
ForwardKinematics forward_kinematics(const CableRobot& robot, const Eigen::VectorXd& phi,
                                     const Eigen::Vector3d& guess, double max_residual = 1e-6,
                                     int skip_cable = -1);

/// True when the disc lies inside the frame at this pose.
bool inside_frame(const CableRobot& robot, const Eigen::Vector3d& pose);

}  // namespace flexlab
