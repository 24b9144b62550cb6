// MPC (control/mpc_controller.h) against independent results: the unconstrained
// optimum by brute-force least squares over simulated unit moves, discrete LQR for
// long horizons, the bounds in closed loop, soft output limits, the fallback when
// the QP is not solved, and the parameter checks.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "control/mpc_controller.h"
#include "control/riccati.h"

namespace flexlab {
namespace test_mpc {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// Double integrator sampled at Ts (exact ZOH): position, velocity; force input.
struct DoubleIntegrator {
  double Ts = 0.05;
  MatrixXd A = (MatrixXd(2, 2) << 1, 0.05, 0, 1).finished();
  MatrixXd B = (MatrixXd(2, 1) << 0.5 * 0.05 * 0.05, 0.05).finished();
};

MpcParams base_params(int Hp, int Hc) {
  DoubleIntegrator di;
  MpcParams p;
  p.A = di.A;
  p.B = di.B;
  p.C = MatrixXd::Identity(2, 2);
  p.Q = (VectorXd(2) << 10.0, 1.0).finished();
  p.R1 = MatrixXd::Constant(1, 1, 0.1);
  p.R2 = MatrixXd::Constant(1, 1, 0.5);
  p.Hp = Hp;
  p.Hc = Hc;
  p.Ts = di.Ts;
  p.x_e = VectorXd::Zero(2);
  p.w_e = VectorXd::Zero(1);
  p.ref_outputs = {0};
  p.r_e = VectorXd::Zero(1);
  p.w_min = VectorXd::Constant(1, -1e6);
  p.w_max = VectorXd::Constant(1, 1e6);
  return p;
}

// Cost of a move sequence by direct simulation of the model (no prediction matrices).
double simulated_cost(const MpcParams& p, const VectorXd& x0, double w_prev, double r,
                      const VectorXd& dW) {
  VectorXd x = x0;
  double w = w_prev, J = 0;
  for (int j = 0; j < p.Hp; ++j) {
    if (j < p.Hc) {
      w += dW[j];
      J += p.R1(0, 0) * dW[j] * dW[j];
    }
    // Steady state of a double integrator at position r: x_s = (r, 0), w_s = 0.
    if (j < p.Hc) J += p.R2(0, 0) * w * w;
    x = p.A * x + p.B * w;
    const VectorXd e = p.C * x - (VectorXd(2) << r, 0).finished();
    J += e.dot(p.Q.asDiagonal() * e);
  }
  return J;
}

// The unconstrained minimiser of a quadratic J(z) found from J's values alone: the
// Hessian and gradient by exact second differences (J is quadratic), then a solve.
VectorXd brute_force_minimiser(const MpcParams& p, const VectorXd& x0, double w_prev, double r) {
  const int n = p.Hc;
  auto J = [&](const VectorXd& z) { return simulated_cost(p, x0, w_prev, r, z); };
  const VectorXd z0 = VectorXd::Zero(n);
  const double J0 = J(z0);
  MatrixXd H(n, n);
  VectorXd g(n);
  const double h = 1.0;  // exact for a quadratic, any step
  for (int i = 0; i < n; ++i) {
    VectorXd ei = VectorXd::Zero(n);
    ei[i] = h;
    g[i] = (J(ei) - J(-ei)) / (2 * h);
    for (int k = 0; k < n; ++k) {
      VectorXd ek = VectorXd::Zero(n);
      ek[k] = h;
      H(i, k) = (J(ei + ek) - J(ei) - J(ek) + J0) / (h * h);
    }
  }
  return -H.ldlt().solve(g);
}

TEST(Mpc, UnconstrainedEqualsBruteForceLeastSquares) {
  MpcParams p = base_params(15, 6);
  MpcController mpc(p);
  mpc.reset(0);
  const VectorXd x0 = (VectorXd(2) << 0.3, -0.2).finished();
  const VectorXd r = VectorXd::Constant(1, 1.0);
  const VectorXd u = mpc.update(0, x0, r);
  const VectorXd z = brute_force_minimiser(p, x0, 0.0, 1.0);
  ASSERT_EQ(mpc.status(), MpcStatus::ok);
  EXPECT_TRUE(mpc.last_qp().active.empty());
  EXPECT_NEAR(u[0], z[0], 1e-8 * (1 + std::abs(z[0])));
  EXPECT_NEAR((mpc.last_qp().z - z).norm(), 0, 1e-7 * (1 + z.norm()));
}

TEST(Mpc, LongHorizonFirstMoveApproachesDiscreteLqr) {
  // With R1 = 0 the cost is Σ xᵀCᵀQCx + wᵀR2w: discrete LQR as Hp = Hc → ∞.
  MpcParams p = base_params(400, 400);
  p.R1 = MatrixXd::Zero(1, 1);
  const LqrGain g = dlqr(p.A, p.B, MatrixXd(p.Q.asDiagonal()), p.R2);
  MpcController mpc(p);
  for (const VectorXd& x0 : {VectorXd((VectorXd(2) << 1.0, 0.0).finished()),
                             VectorXd((VectorXd(2) << -0.4, 2.0).finished())}) {
    mpc.reset(0);
    const double u = mpc.update(0, x0, VectorXd::Zero(1))[0];
    const double u_lqr = -(g.K * x0)(0);
    EXPECT_NEAR(u, u_lqr, 1e-6 * std::abs(u_lqr)) << "x0 = " << x0.transpose();
  }
  // A short horizon is measurably different: the test can fail.
  MpcParams s = p;
  s.Hp = s.Hc = 5;
  MpcController short_mpc(s);
  short_mpc.reset(0);
  const VectorXd x0 = (VectorXd(2) << 1.0, 0.0).finished();
  EXPECT_GT(std::abs(short_mpc.update(0, x0, VectorXd::Zero(1))[0] + (g.K * x0)(0)), 1e-3);
}

TEST(Mpc, InputBoundsHoldInClosedLoopAndTheTargetIsReached) {
  MpcParams p = base_params(30, 5);
  p.w_min[0] = -0.8;
  p.w_max[0] = 0.5;
  MpcController mpc(p);
  mpc.reset(0);
  VectorXd x = VectorXd::Zero(2);
  bool active_seen = false;
  for (int k = 0; k < 400; ++k) {
    const double u = mpc.update(k * p.Ts, x, VectorXd::Constant(1, 1.0))[0];
    ASSERT_EQ(mpc.status(), MpcStatus::ok);
    EXPECT_GE(u, p.w_min[0] - 1e-12);
    EXPECT_LE(u, p.w_max[0] + 1e-12);
    active_seen = active_seen || !mpc.last_qp().active.empty();
    x = p.A * x + p.B * u;
  }
  EXPECT_TRUE(active_seen);
  EXPECT_NEAR(x[0], 1.0, 1e-6);
  EXPECT_NEAR(x[1], 0.0, 1e-6);
}

TEST(Mpc, SoftOutputBoundLimitsOvershoot) {
  auto overshoot = [](MpcParams p) {
    MpcController mpc(p);
    mpc.reset(0);
    VectorXd x = VectorXd::Zero(2);
    double peak = 0, slack = 0;
    for (int k = 0; k < 300; ++k) {
      const double u = mpc.update(k * p.Ts, x, VectorXd::Constant(1, 1.0))[0];
      EXPECT_EQ(mpc.status(), MpcStatus::ok);
      slack = std::max(slack, mpc.signals()[5]);
      x = p.A * x + p.B * u;
      peak = std::max(peak, x[0]);
    }
    EXPECT_GE(slack, 0.0);
    return peak - 1.0;
  };
  MpcParams p = base_params(30, 10);
  p.R1(0, 0) = 0.0;
  p.R2(0, 0) = 1e-3;
  p.Q << 100.0, 0.0;  // position only: an aggressive, overshooting design
  const double free = overshoot(p);
  p.Cc = (MatrixXd(1, 2) << 1, 0).finished();
  p.yc_min = VectorXd::Constant(1, -INFINITY);
  p.yc_max = VectorXd::Constant(1, 1.02);
  const double bounded = overshoot(p);
  EXPECT_GT(free, 0.03);
  EXPECT_LT(bounded, 0.021);
}

TEST(Mpc, UnsolvedQpHoldsThePreviousCommand) {
  MpcParams p = base_params(30, 10);
  p.w_min[0] = -0.2;
  p.w_max[0] = 0.2;
  p.qp_max_iterations = 1;  // too few for a problem with several active bounds
  MpcController mpc(p);
  mpc.reset(0);
  const VectorXd x0 = (VectorXd(2) << -3.0, 0.0).finished();
  const VectorXd u = mpc.update(0, x0, VectorXd::Zero(1));
  EXPECT_EQ(mpc.status(), MpcStatus::iteration_limit);
  EXPECT_FALSE(mpc.status_message().empty());
  EXPECT_EQ(u[0], 0.0);  // the previous command (zero at start), within the bounds
}

TEST(Mpc, BadParametersNameTheField) {
  auto message = [](MpcParams p) {
    try {
      MpcController c(p);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  MpcParams p = base_params(10, 5);
  p.Hc = 11;
  EXPECT_NE(message(p).find("mpc.Hc"), std::string::npos);
  p = base_params(10, 5);
  p.Q[1] = NAN;
  EXPECT_NE(message(p).find("mpc.Q[1]"), std::string::npos);
  p = base_params(10, 5);
  p.R1(0, 0) = -1;
  EXPECT_NE(message(p).find("R1"), std::string::npos);
  p = base_params(10, 5);
  p.w_min[0] = 1;
  p.w_max[0] = -1;
  EXPECT_NE(message(p).find("mpc.w_min[0]"), std::string::npos);
  p = base_params(10, 5);
  p.Ts = 0;
  EXPECT_NE(message(p).find("mpc.Ts"), std::string::npos);
}

}  // namespace test_mpc
}  // namespace flexlab
