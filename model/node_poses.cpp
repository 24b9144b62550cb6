#include "model/node_poses.h"

#include <stdexcept>
#include <string>

namespace flexlab {

namespace {

void check_state(const Mechanism& m, const Eigen::VectorXd& x) {
  const long want = 2L * m.num_coords();
  if (x.size() != want) {
    throw std::invalid_argument("x: expected " + std::to_string(want) +
                                " states [du…, dq…, u…, q…], got " + std::to_string(x.size()));
  }
}

// Kinematics of the rigid chain at x's q, q̇ into ws (sizes it on first use).
void chain_kinematics(const Mechanism& m, const Eigen::VectorXd& x, NodePoseWorkspace& ws) {
  const int nf = m.num_free(), nq = m.num_joints(), n = nf + nq;
  ws.q = x.segment(n + nf, nq);  // no allocation once sized
  ws.qd = x.segment(nf, nq);
  if (ws.S.rows() != 6 || ws.S.cols() != nq) ws.S.resize(6, nq);
  erls_kinematics(m, ws.q, ws.qd, ws.kin);
}

NodePose pose_of(const Mechanism& m, const Eigen::VectorXd& x, int node, NodePoseWorkspace& ws) {
  const int nf = m.num_free(), n = nf + m.num_joints();
  const int body = m.node_body[node];
  Eigen::Matrix<double, 6, 1> u = Eigen::Matrix<double, 6, 1>::Zero(), ud = u;
  for (int k = 0; k < 6; ++k) {
    const int f = m.dof_to_free[6 * node + k];
    if (f >= 0) {
      ud[k] = x[f];
      u[k] = x[n + f];
    }
  }
  node_sensitivity(m, ws.kin, node, body, ws.S);
  NodePose p;
  p.position = erls_node_position(m, ws.kin, node, body) + u.head<3>();
  p.velocity.noalias() = ws.S.topRows<3>() * ws.qd;
  p.velocity += ud.head<3>();
  const Eigen::Vector3d theta = u.tail<3>();
  const double angle = theta.norm();
  const Eigen::Quaterniond body_rot(ws.kin.bodies[body].R);
  p.orientation = angle > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(angle, theta / angle)) * body_rot
                            : body_rot;
  p.orientation.normalize();
  return p;
}

}  // namespace

NodePoseWorkspace::NodePoseWorkspace(const Mechanism& m)
    : q(Eigen::VectorXd::Zero(m.num_joints())),
      qd(Eigen::VectorXd::Zero(m.num_joints())),
      S(Eigen::MatrixXd::Zero(6, m.num_joints())) {
  erls_kinematics(m, q, qd, kin);
}

void node_poses(const Mechanism& m, const Eigen::VectorXd& x, NodePoseWorkspace& ws,
                std::vector<NodePose>& out) {
  check_state(m, x);
  chain_kinematics(m, x, ws);
  if (static_cast<int>(out.size()) != m.num_nodes()) out.resize(m.num_nodes());
  for (int i = 0; i < m.num_nodes(); ++i) out[i] = pose_of(m, x, i, ws);
}

void node_poses(const Mechanism& m, const Eigen::VectorXd& x, std::vector<NodePose>& out) {
  NodePoseWorkspace ws(m);
  node_poses(m, x, ws, out);
}

NodePose node_pose(const Mechanism& m, const Eigen::VectorXd& x, int node, NodePoseWorkspace& ws) {
  check_state(m, x);
  if (node < 0 || node >= m.num_nodes()) {
    throw std::invalid_argument("node: no node " + std::to_string(node) + " (0-based; the mechanism has " +
                                std::to_string(m.num_nodes()) + " nodes)");
  }
  chain_kinematics(m, x, ws);
  return pose_of(m, x, node, ws);
}

NodePose node_pose(const Mechanism& m, const Eigen::VectorXd& x, int node) {
  NodePoseWorkspace ws(m);
  return node_pose(m, x, node, ws);
}

}  // namespace flexlab
