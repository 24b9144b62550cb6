// Node poses: where every node of a mechanism is, how it is turned and how fast it
// moves, for a state x = [u̇, q̇, u, q] (for drawing, and for the spring pull of a
// tip force).
//
// The elastic DOFs u are nodal displacements and small rotations in the global
// frame, added to the node's ERLS (rigid-chain) pose on its body b = m.node_body[n]:
//   position    p_n = R_b(q) p0_n + t_b(q) + u_trans(n)            [m]
//   velocity    v_n = S_n,trans(q) q̇ + u̇_trans(n)                  [m/s]
//   orientation R_n = exp([θ_n]×) R_b(q),  θ_n = u_rot(n)          (from q = 0, u = 0)
// Removed DOFs count as zero. Node indices are 0-based here. R_n is the rotation
// from the reference configuration, not a frame: a drawn element's frame is
// R_n · R0 of that element.
#pragma once

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <vector>

#include "model/erls_kinematics.h"
#include "model/mechanism.h"

namespace flexlab {

struct NodePose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();               // [m], global
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // rotation from q = 0, u = 0
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();               // [m/s], global
};

/// Reusable storage for node_poses / node_pose: with it, a call allocates nothing
/// once the sizes match the mechanism (the first call sizes it).
struct NodePoseWorkspace {
  NodePoseWorkspace() = default;
  explicit NodePoseWorkspace(const Mechanism& m);
  ErlsKinematics kin;
  Eigen::VectorXd q, qd;  // num_joints
  Eigen::MatrixXd S;      // 6 × num_joints, node sensitivity
};

/// Poses of all nodes (out[n] for node n, 0-based). `out` is resized only if its
/// size differs from m.num_nodes(); with a reused `out` and `ws` no allocation.
/// Throws std::invalid_argument("x: …") if x.size() != 2·m.num_coords().
void node_poses(const Mechanism& m, const Eigen::VectorXd& x, NodePoseWorkspace& ws,
                std::vector<NodePose>& out);
/// As above with a workspace of its own (allocates per call).
void node_poses(const Mechanism& m, const Eigen::VectorXd& x, std::vector<NodePose>& out);

/// Pose of one node (0-based). Throws std::invalid_argument naming "x" or "node".
NodePose node_pose(const Mechanism& m, const Eigen::VectorXd& x, int node, NodePoseWorkspace& ws);
NodePose node_pose(const Mechanism& m, const Eigen::VectorXd& x, int node);

}  // namespace flexlab
