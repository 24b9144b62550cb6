// The beam element against Euler–Bernoulli beam theory: a clamped cantilever's
// static deflections (bending both ways, axial, torsion) and its first three
// bending frequencies in each plane.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "model/equilibrium.h"
#include "model/linearize.h"
#include "test_support.h"

using namespace flexlab;

namespace test_beam_element {

const Material steel{2e11, 0.33, 7850};
const Section bar{0.03, 0.01};

double tip_dof(const Mechanism& m, int local_dof, const std::vector<NodalLoad>& loads) {
  const Equilibrium eq = static_equilibrium(m, Eigen::VectorXd(0), loads);
  return eq.u[m.dof_to_free[6 * m.tip_node + local_dof]];
}

TEST(BeamElement, ShapeFunctionsInterpolateNodalValues) {
  const double L = 0.25;
  for (int dof = 0; dof < 12; ++dof) {
    Vec12 q = Vec12::Zero();
    q[dof] = 1.0;
    const Eigen::Vector3d a = beam_shape_functions(L, 0.0, 0.0, 0.0) * q;
    const Eigen::Vector3d b = beam_shape_functions(L, 1.0, 0.0, 0.0) * q;
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(a[k], dof == k ? 1.0 : 0.0, 1e-14);
      EXPECT_NEAR(b[k], dof == 6 + k ? 1.0 : 0.0, 1e-14);
    }
  }
}

TEST(BeamElement, RigidMotionsStoreNoEnergyAndMassIsRhoAL) {
  const double L = 0.25;
  const BeamElementMatrices X = beam_element_matrices(L, bar, steel);
  // Rigid translations and small rotations about the first node.
  for (int k = 0; k < 6; ++k) {
    Vec12 r = Vec12::Zero();
    if (k < 3) {
      r[k] = r[6 + k] = 1.0;
    } else {
      Eigen::Vector3d w = Eigen::Vector3d::Unit(k - 3);
      r.segment<3>(3) = w;
      r.segment<3>(9) = w;
      r.segment<3>(6) = w.cross(Eigen::Vector3d(L, 0, 0));
    }
    EXPECT_LT((X.K * r).norm(), 1e-6 * X.K.norm() * r.norm()) << "rigid mode " << k;
  }
  const double m = steel.rho * bar.area() * L;
  Vec12 tx = Vec12::Zero();
  tx[0] = tx[6] = 1.0;
  EXPECT_NEAR(tx.dot(X.M * tx), m, 1e-12 * m);
  EXPECT_NEAR(X.Nrho(0, 0) + X.Nrho(6, 0), m, 1e-12 * m);
  // Rotary inertia about the axis: ρ I_p L (rotation about x, both nodes).
  Vec12 rx = Vec12::Zero();
  rx[3] = rx[9] = 1.0;
  const double Ip = bar.Iy() + bar.Iz();
  EXPECT_NEAR(rx.dot(X.M * rx), steel.rho * Ip * L, 1e-10 * steel.rho * Ip * L);
}

TEST(BeamElement, CantileverStaticDeflectionsMatchBeamTheory) {
  const Mechanism m = test::load("clamped_beam");
  const double L = 1.0, P = 10.0, T = 2.0;
  const double E = steel.E, G = steel.G();
  NodalLoad fy{m.tip_node + 1, {0, P, 0}, {0, 0, 0}};
  NodalLoad fz{m.tip_node + 1, {0, 0, P}, {0, 0, 0}};
  NodalLoad fx{m.tip_node + 1, {P, 0, 0}, {0, 0, 0}};
  NodalLoad mx{m.tip_node + 1, {0, 0, 0}, {T, 0, 0}};
  const double vy = P * L * L * L / (3 * E * bar.Iz());
  const double vz = P * L * L * L / (3 * E * bar.Iy());
  EXPECT_NEAR(tip_dof(m, 1, {fy}), vy, 1e-9 * vy);
  EXPECT_NEAR(tip_dof(m, 2, {fz}), vz, 1e-9 * vz);
  // Tip slope of the y-deflection: P L² / (2 E I_z) about +z.
  EXPECT_NEAR(tip_dof(m, 5, {fy}), P * L * L / (2 * E * bar.Iz()), 1e-9 * vy);
  EXPECT_NEAR(tip_dof(m, 0, {fx}), P * L / (E * bar.area()), 1e-9 * P * L / (E * bar.area()));
  const double phi = T * L / (G * bar.torsion_constant());
  EXPECT_NEAR(tip_dof(m, 3, {mx}), phi, 1e-9 * phi);
}

TEST(BeamElement, TorsionConstantOfRectangle) {
  // Roark: J = a b³ [1/3 − 0.21 (b/a)(1 − (b/a)⁴/12)], accurate to ~0.1 %.
  const double a = 0.03, b = 0.01, r = b / a;
  const double roark = a * b * b * b * (1.0 / 3 - 0.21 * r * (1 - std::pow(r, 4) / 12));
  EXPECT_NEAR(bar.torsion_constant(), roark, 2e-3 * roark);
  const Section square{0.02, 0.02};  // exact: 0.1406 a⁴
  EXPECT_NEAR(square.torsion_constant(), 0.1406 * std::pow(0.02, 4), 1e-3 * 0.1406 * 1.6e-7);
}

TEST(BeamElement, CantileverBendingFrequenciesMatchEulerBernoulli) {
  const Mechanism m = test::load("clamped_beam");
  const LinearModel lm = linearize(m, Eigen::VectorXd(0));
  Eigen::EigenSolver<Eigen::MatrixXd> es(lm.F, false);
  std::vector<double> w;
  for (int i = 0; i < es.eigenvalues().size(); ++i) {
    EXPECT_NEAR(es.eigenvalues()[i].real(), 0.0, 1e-6 * std::abs(es.eigenvalues()[i]));
    if (es.eigenvalues()[i].imag() > 0) w.push_back(es.eigenvalues()[i].imag());
  }
  std::sort(w.begin(), w.end());
  const double L = 1.0, mu = steel.rho * bar.area();
  const double beta[3] = {1.8751040687, 4.6940911330, 7.8547574382};
  std::vector<double> expected;
  for (double I : {bar.Iy(), bar.Iz()}) {
    for (double bl : beta) expected.push_back(bl * bl * std::sqrt(steel.E * I / (mu * std::pow(L, 4))));
  }
  // Each analytic frequency has a numerical one within 1 %.
  for (double we : expected) {
    const double best = *std::min_element(w.begin(), w.end(), [&](double a, double b) {
      return std::abs(a - we) < std::abs(b - we);
    });
    EXPECT_NEAR(best, we, 0.01 * we) << "Euler–Bernoulli frequency " << we << " rad/s";
  }
}

}  // namespace test_beam_element
