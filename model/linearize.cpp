#include "model/linearize.h"

#include <stdexcept>

#include "model/erls_dynamics.h"
#include "model/skew.h"

namespace flexlab {

LinearModel linearize(const Mechanism& m, const Eigen::VectorXd& q,
                      const std::vector<std::string>& outputs) {
  const int nf = m.num_free();
  const int nq = m.num_joints();
  const int n = nf + nq;
  const int ni = nq + 3;
  LinearModel lm;
  lm.equilibrium = static_equilibrium(m, q);
  const Eigen::VectorXd& ue = lm.equilibrium.u;

  ErlsWorkspace ws(m);
  ErlsInput in{lm.equilibrium.torque, {}};
  erls_mass_and_force(m, lm.equilibrium.x, in, ws);
  const Eigen::MatrixXd Me = ws.M;
  const ErlsKinematics& kin = ws.kin;

  Eigen::MatrixXd Jvel = Eigen::MatrixXd::Zero(n, n);  // ∂r/∂[u̇, q̇]
  Eigen::MatrixXd Jpos = Eigen::MatrixXd::Zero(n, n);  // ∂r/∂[u, q]
  Eigen::MatrixXd S(12, std::max(nq, 1)), dS(6, std::max(nq, 1));
  S.setZero();
  std::vector<Eigen::MatrixXd> dSe(nq, Eigen::MatrixXd::Zero(12, nq));

  for (int e = 0; e < static_cast<int>(m.elements.size()); ++e) {
    const MechanismElement& el = m.elements[e];
    const BeamElementMatrices& X = el.mat;
    const Eigen::Matrix3d R = kin.bodies[el.body].R * el.R0;
    int idx[12];
    for (int a = 0; a < 2; ++a) {
      for (int d = 0; d < 6; ++d) idx[6 * a + d] = m.dof_to_free[6 * el.node[a] + d];
    }
    if (nq > 0) {
      node_sensitivity(m, kin, el.node[0], el.body, S.topRows(6).leftCols(nq));
      node_sensitivity(m, kin, el.node[1], el.body, S.bottomRows(6).leftCols(nq));
    }
    // Element damping and stiffness in the global frame: Tᵀ X T.
    const Mat12 Cg = element_to_global(R, m.alpha * X.M + m.beta * X.K);
    const Mat12 Kg = element_to_global(R, X.K);

    // Static element force h̄ = K̄ ū − ∫ρNᵀ Rᵀ g and its q-derivatives.
    const Vec12 ub = to_local(R, gather_element(m, e, ue));
    const Eigen::Vector3d gl = R.transpose() * m.gravity;
    const Vec12 h = X.K * ub - X.Nrho * gl;
    const Vec12 hg = to_global(R, h);
    Eigen::MatrixXd dhg = Eigen::MatrixXd::Zero(12, nq);  // ∂(Tᵀ h̄)/∂q
    for (int j : m.bodies[el.body].chain) {
      const Eigen::Vector3d aj = R.transpose() * kin.axis[j];
      const Vec12 d = cross_triples(aj, h) - X.K * cross_triples(aj, ub) + X.Nrho * aj.cross(gl);
      dhg.col(j) = to_global(R, d);
    }
    // ∂S/∂q_j for this element's 12 rows.
    for (int j = 0; j < nq; ++j) {
      node_sensitivity_dq(m, kin, el.node[0], el.body, j, dSe[j].topRows(6));
      node_sensitivity_dq(m, kin, el.node[1], el.body, j, dSe[j].bottomRows(6));
    }

    for (int b = 0; b < 12; ++b) {
      if (idx[b] < 0) continue;
      for (int a = 0; a < 12; ++a) {
        if (idx[a] < 0) continue;
        Jvel(idx[a], idx[b]) -= Cg(a, b);
        Jpos(idx[a], idx[b]) -= Kg(a, b);
      }
      if (nq > 0) {
        Jvel.block(nf, idx[b], nq, 1) -= S.leftCols(nq).transpose() * Cg.col(b);
        Jpos.block(nf, idx[b], nq, 1) -= S.leftCols(nq).transpose() * Kg.col(b);
      }
    }
    for (int j = 0; j < nq; ++j) {
      for (int a = 0; a < 12; ++a) {
        if (idx[a] >= 0) Jpos(idx[a], nf + j) -= dhg(a, j);
      }
      Jpos.block(nf, nf + j, nq, 1) -=
          dSe[j].transpose() * hg + S.leftCols(nq).transpose() * dhg.col(j);
    }
  }
  for (const LumpedMass& l : m.lumped) {
    Eigen::Matrix<double, 6, 1> hp = Eigen::Matrix<double, 6, 1>::Zero();
    hp.head<3>() = -l.mass * m.gravity;
    for (int j = 0; j < nq; ++j) {
      node_sensitivity_dq(m, kin, l.node, l.body, j, dS.leftCols(nq));
      Jpos.block(nf, nf + j, nq, 1) -= dS.leftCols(nq).transpose() * hp;
    }
  }

  // Inputs: joint torques act on the q rows; the tip force on the tip's
  // translational DOFs and, through S_tipᵀ, on the q rows.
  Eigen::MatrixXd Bin = Eigen::MatrixXd::Zero(n, ni);
  Bin.block(nf, 0, nq, nq).setIdentity();
  if (m.tip_node >= 0) {
    for (int d = 0; d < 3; ++d) {
      const int f = m.dof_to_free[6 * m.tip_node + d];
      if (f >= 0) Bin(f, nq + d) = 1.0;
    }
    if (nq > 0) {
      node_sensitivity(m, kin, m.tip_node, m.node_body[m.tip_node], dS.leftCols(nq));
      Bin.block(nf, nq, nq, 3) = dS.leftCols(nq).topRows(3).transpose();
    }
  }

  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(Me);
  lm.F = Eigen::MatrixXd::Zero(2 * n, 2 * n);
  lm.F.topLeftCorner(n, n) = lu.solve(Jvel);
  lm.F.topRightCorner(n, n) = lu.solve(Jpos);
  lm.F.bottomLeftCorner(n, n).setIdentity();
  lm.G = Eigen::MatrixXd::Zero(2 * n, ni);
  lm.G.topRows(n) = lu.solve(Bin);
  lm.input_e = Eigen::VectorXd::Zero(ni);
  lm.input_e.head(nq) = lm.equilibrium.torque;

  lm.state_labels = m.state_labels();
  for (const auto& j : m.joints) lm.input_labels.push_back("tau_" + j.name);
  lm.input_labels.insert(lm.input_labels.end(), {"Fx_tip", "Fy_tip", "Fz_tip"});
  if (outputs.empty()) {
    lm.H = Eigen::MatrixXd::Identity(2 * n, 2 * n);
    lm.output_labels = lm.state_labels;
  } else {
    lm.H = Eigen::MatrixXd::Zero(outputs.size(), 2 * n);
    for (size_t i = 0; i < outputs.size(); ++i) {
      const int k = m.require_state_index(outputs[i], "outputs[" + std::to_string(i) + "]");
      lm.H(i, k) = 1.0;
    }
    lm.output_labels = outputs;
  }
  lm.D = Eigen::MatrixXd::Zero(lm.H.rows(), ni);
  return lm;
}

}  // namespace flexlab
