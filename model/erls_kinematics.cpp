#include "model/erls_kinematics.h"

namespace flexlab {

void erls_kinematics(const Mechanism& m, const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                     ErlsKinematics& out) {
  out.bodies.assign(m.bodies.size(), BodyMotion{});
  out.axis.resize(m.joints.size());
  out.point.resize(m.joints.size());
  const BodyMotion ground;
  // Joints are ordered parents first, so each parent's motion is known.
  for (int j = 0; j < m.num_joints(); ++j) {
    const MechanismJoint& J = m.joints[j];
    const BodyMotion& P = J.parent_body >= 0 ? out.bodies[J.parent_body] : ground;
    const Eigen::Vector3d a = P.R * J.axis0;
    const Eigen::Vector3d p = P.R * J.point0 + P.t;
    const Eigen::Matrix3d rot = Eigen::AngleAxisd(q[j], a).toRotationMatrix();
    BodyMotion& C = out.bodies[J.child_body];
    C.R = rot * P.R;
    C.t = p + rot * (P.t - p);
    C.omega = P.omega + a * qd[j];
    C.alpha_qd = P.alpha_qd + P.omega.cross(a) * qd[j];
    out.axis[j] = a;
    out.point[j] = p;
  }
}

Eigen::Vector3d erls_node_position(const Mechanism& m, const ErlsKinematics& k, int node,
                                   int body) {
  const BodyMotion& B = k.bodies[body];
  return B.R * m.node_position0[node] + B.t;
}

void node_sensitivity(const Mechanism& m, const ErlsKinematics& k, int node, int body,
                      Eigen::Ref<Eigen::MatrixXd> S) {
  S.setZero();
  const Eigen::Vector3d x = erls_node_position(m, k, node, body);
  for (int j : m.bodies[body].chain) {
    S.block<3, 1>(0, j) = k.axis[j].cross(x - k.point[j]);
    S.block<3, 1>(3, j) = k.axis[j];
  }
}

void node_sensitivity_dq(const Mechanism& m, const ErlsKinematics& k, int node, int body, int j,
                         Eigen::Ref<Eigen::MatrixXd> dS) {
  dS.setZero();
  const std::vector<int>& chain = m.bodies[body].chain;
  int pos_j = -1;
  for (size_t i = 0; i < chain.size(); ++i) {
    if (chain[i] == j) pos_j = static_cast<int>(i);
  }
  if (pos_j < 0) return;  // joint j does not move this body
  const Eigen::Vector3d x = erls_node_position(m, k, node, body);
  const Eigen::Vector3d& aj = k.axis[j];
  for (size_t pos_k = 0; pos_k < chain.size(); ++pos_k) {
    const int kk = chain[pos_k];
    const Eigen::Vector3d& ak = k.axis[kk];
    const Eigen::Vector3d r = x - k.point[kk];
    if (pos_j < static_cast<int>(pos_k)) {
      // j upstream of k: the axis a_k and the arm x − p_k both turn about a_j.
      const Eigen::Vector3d dak = aj.cross(ak);
      dS.block<3, 1>(0, kk) = dak.cross(r) + ak.cross(aj.cross(r));
      dS.block<3, 1>(3, kk) = dak;
    } else {
      // j is k or downstream of it: only the node moves.
      dS.block<3, 1>(0, kk) = ak.cross(aj.cross(x - k.point[j]));
    }
  }
}

Eigen::Matrix<double, 6, 1> node_sensitivity_rate_times_qd(const Mechanism& m,
                                                           const ErlsKinematics& k, int node,
                                                           int body, const Eigen::VectorXd& qd,
                                                           Eigen::MatrixXd& dS) {
  Eigen::Matrix<double, 6, 1> out = Eigen::Matrix<double, 6, 1>::Zero();
  dS.resize(6, m.num_joints());
  for (int j : m.bodies[body].chain) {
    if (qd[j] == 0.0) continue;
    node_sensitivity_dq(m, k, node, body, j, dS);
    out.noalias() += dS * qd * qd[j];
  }
  return out;
}

}  // namespace flexlab
