#include "model/equilibrium.h"

#include <stdexcept>

#include "model/erls_dynamics.h"

namespace flexlab {

Eigen::MatrixXd assemble_stiffness(const Mechanism& m, const Eigen::VectorXd& q) {
  const int nf = m.num_free();
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(nf, nf);
  ErlsKinematics kin;
  erls_kinematics(m, q, Eigen::VectorXd::Zero(m.num_joints()), kin);
  for (const MechanismElement& el : m.elements) {
    const Eigen::Matrix3d R = kin.bodies[el.body].R * el.R0;
    int idx[12];
    for (int a = 0; a < 2; ++a) {
      for (int d = 0; d < 6; ++d) idx[6 * a + d] = m.dof_to_free[6 * el.node[a] + d];
    }
    const Mat12 Kg = element_to_global(R, el.mat.K);
    for (int a = 0; a < 12; ++a) {
      for (int b = 0; b < 12; ++b) {
        if (idx[a] >= 0 && idx[b] >= 0) K(idx[a], idx[b]) += Kg(a, b);
      }
    }
  }
  return K;
}

Equilibrium static_equilibrium(const Mechanism& m, const Eigen::VectorXd& q,
                               const std::vector<NodalLoad>& loads) {
  const int nf = m.num_free();
  const int nq = m.num_joints();
  if (q.size() != nq) {
    throw std::invalid_argument("q: expected " + std::to_string(nq) + " joint angles");
  }
  if (!q.allFinite()) throw std::invalid_argument("q: must be finite");
  ErlsInput in{Eigen::VectorXd::Zero(nq), loads};
  validate_erls_input(m, in);
  ErlsWorkspace ws(m);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(2 * (nf + nq));
  x.tail(nq) = q;
  // With u = 0 and no motion, the u rows of r are the static loads f_g + f.
  erls_mass_and_force(m, x, in, ws);
  const Eigen::MatrixXd K = assemble_stiffness(m, q);
  Eigen::LDLT<Eigen::MatrixXd> ldlt(K);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) {
    throw std::runtime_error("static equilibrium: stiffness matrix is not positive definite "
                             "(is the structure fixed to the ground?)");
  }
  Equilibrium eq;
  eq.q = q;
  eq.u = ldlt.solve(ws.r.head(nf));
  x.segment(nf + nq, nf) = eq.u;
  erls_mass_and_force(m, x, in, ws);
  eq.torque = -ws.r.tail(nq);  // r_q + τ = 0 at rest
  eq.x = x;
  return eq;
}

}  // namespace flexlab
