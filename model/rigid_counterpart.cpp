#include "model/rigid_counterpart.h"

#include <stdexcept>
#include <string>

#include "model/erls_dynamics.h"
#include "model/node_poses.h"

namespace flexlab {

RigidCounterpart rigid_counterpart(const Mechanism& m, double q, int node) {
  if (m.num_joints() != 1) {
    throw std::invalid_argument("mechanism: a rigid counterpart about one motor axis needs one joint, got " +
                                std::to_string(m.num_joints()));
  }
  if (node < 0) node = m.tip_node;
  if (node < 0 || node >= m.num_nodes()) throw std::invalid_argument("node: no node " + std::to_string(node + 1));
  const int n = m.num_coords();
  Eigen::VectorXd x = Eigen::VectorXd::Zero(2 * n);
  x[2 * n - 1] = q;  // the last state is q
  ErlsWorkspace ws(m);
  ErlsInput in;
  in.torque = Eigen::VectorXd::Zero(1);
  erls_mass_and_force(m, x, in, ws);
  RigidCounterpart rc;
  rc.J = ws.M(n - 1, n - 1);
  rc.tau_g = ws.r[n - 1];
  NodePoseWorkspace pw(m);
  const Eigen::Vector3d p = node_pose(m, x, node, pw).position;
  const MechanismJoint& j = m.joints[0];
  const Eigen::Vector3d d = p - j.point0;  // a ground joint: its axis does not move
  rc.arm = (d - d.dot(j.axis0) * j.axis0).norm();
  return rc;
}

}  // namespace flexlab
