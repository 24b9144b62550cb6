// Kinematics of the equivalent rigid-link system (ERLS): where every body, joint
// axis and node of the rigid chain is at joint angles q, how fast it turns, and
// the sensitivity S(q) = ∂r/∂q of the nodal ERLS coordinates (thesis eq. 2-7).
//
// For a node at x on body b, column k of S (k in b's chain) is
//   [a_k × (x − p_k); a_k]   (translation [m/rad]; rotation [rad/rad]),
// with a_k, p_k the current axis and a point of joint k. ∂S/∂q_j follows from
// ∂a_k/∂q_j = a_j × a_k (j upstream of k) and ∂x/∂q_j = a_j × (x − p_j).
#pragma once

#include <Eigen/Dense>
#include <vector>

#include "model/mechanism.h"

namespace flexlab {

struct BodyMotion {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // rotation from q = 0
  Eigen::Vector3d t = Eigen::Vector3d::Zero();      // x = R x0 + t
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();  // angular velocity [rad/s]
  Eigen::Vector3d alpha_qd = Eigen::Vector3d::Zero();  // angular acceleration at q̈ = 0 [rad/s²]
};

struct ErlsKinematics {
  std::vector<BodyMotion> bodies;
  std::vector<Eigen::Vector3d> axis;   // joint axes now (unit)
  std::vector<Eigen::Vector3d> point;  // points on the joint axes now [m]
};

/// Poses and rates of all bodies for joint angles q [rad] and rates qd [rad/s].
void erls_kinematics(const Mechanism& m, const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                     ErlsKinematics& out);

/// ERLS position of node n if it rides on body b.
Eigen::Vector3d erls_node_position(const Mechanism& m, const ErlsKinematics& k, int node, int body);

/// S rows (6 × nq) of node n riding on body b.
void node_sensitivity(const Mechanism& m, const ErlsKinematics& k, int node, int body,
                      Eigen::Ref<Eigen::MatrixXd> S);

/// ∂S/∂q_j (6 × nq) of node n riding on body b.
void node_sensitivity_dq(const Mechanism& m, const ErlsKinematics& k, int node, int body, int j,
                         Eigen::Ref<Eigen::MatrixXd> dS);

/// Ṡ q̇ (6) of node n riding on body b: the ERLS nodal acceleration at q̈ = 0.
/// `scratch` is a 6 × nq work matrix (no allocation when sized right).
Eigen::Matrix<double, 6, 1> node_sensitivity_rate_times_qd(const Mechanism& m,
                                                           const ErlsKinematics& k, int node,
                                                           int body, const Eigen::VectorXd& qd,
                                                           Eigen::MatrixXd& scratch);

}  // namespace flexlab
