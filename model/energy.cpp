#include "model/energy.h"

#include "model/erls_dynamics.h"
#include "model/erls_kinematics.h"

namespace flexlab {

MechanicalEnergy mechanical_energy(const Mechanism& m, const Eigen::VectorXd& x) {
  const int nf = m.num_free(), nq = m.num_joints(), n = nf + nq;
  const Eigen::VectorXd ud = x.segment(0, nf), qd = x.segment(nf, nq);
  const Eigen::VectorXd u = x.segment(n, nf), q = x.segment(n + nf, nq);
  ErlsKinematics kin;
  erls_kinematics(m, q, qd, kin);
  MechanicalEnergy E;
  Eigen::MatrixXd S(6, nq);
  double xg[4], wg[4], sg[2], sw[2];
  gauss_legendre_01(4, xg, wg);
  gauss_legendre_01(2, sg, sw);

  for (int e = 0; e < static_cast<int>(m.elements.size()); ++e) {
    const MechanismElement& el = m.elements[e];
    const BodyMotion& B = kin.bodies[el.body];
    const Eigen::Matrix3d R = B.R * el.R0;
    Vec12 rd;  // ERLS nodal velocities S q̇
    for (int a = 0; a < 2; ++a) {
      node_sensitivity(m, kin, el.node[a], el.body, S);
      rd.segment<6>(6 * a) = S * qd;
    }
    const Vec12 ub = to_local(R, gather_element(m, e, u));
    const Vec12 vb = to_local(R, rd + gather_element(m, e, ud));
    const Eigen::Vector3d w = R.transpose() * B.omega;
    const Vec12 wu = cross_triples(w, ub);
    const Eigen::Vector3d x0 = erls_node_position(m, kin, el.node[0], el.body);
    const double L = el.mat.length;
    const Section& s = el.section;
    const double rho = el.rho;
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j < 2; ++j) {
        for (int k = 0; k < 2; ++k) {
          const double y = (sg[j] - 0.5) * s.width, z = (sg[k] - 0.5) * s.thickness;
          const double dV = wg[i] * L * sw[j] * s.width * sw[k] * s.thickness;
          const Mat3x12 N = beam_shape_functions(L, xg[i], y, z);
          const Eigen::Vector3d disp = N * ub;
          const Eigen::Vector3d vel = N * vb + w.cross(disp) - N * wu;
          E.kinetic += 0.5 * rho * dV * vel.squaredNorm();
          const Eigen::Vector3d p = x0 + R * (Eigen::Vector3d(xg[i] * L, y, z) + disp);
          E.gravity -= rho * dV * m.gravity.dot(p);
        }
      }
    }
    E.elastic += 0.5 * ub.dot(el.mat.K * ub);
  }
  for (const LumpedMass& l : m.lumped) {
    node_sensitivity(m, kin, l.node, l.body, S);
    Eigen::Matrix<double, 6, 1> v = S * qd, d = Eigen::Matrix<double, 6, 1>::Zero();
    for (int k = 0; k < 6; ++k) {
      const int f = m.dof_to_free[6 * l.node + k];
      if (f >= 0) {
        v[k] += ud[f];
        d[k] = u[f];
      }
    }
    E.kinetic += 0.5 * l.mass * v.head<3>().squaredNorm() +
                 0.5 * v.tail<3>().dot(l.inertia.cwiseProduct(v.tail<3>()));
    E.gravity -= l.mass * m.gravity.dot(erls_node_position(m, kin, l.node, l.body) + d.head<3>());
  }
  for (int j = 0; j < nq; ++j) E.kinetic += 0.5 * m.joints[j].rotor_inertia * qd[j] * qd[j];
  return E;
}

}  // namespace flexlab
