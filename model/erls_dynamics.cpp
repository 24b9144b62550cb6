#include "model/erls_dynamics.h"

#include "model/skew.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace flexlab {

ErlsWorkspace::ErlsWorkspace(const Mechanism& m)
    : q(m.num_joints()),
      qd(m.num_joints()),
      u(m.num_free()),
      ud(m.num_free()),
      M(m.num_coords(), m.num_coords()),
      r(m.num_coords()),
      S(12, m.num_joints()),
      S6(6, m.num_joints()),
      C(12, m.num_joints()),
      MS(12, m.num_joints()),
      SM(m.num_joints(), 12),
      dS(6, m.num_joints()),
      acc(m.num_coords()),
      lu(m.num_coords()) {}

void validate_erls_input(const Mechanism& m, const ErlsInput& in) {
  if (in.torque.size() != m.num_joints()) {
    throw std::invalid_argument("torque: expected " + std::to_string(m.num_joints()) +
                                " values, got " + std::to_string(in.torque.size()));
  }
  if (!in.torque.allFinite()) throw std::invalid_argument("torque: must be finite");
  for (size_t i = 0; i < in.loads.size(); ++i) {
    const std::string p = "loads[" + std::to_string(i) + "]";
    const NodalLoad& l = in.loads[i];
    if (l.node < 1 || l.node > m.num_nodes()) {
      throw std::invalid_argument(p + ".node: no node " + std::to_string(l.node) +
                                  " (the mechanism has nodes 1.." +
                                  std::to_string(m.num_nodes()) + ")");
    }
    if (!l.force.allFinite()) throw std::invalid_argument(p + ".force: must be finite");
    if (!l.moment.allFinite()) throw std::invalid_argument(p + ".moment: must be finite");
  }
}

Vec12 gather_element(const Mechanism& m, int e, const Eigen::VectorXd& v) {
  Vec12 out;
  const MechanismElement& el = m.elements[e];
  for (int a = 0; a < 2; ++a) {
    for (int d = 0; d < 6; ++d) {
      const int f = m.dof_to_free[6 * el.node[a] + d];
      out[6 * a + d] = f >= 0 ? v[f] : 0.0;
    }
  }
  return out;
}

Vec12 to_local(const Eigen::Matrix3d& R, const Vec12& v) {
  Vec12 out;
  for (int t = 0; t < 4; ++t) out.segment<3>(3 * t) = R.transpose() * v.segment<3>(3 * t);
  return out;
}

Vec12 to_global(const Eigen::Matrix3d& R, const Vec12& v) {
  Vec12 out;
  for (int t = 0; t < 4; ++t) out.segment<3>(3 * t) = R * v.segment<3>(3 * t);
  return out;
}

Vec12 cross_triples(const Eigen::Vector3d& w, const Vec12& v) {
  Vec12 out;
  for (int t = 0; t < 4; ++t) out.segment<3>(3 * t) = w.cross(v.segment<3>(3 * t));
  return out;
}

Mat12 element_to_global(const Eigen::Matrix3d& R, const Mat12& X) {
  Mat12 G;
  for (int a = 0; a < 4; ++a) {
    for (int b = 0; b < 4; ++b) {
      G.block<3, 3>(3 * a, 3 * b) = R * X.block<3, 3>(3 * a, 3 * b) * R.transpose();
    }
  }
  return G;
}

namespace {

// Ḡ(w) v = ∫ ρ Nᵀ [w]× N dV · v.
Vec12 gyro(const BeamElementMatrices& X, const Eigen::Vector3d& w, const Vec12& v) {
  return w[0] * (X.G[0] * v) + w[1] * (X.G[1] * v) + w[2] * (X.G[2] * v);
}

// ∫ ρ Nᵀ w wᵀ N dV · v.
Vec12 centripetal(const BeamElementMatrices& X, const Eigen::Vector3d& w, const Vec12& v) {
  Vec12 out = Vec12::Zero();
  for (int k = 0; k < 3; ++k) {
    for (int l = 0; l < 3; ++l) out.noalias() += (w[k] * w[l]) * (X.P[3 * k + l] * v);
  }
  return out;
}

// Adds a node-level (6 DOF) mass block Mp with sensitivity S6 and force hp.
void scatter_node(const Mechanism& m, int node, const Eigen::Matrix<double, 6, 6>& Mp,
                  const Eigen::Matrix<double, 6, 1>& hp, ErlsWorkspace& ws) {
  const int nf = m.num_free();
  const int nq = m.num_joints();
  const Eigen::MatrixXd MpS = Mp * ws.S6;
  for (int b = 0; b < 6; ++b) {
    const int fb = m.dof_to_free[6 * node + b];
    if (fb >= 0) ws.M.block(nf, fb, nq, 1) += ws.S6.transpose() * Mp.col(b);
  }
  for (int a = 0; a < 6; ++a) {
    const int fa = m.dof_to_free[6 * node + a];
    if (fa < 0) continue;
    ws.r[fa] -= hp[a];
    for (int b = 0; b < 6; ++b) {
      const int fb = m.dof_to_free[6 * node + b];
      if (fb >= 0) ws.M(fa, fb) += Mp(a, b);
    }
    ws.M.block(fa, nf, 1, nq) += MpS.row(a);
  }
  ws.M.block(nf, nf, nq, nq) += ws.S6.transpose() * MpS;
  ws.r.tail(nq) -= ws.S6.transpose() * hp;
}

}  // namespace

void erls_mass_and_force(const Mechanism& m, const Eigen::VectorXd& x, const ErlsInput& in,
                         ErlsWorkspace& ws) {
  const int nf = m.num_free();
  const int nq = m.num_joints();
  const int n = nf + nq;
  ws.ud = x.segment(0, nf);
  ws.qd = x.segment(nf, nq);
  ws.u = x.segment(n, nf);
  ws.q = x.segment(n + nf, nq);
  erls_kinematics(m, ws.q, ws.qd, ws.kin);
  ws.M.setZero();
  ws.r.setZero();
  ws.r.tail(nq) = in.torque;

  for (int e = 0; e < static_cast<int>(m.elements.size()); ++e) {
    const MechanismElement& el = m.elements[e];
    const BeamElementMatrices& X = el.mat;
    const BodyMotion& B = ws.kin.bodies[el.body];
    const Eigen::Matrix3d R = B.R * el.R0;
    const Vec12 ub = to_local(R, gather_element(m, e, ws.u));    // T u
    const Vec12 udb = to_local(R, gather_element(m, e, ws.ud));  // T u̇
    const Eigen::Vector3d wb = R.transpose() * B.omega;          // ω in the element frame
    const Eigen::Vector3d ab0 = R.transpose() * B.alpha_qd;      // ω̇ at q̈ = 0
    node_sensitivity(m, ws.kin, el.node[0], el.body, ws.S.topRows(6));
    node_sensitivity(m, ws.kin, el.node[1], el.body, ws.S.bottomRows(6));
    Vec12 sdq;  // Ṡ q̇: ERLS nodal acceleration at q̈ = 0
    sdq.head<6>() = node_sensitivity_rate_times_qd(m, ws.kin, el.node[0], el.body, ws.qd, ws.dS);
    sdq.tail<6>() = node_sensitivity_rate_times_qd(m, ws.kin, el.node[1], el.body, ws.qd, ws.dS);

    const Vec12 Wu = cross_triples(wb, ub);
    const Vec12 Wud = cross_triples(wb, udb);
    // Local element force: everything but the ü and q̈ terms of eq. 2-20,
    // grouped by the matrix they multiply:
    //   M r̈|q̈=0 + 2(M_G1 + M_G2) u̇ + (M_C1 + 2M_C2 + M_C3) u + αM u̇ + βK u̇ + K u − f_g
    // with M_G1 u̇ = Ḡ(ω̄) u̇, M_G2 u̇ = −M̄ Ω̂ u̇, M_C1 u = (Ḡ(ω̇) + ∫ρNᵀωωᵀN − |ω|²M̄) u,
    // 2M_C2 u = −2 Ḡ(ω̄) Ω̂ u, M_C3 u = M̄ (Ω̂Ω̂ − [ω̇]×̂) u (all in the element frame).
    const Vec12 m_arg = -2.0 * Wud - wb.squaredNorm() * ub +
                        cross_triples(wb, Wu) - cross_triples(ab0, ub) + m.alpha * udb;
    Vec12 h = X.M * m_arg;
    // ERLS inertia at q̈ = 0, exactly: the rigid acceleration field
    // a(r) = a₀ + ω̇ × r + ω × (ω × r) is affine in the element point r, so its
    // load is Σ G_kl ∫ρ N_kᵀ r_l dV. (Interpolating the nodal Ṡ q̇ with N, as
    // M̄ T Ṡ q̇ does, misses the shear-like part of ω×(ω×r) that Euler–Bernoulli
    // kinematics cannot represent, and with it the Coriolis coupling of
    // non-parallel joints.)
    {
      const Eigen::Vector3d a0 = R.transpose() * sdq.head<3>();
      const Eigen::Matrix3d Ga = skew(ab0) + wb * wb.transpose() -
                                 wb.squaredNorm() * Eigen::Matrix3d::Identity();
      h.noalias() += X.Nrho * a0;
      for (int k = 0; k < 3; ++k) {
        for (int l = 0; l < 3; ++l) h.noalias() += Ga(k, l) * X.Nr[3 * k + l];
      }
    }
    h.noalias() += X.K * (m.beta * udb + ub);
    h.noalias() += gyro(X, wb, 2.0 * (udb - Wu)) + gyro(X, ab0, ub) + centripetal(X, wb, ub);
    h.noalias() -= X.Nrho * (R.transpose() * m.gravity);
    const Vec12 hg = to_global(R, h);

    // Angular-acceleration part of M_C1 + M_C3: (Ḡ(ā_k) − M̄ [ā_k]×) ū per joint k.
    ws.C.setZero();
    for (int k : m.bodies[el.body].chain) {
      const Eigen::Vector3d ak = R.transpose() * ws.kin.axis[k];
      ws.C.col(k) = to_global(R, gyro(X, ak, ub) - X.M * cross_triples(ak, ub));
    }
    const Mat12 Mg = element_to_global(R, X.M);  // Tᵀ M̄ T
    ws.MS.noalias() = Mg * ws.S;
    ws.MS += ws.C;

    int idx[12];
    for (int a = 0; a < 2; ++a) {
      for (int d = 0; d < 6; ++d) idx[6 * a + d] = m.dof_to_free[6 * el.node[a] + d];
    }
    for (int a = 0; a < 12; ++a) {
      if (idx[a] < 0) continue;
      ws.r[idx[a]] -= hg[a];
      for (int b = 0; b < 12; ++b) {
        if (idx[b] >= 0) ws.M(idx[a], idx[b]) += Mg(a, b);
      }
      ws.M.block(idx[a], nf, 1, nq) += ws.MS.row(a);
    }
    ws.SM.noalias() = ws.S.transpose() * Mg;
    for (int b = 0; b < 12; ++b) {
      if (idx[b] >= 0) ws.M.block(nf, idx[b], nq, 1) += ws.SM.col(b);
    }
    ws.M.block(nf, nf, nq, nq).noalias() += ws.S.transpose() * ws.MS;
    ws.r.tail(nq).noalias() -= ws.S.transpose() * hg;
  }

  for (const LumpedMass& l : m.lumped) {
    Eigen::Matrix<double, 6, 6> Mp = Eigen::Matrix<double, 6, 6>::Zero();
    Mp.diagonal() << l.mass, l.mass, l.mass, l.inertia;
    node_sensitivity(m, ws.kin, l.node, l.body, ws.S6);
    Eigen::Matrix<double, 6, 1> hp =
        Mp * node_sensitivity_rate_times_qd(m, ws.kin, l.node, l.body, ws.qd, ws.dS);
    hp.head<3>() -= l.mass * m.gravity;
    scatter_node(m, l.node, Mp, hp, ws);
  }
  for (int j = 0; j < nq; ++j) ws.M(nf + j, nf + j) += m.joints[j].rotor_inertia;

  for (const NodalLoad& l : in.loads) {
    const int node = l.node - 1;
    Eigen::Matrix<double, 6, 1> f;
    f << l.force, l.moment;
    for (int d = 0; d < 6; ++d) {
      const int fd = m.dof_to_free[6 * node + d];
      if (fd >= 0) ws.r[fd] += f[d];
    }
    node_sensitivity(m, ws.kin, node, m.node_body[node], ws.S6);
    ws.r.tail(nq).noalias() += ws.S6.transpose() * f;
  }
}

void erls_state_derivative(const Mechanism& m, const Eigen::VectorXd& x, const ErlsInput& in,
                           ErlsWorkspace& ws, Eigen::Ref<Eigen::VectorXd> xdot) {
  const int n = m.num_coords();
  erls_mass_and_force(m, x, in, ws);
  ws.lu.compute(ws.M);
  ws.acc.noalias() = ws.lu.solve(ws.r);
  xdot.head(n) = ws.acc;
  xdot.tail(n) = x.head(n);
}

}  // namespace flexlab
