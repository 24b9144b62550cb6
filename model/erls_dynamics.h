// Coupled ERLS dynamics of a flexible mechanism (thesis eqs. 2-20…2-23).
//
// Coordinates: free elastic DOFs u (global frame, [m] and [rad]) and joint
// angles q [rad]. State x = [u̇, q̇, u, q]. The equations of motion are
//   M(q, u) [ü; q̈] = r(x, τ, f)
// where the u rows are Σ_i L_iᵀ(…) and the q rows Σ_i S_iᵀ(…) of the element
// inertia, gyroscopic (M_G1, M_G2), centripetal (M_C1, M_C2, M_C3), Rayleigh
// damping (α M + β K on u̇), elastic and gravity terms; τ are joint torques
// [N·m] and f external nodal loads. The part of M_C1 and M_C3 proportional to
// the angular acceleration is moved to the left, into M, so M carries small
// u-dependent, non-symmetric terms. Every element is evaluated in its own
// frame: X_global = Tᵀ X_local T with T = blockdiag(Rᵀ), R = R_body R0.
#pragma once

#include <Eigen/Dense>
#include <vector>

#include "model/erls_kinematics.h"
#include "model/mechanism.h"
#include "model/plant.h"

namespace flexlab {

/// Inputs of the mechanism: joint torques [N·m] and external nodal loads.
struct ErlsInput {
  Eigen::VectorXd torque;
  std::vector<NodalLoad> loads;
};

/// Preallocated storage for one evaluation (no allocation per call).
struct ErlsWorkspace {
  explicit ErlsWorkspace(const Mechanism& m);
  ErlsKinematics kin;
  Eigen::VectorXd q, qd, u, ud;
  Eigen::MatrixXd M;  // num_coords × num_coords
  Eigen::VectorXd r;  // num_coords
  Eigen::MatrixXd S;  // 12 × nq, element sensitivity
  Eigen::MatrixXd S6; // 6 × nq, node sensitivity
  Eigen::MatrixXd C;  // 12 × nq, angular-acceleration coupling of M_C1/M_C3
  Eigen::MatrixXd MS; // 12 × nq, M_i S_i + C_i
  Eigen::MatrixXd SM; // nq × 12, S_iᵀ M_i
  Eigen::MatrixXd dS; // 6 × nq scratch
  Eigen::VectorXd acc; // num_coords, [ü; q̈]
  Eigen::PartialPivLU<Eigen::MatrixXd> lu;
};

/// Checks the input's sizes, finiteness and node numbers (1-based); throws
/// std::invalid_argument naming the field ("loads[0].node: no node 9").
void validate_erls_input(const Mechanism& m, const ErlsInput& in);

/// Assembles M(x) and r(x, in) into ws.M, ws.r.
void erls_mass_and_force(const Mechanism& m, const Eigen::VectorXd& x, const ErlsInput& in,
                         ErlsWorkspace& ws);

/// ẋ = [M⁻¹ r; x_vel]. xdot must have size 2·num_coords.
void erls_state_derivative(const Mechanism& m, const Eigen::VectorXd& x, const ErlsInput& in,
                           ErlsWorkspace& ws, Eigen::Ref<Eigen::VectorXd> xdot);

/// Gathers the 12 global elastic DOFs of element e from the free vector v.
Vec12 gather_element(const Mechanism& m, int e, const Eigen::VectorXd& v);

/// Element rotation R = R_body · R0 and T·v (each triple rotated by Rᵀ).
Vec12 to_local(const Eigen::Matrix3d& R, const Vec12& v);
Vec12 to_global(const Eigen::Matrix3d& R, const Vec12& v);
/// Ω̂ v: each of the four triples of v crossed by w.
Vec12 cross_triples(const Eigen::Vector3d& w, const Vec12& v);
/// Tᵀ X T: an element-frame 12×12 matrix in the global frame, block by block.
Mat12 element_to_global(const Eigen::Matrix3d& R, const Mat12& X);

}  // namespace flexlab
