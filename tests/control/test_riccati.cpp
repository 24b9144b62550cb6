// Riccati solvers and LQR gains against closed forms, independent algorithms
// (Hamiltonian eigenvectors, Riccati difference iteration, cross-term elimination,
// change of coordinates) and the equations' own residuals.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "control/eigenvalues.h"
#include "control/riccati.h"
#include <unsupported/Eigen/MatrixFunctions>

#include "lti_fixtures.h"

namespace flexlab {
namespace test_riccati {

using test::M1;
using test::expect_invalid;

using Eigen::MatrixXd;
using Eigen::VectorXd;
using test::randn;

double rel(const MatrixXd& a, const MatrixXd& b) { return (a - b).norm() / b.norm(); }

// Stabilizing root of 2ax − b²x²/r + q = 0, x = (a + √(a² + b²q/r)) r/b², written
// as q/(√(a² + b²q/r) − a) when a < 0 to avoid cancellation.
double care_scalar(double a, double b, double q, double r) {
  const double s = std::sqrt(a * a + b * b * q / r);
  return a >= 0 ? (a + s) * r / (b * b) : q / (s - a);
}

// Stabilizing root of b²x² + βx − qr = 0, β = r − a²r − qb² (from the scalar DARE
// x = a²x − a²b²x²/(r + b²x) + q multiplied by r + b²x).
double dare_scalar(double a, double b, double q, double r) {
  const double beta = r - a * a * r - q * b * b;
  const double d = std::sqrt(beta * beta + 4 * b * b * q * r);
  return beta <= 0 ? (-beta + d) / (2 * b * b) : 2 * q * r / (beta + d);
}

// Stabilizing CARE solution from the Hamiltonian's stable eigenvectors (Eigen, no
// SLICOT): H = [A −BR⁻¹Bᵀ; −Q −Aᵀ], X = U₂U₁⁻¹.
MatrixXd care_by_eigenvectors(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q,
                              const MatrixXd& R) {
  const Eigen::Index n = A.rows();
  MatrixXd H(2 * n, 2 * n);
  H << A, -B * R.inverse() * B.transpose(), -Q, -A.transpose();
  Eigen::ComplexEigenSolver<MatrixXd> es(H);
  Eigen::MatrixXcd U(2 * n, n);
  Eigen::Index k = 0;
  for (Eigen::Index i = 0; i < 2 * n; ++i)
    if (es.eigenvalues()(i).real() < 0) U.col(k++) = es.eigenvectors().col(i);
  EXPECT_EQ(k, n);
  const Eigen::MatrixXcd X =
      U.bottomRows(n) * U.topRows(n).inverse();
  EXPECT_LT(X.imag().norm(), 1e-8 * X.real().norm());
  return X.real();
}

// 20 states: real and lightly damped complex eigenvalues with |λ| from 1e-1 to 1e5,
// three unstable, non-normal eigenbasis (cond ≈ 1e2); three inputs.
struct WideSpread {
  MatrixXd A, B, Q, R;
};
WideSpread wide_spread_system(unsigned seed) {
  std::mt19937 rng(seed);
  const int n = 20;
  MatrixXd D = MatrixXd::Zero(n, n);
  // 8 complex pairs and 4 real eigenvalues, magnitudes log-spaced 1e-1 … 1e5.
  int i = 0;
  for (int k = 0; k < 8; ++k, i += 2) {
    const double w = 0.1 * std::pow(1e6, k / 7.0);
    const double sigma = (k == 3) ? +0.02 * w : -0.01 * w;  // one unstable pair
    D(i, i) = sigma;
    D(i + 1, i + 1) = sigma;
    D(i, i + 1) = w;
    D(i + 1, i) = -w;
  }
  const double reals[4] = {0.5, 3.0, -0.2, -4e4};  // two unstable
  for (double r : reals) D(i, i) = r, ++i;
  VectorXd sv(n);
  for (int k = 0; k < n; ++k) sv(k) = std::pow(10.0, -1.0 + 2.0 * k / (n - 1));
  const MatrixXd V =
      test::random_orthogonal(n, rng) * sv.asDiagonal() * test::random_orthogonal(n, rng);
  WideSpread s;
  s.A = V * D * V.inverse();
  s.B = randn(n, 3, rng);
  const MatrixXd C = randn(5, n, rng);
  s.Q = C.transpose() * C + 1e-2 * MatrixXd::Identity(n, n);
  s.R = VectorXd((VectorXd(3) << 1.0, 10.0, 0.1).finished()).asDiagonal();
  return s;
}

std::vector<std::complex<double>> sorted(const Eigen::VectorXcd& v) {
  std::vector<std::complex<double>> out(v.data(), v.data() + v.size());
  std::sort(out.begin(), out.end(), [](auto a, auto b) {
    return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag();
  });
  return out;
}

// ---------------------------------------------------------------- closed forms

TEST(Riccati, ScalarCareMatchesClosedForm) {
  const double cases[][4] = {{1, 1, 1, 1}, {-2, 0.5, 3, 0.1}, {5, 2, 1e-3, 7},
                             {-1e3, 1e-2, 1, 1e-4}, {0, 1, 4, 1}};
  for (const auto& c : cases) {
    const double x = solve_care(M1(c[0]), M1(c[1]), M1(c[2]), M1(c[3]))(0, 0);
    const double ref = care_scalar(c[0], c[1], c[2], c[3]);
    EXPECT_NEAR(x, ref, 1e-12 * std::abs(ref)) << "a=" << c[0] << " b=" << c[1];
  }
}

// ẍ = u with Q = diag(q1, q2), R = 1: X = [√q1·k2  √q1; √q1  k2], k2 = √(2√q1 + q2),
// K = [√q1, k2]. Q = diag(1, 0) gives the textbook K = [1, √2] (closed loop
// s² + √2 s + 1); Q = I gives K = [1, √3] and X = [√3 1; 1 √3] (SLICOT's own SB02OD
// example, SB02OD.res).
TEST(Riccati, DoubleIntegratorLqrGainClosedForm) {
  MatrixXd A(2, 2), B(2, 1);
  A << 0, 1, 0, 0;
  B << 0, 1;
  const double cases[][2] = {{1, 0}, {1, 1}, {4, 0.5}, {1e-4, 1e2}};
  for (const auto& q : cases) {
    const MatrixXd Q = VectorXd((VectorXd(2) << q[0], q[1]).finished()).asDiagonal();
    const LqrGain g = lqr(A, B, Q, M1(1));
    const double k1 = std::sqrt(q[0]), k2 = std::sqrt(2 * std::sqrt(q[0]) + q[1]);
    EXPECT_NEAR(g.K(0, 0), k1, 1e-12 * k1) << q[0] << "," << q[1];
    EXPECT_NEAR(g.K(0, 1), k2, 1e-12 * k2);
    EXPECT_NEAR(g.X(0, 0), k1 * k2, 1e-12 * k1 * k2);
    EXPECT_NEAR(g.X(0, 1), k1, 1e-12 * k1);
    EXPECT_NEAR(g.X(1, 1), k2, 1e-12 * k2);
    // closed loop s² + k2 s + k1: poles (−k2 ± √(k2² − 4k1))/2
    const std::complex<double> disc = std::sqrt(std::complex<double>(k2 * k2 - 4 * k1));
    const auto p = sorted(g.closed_loop_poles);
    const auto ref = sorted((Eigen::VectorXcd(2) << (-k2 - disc) / 2.0, (-k2 + disc) / 2.0).finished());
    for (int i = 0; i < 2; ++i) EXPECT_LT(std::abs(p[i] - ref[i]), 1e-10 * std::abs(ref[i]));
  }
  const LqrGain text = lqr(A, B, VectorXd((VectorXd(2) << 1, 0).finished()).asDiagonal(), M1(1));
  EXPECT_NEAR(text.K(0, 0), 1.0, 1e-12);
  EXPECT_NEAR(text.K(0, 1), std::sqrt(2.0), 1e-12);
}

TEST(Riccati, ScalarDareMatchesClosedForm) {
  const double cases[][4] = {{1, 1, 1, 1}, {1.2, 0.5, 3, 0.1}, {0.3, 2, 1e-3, 7},
                             {-2.5, 1, 1, 1}, {0.999, 1e-2, 1, 1e-4}};
  for (const auto& c : cases) {
    const double x = solve_dare(M1(c[0]), M1(c[1]), M1(c[2]), M1(c[3]))(0, 0);
    const double ref = dare_scalar(c[0], c[1], c[2], c[3]);
    EXPECT_NEAR(x, ref, 1e-11 * std::abs(ref)) << "a=" << c[0] << " b=" << c[1];
    const LqrGain g = dlqr(M1(c[0]), M1(c[1]), M1(c[2]), M1(c[3]));
    const double k = c[1] * ref * c[0] / (c[3] + c[1] * c[1] * ref);
    EXPECT_NEAR(g.K(0, 0), k, 1e-11 * std::abs(k));
    EXPECT_NEAR(g.closed_loop_poles(0).real(), c[0] - c[1] * k, 1e-11);
  }
}

// ------------------------------------------------------- independent algorithms

TEST(Riccati, CareMatchesHamiltonianEigenvectors) {
  std::mt19937 rng(7);
  const MatrixXd A = randn(6, 6, rng);  // generic: some unstable eigenvalues
  const MatrixXd B = randn(6, 2, rng);
  const MatrixXd C = randn(3, 6, rng);
  const MatrixXd Q = C.transpose() * C;
  const MatrixXd R = (MatrixXd(2, 2) << 2, 0.3, 0.3, 0.5).finished();
  const MatrixXd X = solve_care(A, B, Q, R);
  EXPECT_LT(rel(X, care_by_eigenvectors(A, B, Q, R)), 1e-9);
}

TEST(Riccati, DareMatchesRiccatiDifferenceIteration) {
  std::mt19937 rng(11);
  MatrixXd A = randn(4, 4, rng);
  A *= 1.3 / A.eigenvalues().cwiseAbs().maxCoeff();  // spectral radius 1.3: unstable
  const MatrixXd B = randn(4, 2, rng);
  const MatrixXd Q = MatrixXd::Identity(4, 4);
  const MatrixXd R = MatrixXd::Identity(2, 2) * 0.5;
  MatrixXd P = Q;  // value iteration, converges to the stabilizing solution
  for (int k = 0; k < 5000; ++k) {
    const MatrixXd W = R + B.transpose() * P * B;
    P = A.transpose() * P * A -
        A.transpose() * P * B * W.ldlt().solve(B.transpose() * P * A) + Q;
  }
  const LqrGain g = dlqr(A, B, Q, R);
  EXPECT_LT(rel(g.X, P), 1e-10);
  const MatrixXd Kref =
      (R + B.transpose() * P * B).ldlt().solve(B.transpose() * P * A);
  EXPECT_LT(rel(g.K, Kref), 1e-10);
  EXPECT_LT(g.closed_loop_poles.cwiseAbs().maxCoeff(), 1.0);
}

// J = ∫ xᵀQx + 2xᵀNu + uᵀRu with u = v − R⁻¹Nᵀx becomes a problem without cross term
// on Ã = A − BR⁻¹Nᵀ, Q̃ = Q − NR⁻¹Nᵀ (same X): SB02OD's JOBL='N' path vs JOBL='Z'.
TEST(Riccati, CrossTermEqualsEliminatedProblem) {
  std::mt19937 rng(3);
  const MatrixXd A = randn(5, 5, rng), B = randn(5, 2, rng);
  const MatrixXd C = randn(5, 5, rng), Dm = randn(5, 2, rng);
  // [Q N; Nᵀ R] = [C D]ᵀ[C D] + δI  ≥ 0 by construction
  const MatrixXd Q = C.transpose() * C + 0.1 * MatrixXd::Identity(5, 5);
  const MatrixXd N = C.transpose() * Dm;
  const MatrixXd R = Dm.transpose() * Dm + 0.1 * MatrixXd::Identity(2, 2);
  const MatrixXd At = A - B * R.ldlt().solve(N.transpose());
  const MatrixXd Qt = Q - N * R.ldlt().solve(N.transpose());
  const MatrixXd Qts = 0.5 * (Qt + Qt.transpose());

  const LqrGain c = lqr(A, B, Q, R, N);
  EXPECT_LT(rel(c.X, solve_care(At, B, Qts, R)), 1e-10);
  EXPECT_LT(rel(c.K, R.ldlt().solve(B.transpose() * c.X + N.transpose())), 1e-12);
  EXPECT_LT(care_residual(A, B, Q, R, N, c.X), 1e-12);

  const MatrixXd Ad = A * (0.9 / A.eigenvalues().cwiseAbs().maxCoeff()) +
                      0.5 * MatrixXd::Identity(5, 5);  // some |λ| > 1
  const MatrixXd Adt = Ad - B * R.ldlt().solve(N.transpose());
  const LqrGain d = dlqr(Ad, B, Q, R, N);
  EXPECT_LT(rel(d.X, solve_dare(Adt, B, Qts, R)), 1e-10);
  EXPECT_LT(dare_residual(Ad, B, Q, R, N, d.X), 1e-12);
  EXPECT_LT(d.closed_loop_poles.cwiseAbs().maxCoeff(), 1.0);
}

// ------------------------------------------------------------ stiff, wide spread

// Residual of AᵀX + XA − XBR⁻¹BᵀX + Q, normwise (‖Res‖_F over the sum of the terms'
// norms) and componentwise (max |Res_ij| over the sum of the terms' magnitudes).
struct CareRes {
  double normwise, componentwise;
};
CareRes care_res(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R,
                 const MatrixXd& X) {
  const MatrixXd Ri = R.inverse();
  const MatrixXd AtX = A.transpose() * X, XB = X * B, XGX = XB * Ri * XB.transpose();
  const MatrixXd res = AtX + AtX.transpose() - XGX + Q;
  const MatrixXd aAtX = A.cwiseAbs().transpose() * X.cwiseAbs();
  const MatrixXd mag = aAtX + aAtX.transpose() +
                       XB.cwiseAbs() * Ri.cwiseAbs() * XB.cwiseAbs().transpose() + Q.cwiseAbs();
  return {res.norm() / (2 * AtX.norm() + XGX.norm() + Q.norm()),
          (res.cwiseAbs().array() / mag.array()).maxCoeff()};
}

TEST(Riccati, WideSpread20StateResidualAndStability) {
  const WideSpread s = wide_spread_system(2024);
  const Eigen::VectorXcd open = s.A.eigenvalues();
  ASSERT_GT(open.real().maxCoeff(), 0);  // the test needs an unstable plant
  ASSERT_GT(open.cwiseAbs().maxCoeff() / open.cwiseAbs().minCoeff(), 1e5);
  for (bool balance : {true, false}) {
    RiccatiOptions opt;
    opt.balance = balance;
    const RiccatiSolution sol =
        solve_riccati(RiccatiKind::continuous, s.A, s.B, s.Q, s.R, MatrixXd(), opt);
    const CareRes r = care_res(s.A, s.B, s.Q, s.R, sol.X);
    EXPECT_LT(r.normwise, 1e-9) << "balance=" << balance;
    EXPECT_LT(r.componentwise, 1e-11) << "balance=" << balance;
    EXPECT_LT(sol.closed_loop_poles.real().maxCoeff(), 0);
    EXPECT_LT((s.A - s.B * sol.K).eigenvalues().real().maxCoeff(), 0);  // Eigen's own opinion
    EXPECT_EQ((sol.X - sol.X.transpose()).norm(), 0.0);
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<MatrixXd>(sol.X).eigenvalues().minCoeff(), 0);
  }
}

// 25 modes 0.1 … 1e5 rad/s in physical coordinates (A entries up to 1e10), then each
// state rescaled by 10^±3 (x = Tξ, as if mixing mm, m, rad, mrad/s …). The feedback
// law must not depend on the coordinates: K_x T = K_ξ, X_ξ = T X_x T, equal closed-loop
// poles, and both equations satisfied to (nearly) working precision entry by entry.
// How close "equal" can be is set by the data, not the solver: merely rounding T A T⁻¹
// to doubles moves the open-loop eigenvalues by δ ≈ 1e-6 rad/s (entries of 1e10 carry
// absolute errors of 1e-6); the closed-loop poles must agree within 20 δ, and K, X
// (condition ~ (ω_max/ω_min)² ε) within 1e-5.
TEST(Riccati, Stiff50StateIsCoordinateInvariant) {
  const test::StiffStructure s = test::stiff_structure(25, 0.1, 1e5, 0.01, 5);
  const Eigen::Index n = s.A.rows();
  ASSERT_EQ(n, 50);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-3, 3);
  VectorXd d(n);
  for (Eigen::Index i = 0; i < n; ++i) d(i) = std::pow(10.0, u(rng));
  const MatrixXd T = d.asDiagonal();
  const MatrixXd Ti = d.cwiseInverse().asDiagonal();
  MatrixXd Qxi = MatrixXd::Identity(n, n);
  Qxi.bottomRightCorner(n / 2, n / 2) *= 1e-6;  // weigh velocities less
  const MatrixXd R = M1(1e-2);
  const MatrixXd Ax = T * s.A * Ti, Bx = T * s.B, Qx = Ti * Qxi * Ti;

  double delta = 0;  // eigenvalue sensitivity of the data itself
  {
    // balanced QR (dgeev); Eigen's unbalanced EigenSolver is off by ~1e6 on Ax
    const auto oa = sorted(eigenvalues(s.A)), ob = sorted(eigenvalues(Ax));
    for (std::size_t i = 0; i < oa.size(); ++i) delta = std::max(delta, std::abs(oa[i] - ob[i]));
  }
  ASSERT_LT(delta, 1e-4);

  const RiccatiSolution a = solve_riccati(RiccatiKind::continuous, s.A, s.B, Qxi, R, MatrixXd());
  const RiccatiSolution b = solve_riccati(RiccatiKind::continuous, Ax, Bx, Qx, R, MatrixXd());

  EXPECT_LT(care_res(s.A, s.B, Qxi, R, a.X).componentwise, 1e-12);
  EXPECT_LT(care_res(Ax, Bx, Qx, R, b.X).componentwise, 1e-12);
  EXPECT_LT(rel(b.K * T, a.K), 1e-5);
  EXPECT_LT(rel(T * b.X * T, a.X), 1e-5);
  const auto pa = sorted(a.closed_loop_poles), pb = sorted(b.closed_loop_poles);
  for (std::size_t i = 0; i < pa.size(); ++i)
    EXPECT_LT(std::abs(pa[i] - pb[i]), 20 * delta + 1e-12 * std::abs(pa[i])) << i;
  // Stabilizing, and no mode less damped than in open loop (Re λ ≤ −ζω_min).
  EXPECT_LT(a.closed_loop_poles.real().maxCoeff(), -0.01 * s.omega.minCoeff());
}

// The Kalman-filter dual of the stiff structure with force noise on every DOF: the
// Hamiltonian's eigenvalues run from ~1e-2 to 1e5, and SB02OD, even balanced, loses
// the stable subspace (INFO=4 or a non-stabilizing X). The A here (= Fᵀ) is stable, so
// Newton–Kleinman from K = 0 must take over and deliver a verified solution.
TEST(Riccati, StiffFilterDualFallsBackToKleinman) {
  const test::StiffStructure s = test::stiff_structure(25, 0.1, 1e5, 0.01, 21);
  const Eigen::Index n = s.A.rows();
  MatrixXd W = MatrixXd::Zero(n, n);
  W.bottomRightCorner(n / 2, n / 2).setIdentity();
  const MatrixXd A = s.A.transpose(), B = s.H.transpose(), R = 1e-2 * MatrixXd::Identity(2, 2);
  const RiccatiSolution sol = solve_riccati(RiccatiKind::continuous, A, B, W, R, MatrixXd());
  EXPECT_STREQ(sol.method, "Newton-Kleinman");
  const MatrixXd Ri = R.inverse(), AtX = A.transpose() * sol.X, XB = sol.X * B;
  const MatrixXd res = AtX + AtX.transpose() - XB * Ri * XB.transpose() + W;
  const MatrixXd aAtX = A.cwiseAbs().transpose() * sol.X.cwiseAbs();
  const MatrixXd mag = aAtX + aAtX.transpose() +
                       XB.cwiseAbs() * Ri.cwiseAbs() * XB.cwiseAbs().transpose() + W;
  EXPECT_LT(res.norm() / mag.norm(), 1e-12);
  EXPECT_LT(eigenvalues(A - B * sol.K).real().maxCoeff(), 0);
  // Without the fallback the same problem must be refused, not answered wrongly.
  RiccatiOptions no_fallback;
  no_fallback.kleinman_iterations = 0;
  EXPECT_THROW(solve_riccati(RiccatiKind::continuous, A, B, W, R, MatrixXd(), no_fallback),
               std::runtime_error);
}

// The same structure sampled at 1 ms (exact ZOH): dlqr on 50 states whose eigenvalues
// crowd the unit circle (|z| from 0.37 to 1 − 1e-6).
TEST(Riccati, Stiff50StateDiscreteAgreesWithDifferenceIteration) {
  const test::StiffStructure s = test::stiff_structure(25, 0.1, 1e5, 0.01, 5);
  const Eigen::Index n = s.A.rows();
  const double Ts = 1e-3;
  MatrixXd M = MatrixXd::Zero(n + 1, n + 1);
  M.topLeftCorner(n, n) = s.A * Ts;
  M.topRightCorner(n, 1) = s.B * Ts;
  const MatrixXd E = M.exp();
  const MatrixXd Ad = E.topLeftCorner(n, n), Bd = E.topRightCorner(n, 1);
  const MatrixXd Q = MatrixXd::Identity(n, n), R = M1(1e-2);
  const LqrGain g = dlqr(Ad, Bd, Q, R);
  EXPECT_LT(g.closed_loop_poles.cwiseAbs().maxCoeff(), 1.0);
  // One step of the Riccati difference equation must map X to itself, to rounding of
  // the terms being added (their magnitudes; entries of X span many decades here).
  const MatrixXd W = R + Bd.transpose() * g.X * Bd;
  const MatrixXd AtXB = Ad.transpose() * g.X * Bd;
  const MatrixXd next = Ad.transpose() * g.X * Ad - AtXB * W.ldlt().solve(AtXB.transpose()) + Q;
  const MatrixXd aX = g.X.cwiseAbs(), aAtXB = AtXB.cwiseAbs();
  const MatrixXd mag = Ad.cwiseAbs().transpose() * aX * Ad.cwiseAbs() + aX +
                       aAtXB * W.inverse().cwiseAbs() * aAtXB.transpose() + Q;
  EXPECT_LT((next - g.X).norm() / mag.norm(), 1e-13);
  EXPECT_LT((g.K - W.ldlt().solve(Bd.transpose() * g.X * Ad)).norm(), 1e-10 * g.K.norm());
}

// ------------------------------------------------------------- invalid inputs

TEST(Riccati, InvalidInputsNameTheArgument) {
  const MatrixXd A = MatrixXd::Identity(4, 4), B = MatrixXd::Ones(4, 1);
  const MatrixXd Q = MatrixXd::Identity(4, 4), R = M1(1);
  expect_invalid([&] { solve_care(A, MatrixXd::Ones(3, 1), Q, R); }, "B has 3 rows, A has 4");
  expect_invalid([&] { solve_care(MatrixXd::Ones(4, 3), B, Q, R); }, "A must be square");
  expect_invalid([&] { solve_care(A, B, MatrixXd::Identity(3, 3), R); }, "Q is 3x3, expected 4x4");
  expect_invalid([&] { solve_care(A, B, Q, MatrixXd::Identity(2, 2)); }, "R is 2x2, expected 1x1");
  expect_invalid([&] { solve_care(A, B, Q, M1(-1)); }, "R must be positive definite");
  expect_invalid([&] { solve_dare(A, B, Q, M1(0)); }, "R must be positive definite");
  MatrixXd Qns = Q;
  Qns(0, 1) = 0.5;
  expect_invalid([&] { solve_care(A, B, Qns, R); }, "Q must be symmetric");
  MatrixXd Qind = Q;
  Qind(2, 2) = -1;
  expect_invalid([&] { lqr(A, B, Qind, R); }, "Q must be symmetric positive semidefinite");
  MatrixXd Anan = A;
  Anan(1, 2) = std::nan("");
  expect_invalid([&] { solve_care(Anan, B, Q, R); }, "A has a non-finite entry");
  MatrixXd Binf = B;
  Binf(3, 0) = INFINITY;
  expect_invalid([&] { dlqr(A, Binf, Q, R); }, "B has a non-finite entry");
  expect_invalid([&] { solve_care(A, B, Q, R, MatrixXd::Ones(4, 2)); }, "N is 4x2, expected 4x1");
  expect_invalid([&] { solve_care(A, B, Q, R, MatrixXd::Constant(4, 1, 3.0)); },
                 "Q - N R^-1 N^T must be symmetric positive semidefinite");
  // the function is named too
  expect_invalid([&] { dlqr(A, MatrixXd::Ones(3, 1), Q, R); }, "dlqr:");
}

TEST(Riccati, UnstabilizableSystemThrows) {
  MatrixXd A(2, 2), B(2, 1);
  A << 1, 0, 0, -1;  // the unstable mode at +1 is not reachable from u
  B << 0, 1;
  const MatrixXd Q = MatrixXd::Identity(2, 2), R = M1(1);
  for (int discrete = 0; discrete < 2; ++discrete) {
    const MatrixXd Ak = discrete ? MatrixXd(A + MatrixXd::Identity(2, 2) * 0.6) : A;  // λ = 1.6, 0.4
    try {
      discrete ? dlqr(Ak, B, Q, R) : lqr(Ak, B, Q, R);
      ADD_FAILURE() << "no exception (discrete=" << discrete << ")";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("not stabilizable"), std::string::npos) << e.what();
    }
  }
}

TEST(Riccati, UndetectableModeOnImaginaryAxisThrows) {
  // ẋ = u with zero state weight: the optimal u is 0, the closed loop pole stays at 0.
  EXPECT_THROW(lqr(M1(0), M1(1), M1(0), M1(1)), std::runtime_error);
  // Undamped oscillator, weight only on an unrelated stable state.
  MatrixXd A = MatrixXd::Zero(3, 3), B = MatrixXd::Zero(3, 1), Q = MatrixXd::Zero(3, 3);
  A(0, 1) = 1, A(1, 0) = -1, A(2, 2) = -1;
  B(1, 0) = 1, B(2, 0) = 1;
  Q(2, 2) = 1;
  EXPECT_THROW(solve_care(A, B, Q, M1(1)), std::runtime_error);
}

}  // namespace test_riccati
}  // namespace flexlab
