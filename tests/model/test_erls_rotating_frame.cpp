// The turning-frame form of the one-joint ERLS dynamics against the general
// element-by-element model: the same ẋ at arbitrary states (spinning, deformed,
// loaded, off the reference angle), and an analytic Jacobian equal to central
// differences of the general right-hand side. Also which mechanisms it takes.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "model/erls_rotating_frame.h"
#include "test_support.h"

using namespace flexlab;

namespace test_erls_rotating_frame {

// A state far from rest: deflections ~ 1 mm / 1 mrad, rates ~ 0.1 m/s, q̇ = 3 rad/s.
Eigen::VectorXd busy_state(const Mechanism& m, double q, unsigned seed) {
  const int nf = m.num_free();
  const int n = nf + 1;
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Eigen::VectorXd x(2 * n);
  for (int i = 0; i < nf; ++i) x[i] = 0.1 * U(gen);
  for (int i = 0; i < nf; ++i) x[n + i] = 1e-3 * U(gen);
  x[nf] = 3.0;
  x[n + nf] = q;
  return x;
}

Mechanism lshape_with_joint_mass(const MechanismOverrides& o = {}) {
  Mechanism m = test::load("lshape", o);
  LumpedMass l;
  l.node = m.point_node.at("joint");
  l.body = m.node_body[l.node];
  l.mass = 0.2;
  l.inertia = Eigen::Vector3d(1e-4, 1e-4, 3e-4);  // symmetric about Z
  m.lumped.push_back(l);
  m.joints[0].rotor_inertia = 0.01;
  return m;
}

double rel_diff(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / b.cwiseAbs().maxCoeff();
}

TEST(ErlsRotatingFrame, TakesOneJointMechanismsOnly) {
  EXPECT_EQ(rotating_frame_obstacle(test::load("lshape")), "");
  EXPECT_NE(rotating_frame_obstacle(test::load("two_link")), "");
  Mechanism m = test::load("lshape");
  LumpedMass l;
  l.node = 2;
  l.body = m.node_body[2];
  l.mass = 0.1;
  l.inertia = Eigen::Vector3d(1e-4, 2e-4, 1e-4);  // not symmetric about Z: turns with the arm
  m.lumped.push_back(l);
  EXPECT_NE(rotating_frame_obstacle(m), "");
  EXPECT_THROW(rotating_frame_model(m), std::invalid_argument);
}

TEST(ErlsRotatingFrame, StateDerivativeEqualsGeneralModel) {
  MechanismOverrides finer;
  finer.elements_per_beam = 3;
  for (const Mechanism& m : {test::load("lshape"), lshape_with_joint_mass(), test::load("lshape", finer)}) {
    const RotatingFrameModel rf = rotating_frame_model(m);
    RotatingFrameWorkspace rws(rf);
    ErlsWorkspace ws(m);
    const int ns = 2 * m.num_coords();
    for (const double q : {0.0, 0.7, 2.0, -2.9}) {
      const Eigen::VectorXd x = busy_state(m, q, 7);
      ErlsInput in{Eigen::VectorXd::Constant(1, 1.5), {}};
      in.loads.push_back({m.tip_node + 1, {0.3, -2.0, 0.5}, {0.01, 0.0, -0.02}});
      in.loads.push_back({1, {1.0, 0.0, 0.0}, {0.0, 0.0, 0.05}});  // on the hub: only its q row counts
      Eigen::VectorXd ref(ns), fast(ns);
      erls_state_derivative(m, x, in, ws, ref);
      rotating_frame_state_derivative(rf, m, x, in, rws, fast);
      EXPECT_LT(rel_diff(fast.head(ns / 2), ref.head(ns / 2)), 1e-10) << m.name << " at q = " << q;
      EXPECT_EQ(fast.tail(ns / 2), x.head(ns / 2));
      EXPECT_NEAR(fast[m.num_free()], ref[m.num_free()], 1e-10 * std::abs(ref[m.num_free()]) + 1e-12);
    }
  }
}

TEST(ErlsRotatingFrame, JacobianMatchesCentralDifferencesOfGeneralModel) {
  const Mechanism m = lshape_with_joint_mass();
  const RotatingFrameModel rf = rotating_frame_model(m);
  RotatingFrameWorkspace rws(rf);
  ErlsWorkspace ws(m);
  const int ns = 2 * m.num_coords();
  Eigen::VectorXd x = busy_state(m, 0.9, 11);
  x.segment(m.num_coords(), m.num_free()) *= 1e-2;  // 10 µm: keeps ẋ moderate for the quotients
  ErlsInput in{Eigen::VectorXd::Constant(1, -0.8), {{m.tip_node + 1, {0.0, 1.0, 0.0}, {0.0, 0.0, 0.0}}}};
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(ns, ns);
  rotating_frame_jacobian(rf, m, x, in, rws, J);
  Eigen::MatrixXd Jn(ns, ns);
  Eigen::VectorXd fp(ns), fm(ns);
  const int nf = m.num_free();
  for (int j = 0; j < ns; ++j) {
    // Steps where rounding (|ẋ| ~ 1e5 here) stays well below each column's size.
    const double d = j < nf ? 1e-4 : j == nf ? 1e-4 : j < ns - 1 ? 1e-8 : 1e-6;
    Eigen::VectorXd xp = x, xm = x;
    xp[j] += d;
    xm[j] -= d;
    erls_state_derivative(m, xp, in, ws, fp);
    erls_state_derivative(m, xm, in, ws, fm);
    Jn.col(j) = (fp - fm) / (2 * d);
  }
  // Column by column, relative to the column's size (entries span 1e-6 … 1e12).
  for (int j = 0; j < ns; ++j) {
    const double scale = Jn.col(j).cwiseAbs().maxCoeff();
    if (scale == 0) {
      EXPECT_EQ(J.col(j).cwiseAbs().maxCoeff(), 0.0) << "column " << j;
      continue;
    }
    EXPECT_LT((J.col(j) - Jn.col(j)).cwiseAbs().maxCoeff(), 1e-6 * scale) << "column " << j;
  }
  EXPECT_EQ(J.bottomLeftCorner(ns / 2, ns / 2), Eigen::MatrixXd::Identity(ns / 2, ns / 2));
}

}  // namespace test_erls_rotating_frame
