// The two-joint mechanism (orthogonal axes) with E scaled by 1e6 against an
// independent rigid two-body model: mass matrix from the bars' centroidal
// inertia tensors, Coriolis terms from Christoffel symbols of that mass
// matrix, gravity from the potential — none of it from the ERLS code.
#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "model/equilibrium.h"
#include "model/erls_plant.h"
#include "test_support.h"

using namespace flexlab;

namespace test_two_link_rigid_limit {

using Vec2 = Eigen::Vector2d;
using Mat2 = Eigen::Matrix2d;

const double rho = 7850, a = 0.03, b = 0.01, LA = 0.4, LB = 0.3, g = 9.81;
const double mA = rho * a * b * LA, mB = rho * a * b * LB;
const Eigen::Vector3d elbow(LA, 0, 0);

Eigen::Matrix3d Rz(double t) { return Eigen::AngleAxisd(t, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }
Eigen::Matrix3d Rx(double t) { return Eigen::AngleAxisd(t, Eigen::Vector3d::UnitX()).toRotationMatrix(); }

// Centroidal inertia of a box with edges (ex, ey, ez) along the global axes at q = 0.
Eigen::Matrix3d box(double m, double ex, double ey, double ez) {
  return Eigen::Vector3d(m / 12 * (ey * ey + ez * ez), m / 12 * (ex * ex + ez * ez),
                         m / 12 * (ex * ex + ey * ey)).asDiagonal();
}
const Eigen::Matrix3d IA0 = box(mA, LA, a, b);  // along X, 30 mm along Y, 10 mm along Z
const Eigen::Matrix3d IB0 = box(mB, b, a, LB);  // along Z, 30 mm along Y, 10 mm along X

struct RigidTerms {
  Mat2 M;
  Vec2 gravity_torque;  // −∂V/∂q
};

// Centre-of-mass positions and angular-velocity Jacobians of the two bodies.
void bodies(const Vec2& q, Eigen::Vector3d& cA, Eigen::Vector3d& cB, Eigen::Matrix3d& RA,
            Eigen::Matrix3d& RB) {
  RA = Rz(q[0]);
  RB = RA * Rx(q[1]);
  cA = RA * Eigen::Vector3d(LA / 2, 0, 0);
  cB = RA * (elbow + Rx(q[1]) * Eigen::Vector3d(0, 0, LB / 2));
}

Mat2 mass_matrix(const Vec2& q) {
  Eigen::Vector3d cA, cB;
  Eigen::Matrix3d RA, RB;
  bodies(q, cA, cB, RA, RB);
  // Velocity Jacobians by central differences of the centre positions (exact
  // enough at h = 1e-6 for smooth trig), angular ones by hand.
  Eigen::Matrix<double, 3, 2> JA, JB;
  const double h = 1e-6;
  for (int k = 0; k < 2; ++k) {
    Vec2 qp = q, qm = q;
    qp[k] += h;
    qm[k] -= h;
    Eigen::Vector3d cAp, cBp, cAm, cBm;
    Eigen::Matrix3d r1, r2;
    bodies(qp, cAp, cBp, r1, r2);
    bodies(qm, cAm, cBm, r1, r2);
    JA.col(k) = (cAp - cAm) / (2 * h);
    JB.col(k) = (cBp - cBm) / (2 * h);
  }
  Eigen::Matrix<double, 3, 2> WA = Eigen::Matrix<double, 3, 2>::Zero(), WB;
  WA.col(0) = Eigen::Vector3d::UnitZ();
  WB.col(0) = Eigen::Vector3d::UnitZ();
  WB.col(1) = RA * Eigen::Vector3d::UnitX();
  const Eigen::Matrix3d IA = RA * IA0 * RA.transpose(), IB = RB * IB0 * RB.transpose();
  return mA * JA.transpose() * JA + mB * JB.transpose() * JB + WA.transpose() * IA * WA +
         WB.transpose() * IB * WB;
}

double potential(const Vec2& q) {
  Eigen::Vector3d cA, cB;
  Eigen::Matrix3d RA, RB;
  bodies(q, cA, cB, RA, RB);
  return g * (mA * cA.y() + mB * cB.y());
}

Vec2 acceleration(const Vec2& q, const Vec2& qd, const Vec2& tau) {
  const double h = 1e-5;
  std::array<Mat2, 2> dM;
  Vec2 dV;
  for (int k = 0; k < 2; ++k) {
    Vec2 qp = q, qm = q;
    qp[k] += h;
    qm[k] -= h;
    dM[k] = (mass_matrix(qp) - mass_matrix(qm)) / (2 * h);
    dV[k] = (potential(qp) - potential(qm)) / (2 * h);
  }
  Vec2 c = Vec2::Zero();  // Christoffel: c_i = Σ_jk (∂M_ij/∂q_k − ½ ∂M_jk/∂q_i) q̇_j q̇_k
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j) {
      for (int k = 0; k < 2; ++k) c[i] += (dM[k](i, j) - 0.5 * dM[i](j, k)) * qd[j] * qd[k];
    }
  }
  return mass_matrix(q).ldlt().solve(tau - c - dV);
}

TEST(TwoLinkRigidLimit, InertiaMatchesRigidBodies) {
  MechanismOverrides o;
  o.zero_gravity = true;
  const Mechanism m = test::load("two_link", o);
  // ERLS mass matrix q-block at u = 0 against the rigid one.
  ErlsWorkspace ws(m);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(2 * m.num_coords());
  const Vec2 q(0.4, -0.7);
  x.tail(2) = q;
  erls_mass_and_force(m, x, {Eigen::VectorXd::Zero(2), {}}, ws);
  const Mat2 Mq = ws.M.bottomRightCorner(2, 2);
  const Mat2 Mr = mass_matrix(q);
  EXPECT_LT((Mq - Mr).norm(), 1e-8 * Mr.norm()) << Mq << "\n vs \n" << Mr;
}

TEST(TwoLinkRigidLimit, StiffLimitFollowsRigidTwoBodyModel) {
  MechanismOverrides o;
  o.E_scale = 1e6;
  const Mechanism m = test::load("two_link", o);
  ErlsPlant plant(m, {1e-9, 1e-12, 1e-9, 0.0});
  plant.reset(0.0, static_equilibrium(m, Eigen::VectorXd::Zero(2)).x);
  const Vec2 tau(1.0, 0.3);
  plant.set_input(tau, {});
  // Rigid reference by RK4 with a fine step.
  Vec2 q = Vec2::Zero(), qd = Vec2::Zero();
  const int n = m.num_coords();
  const double h = 1e-4;
  for (int k = 1; k <= 10; ++k) {
    for (int s = 0; s < 1000; ++s) {
      const Vec2 k1q = qd, k1v = acceleration(q, qd, tau);
      const Vec2 k2q = qd + 0.5 * h * k1v, k2v = acceleration(q + 0.5 * h * k1q, k2q, tau);
      const Vec2 k3q = qd + 0.5 * h * k2v, k3v = acceleration(q + 0.5 * h * k2q, k3q, tau);
      const Vec2 k4q = qd + h * k3v, k4v = acceleration(q + h * k3q, k4q, tau);
      q += h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q);
      qd += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    }
    plant.advance_to(0.1 * k);
    EXPECT_NEAR(plant.state()[n + n - 2], q[0], 1e-4) << "q1 at t = " << 0.1 * k;
    EXPECT_NEAR(plant.state()[n + n - 1], q[1], 1e-4) << "q2 at t = " << 0.1 * k;
  }
  EXPECT_GT(std::abs(q[0]), 0.3);
  EXPECT_GT(std::abs(q[1]), 0.3);
}

}  // namespace test_two_link_rigid_limit
