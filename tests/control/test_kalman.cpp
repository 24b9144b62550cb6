// Steady-state Kalman gain and the sampled Kalman observer: closed forms, duality
// with LQR, the filter ARE residual, the ZOH discretization against an
// eigendecomposition, error decay against the eig(F − LH) envelope, tracking a
// simulated linear plant, validation, and no heap allocation per update.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <complex>
#include <cstdlib>
#include <functional>
#include <stdexcept>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>

#include "control/eigenvalues.h"
#include "control/kalman.h"
#include "control/riccati.h"
#include "lti_fixtures.h"

#include "../malloc_counter.h"

namespace flexlab {
namespace test_kalman {

using test::M1;
using test::expect_invalid;

using Eigen::MatrixXd;
using Eigen::VectorXd;

// Mass–spring–damper, m = 1 kg, k = 4 N/m, c = 0.4 N·s/m, force input, position
// measured; process noise enters like the force.
struct Msd {
  MatrixXd F = (MatrixXd(2, 2) << 0, 1, -4, -0.4).finished();
  MatrixXd G = (MatrixXd(2, 1) << 0, 1).finished();
  MatrixXd H = (MatrixXd(1, 2) << 1, 0).finished();
  MatrixXd Qn = M1(1.0);     // [N²·s]
  MatrixXd Rn = M1(1e-2);    // [m²·s]
  VectorXd x_e = (VectorXd(2) << 0.2, 0).finished();  // displaced equilibrium [m, m/s]
  VectorXd u_e = (VectorXd(1) << 0.8).finished();     // k·0.2 [N]
  VectorXd y_e = (VectorXd(1) << 0.2).finished();     // [m]
};

KalmanObserverParams msd_params(const Msd& s, const MatrixXd& L, double Ts) {
  KalmanObserverParams p;
  p.F = s.F, p.G = s.G, p.H = s.H, p.L = L;
  p.x_e = s.x_e, p.u_e = s.u_e, p.y_e = s.y_e, p.Ts = Ts;
  return p;
}

// Exact ZOH of the plant: exp([F G; 0 0] Ts) = [Ad Bd; 0 I].
struct Zoh {
  MatrixXd Ad, Bd;
};
Zoh zoh(const MatrixXd& F, const MatrixXd& G, double Ts) {
  const Eigen::Index n = F.rows(), m = G.cols();
  MatrixXd M = MatrixXd::Zero(n + m, n + m);
  M.topLeftCorner(n, n) = F;
  M.topRightCorner(n, m) = G;
  const MatrixXd E = (M * Ts).exp();
  return {E.topLeftCorner(n, n), E.topRightCorner(n, m)};
}

// ------------------------------------------------------------------ the gain

TEST(KalmanGain, ScalarMatchesClosedForm) {
  // 2fP − P²h²/r + g²q = 0  ⇒  P = (f + √(f² + h²g²q/r)) r/h²,  L = P h / r
  const double cases[][5] = {{-1, 1, 1, 1, 1}, {2, 0.5, 3, 2, 0.1}, {0, 1, 1e-2, 1, 1e-4}};
  for (const auto& c : cases) {
    const double f = c[0], g = c[1], h = c[2], q = c[3], r = c[4];
    const KalmanGain k = kalman_gain(M1(f), M1(g), M1(h), M1(q), M1(r));
    const double P = (f + std::sqrt(f * f + h * h * g * g * q / r)) * r / (h * h);
    EXPECT_NEAR(k.P(0, 0), P, 1e-12 * P);
    EXPECT_NEAR(k.L(0, 0), P * h / r, 1e-12 * P * h / r);
    EXPECT_NEAR(k.observer_poles(0).real(), f - P * h * h / r, 1e-10);
  }
}

TEST(KalmanGain, SolvesFilterAreAndIsDualOfLqr) {
  const Msd s;
  const KalmanGain k = kalman_gain(s.F, s.G, s.H, s.Qn, s.Rn);
  const MatrixXd W = s.G * s.Qn * s.G.transpose();
  const MatrixXd res = s.F * k.P + k.P * s.F.transpose() -
                       k.P * s.H.transpose() * s.Rn.inverse() * s.H * k.P + W;
  EXPECT_LT(res.norm(), 1e-12 * (2 * (s.F * k.P).norm() + W.norm()));
  EXPECT_LT((k.P - k.P.transpose()).norm(), 1e-15);
  EXPECT_GT(k.P.eigenvalues().real().minCoeff(), 0);
  EXPECT_LT((k.L - k.P * s.H.transpose() * s.Rn.inverse()).norm(), 1e-12 * k.L.norm());

  const LqrGain dual = lqr(s.F.transpose(), s.H.transpose(), W, s.Rn);
  EXPECT_LT((k.L - dual.K.transpose()).norm(), 1e-12 * k.L.norm());

  const Eigen::VectorXcd poles = (s.F - k.L * s.H).eigenvalues();
  EXPECT_LT(poles.real().maxCoeff(), 0);
  for (Eigen::Index i = 0; i < poles.size(); ++i) {
    double best = INFINITY;
    for (Eigen::Index j = 0; j < poles.size(); ++j)
      best = std::min(best, std::abs(poles(i) - k.observer_poles(j)));
    EXPECT_LT(best, 1e-10);
  }
}

TEST(KalmanGain, UndetectableSystemThrows) {
  MatrixXd F(2, 2), Gw = MatrixXd::Identity(2, 2), H(1, 2);
  F << 1, 0, 0, -1;  // the unstable mode at +1 is not seen by y
  H << 0, 1;
  try {
    kalman_gain(F, Gw, H, MatrixXd::Identity(2, 2), M1(1));
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("(F,H) not detectable"), std::string::npos) << e.what();
  }
}

TEST(KalmanGain, InvalidInputsNameTheArgument) {
  const Msd s;
  expect_invalid([&] { kalman_gain(s.F, MatrixXd::Ones(3, 1), s.H, s.Qn, s.Rn); },
                 "Gw has 3 rows, F has 2");
  expect_invalid([&] { kalman_gain(s.F, s.G, MatrixXd::Ones(1, 3), s.Qn, s.Rn); },
                 "H has 3 columns, F has 2");
  expect_invalid([&] { kalman_gain(s.F, s.G, s.H, MatrixXd::Identity(2, 2), s.Rn); },
                 "Qn is 2x2, expected 1x1");
  expect_invalid([&] { kalman_gain(s.F, s.G, s.H, M1(-1), s.Rn); },
                 "Qn must be symmetric positive semidefinite");
  expect_invalid([&] { kalman_gain(s.F, s.G, s.H, s.Qn, M1(0)); }, "Rn must be positive definite");
  MatrixXd Fn = s.F;
  Fn(1, 1) = std::nan("");
  expect_invalid([&] { kalman_gain(Fn, s.G, s.H, s.Qn, s.Rn); }, "F has a non-finite entry");
}

// ------------------------------------------------------------- the observer

// Φ = V e^{ΛTs} V⁻¹ and Γ = V diag((e^{λTs} − 1)/λ) V⁻¹ [G L] for F − LH = VΛV⁻¹
// (distinct eigenvalues), computed without a matrix exponential.
TEST(KalmanObserver, DiscretizationMatchesEigendecomposition) {
  const Msd s;
  const KalmanGain k = kalman_gain(s.F, s.G, s.H, s.Qn, s.Rn);
  const double Ts = 0.05;
  const KalmanObserver obs(msd_params(s, k.L, Ts));
  Eigen::ComplexEigenSolver<MatrixXd> es(s.F - k.L * s.H);
  const Eigen::MatrixXcd V = es.eigenvectors(), Vi = V.inverse();
  const Eigen::VectorXcd lam = es.eigenvalues();
  const Eigen::VectorXcd e = (lam * Ts).array().exp();
  const Eigen::VectorXcd phi1 = (e.array() - 1.0) / lam.array();
  const MatrixXd Phi = (V * e.asDiagonal() * Vi).real();
  const Eigen::MatrixXcd Int = V * phi1.asDiagonal() * Vi;
  const MatrixXd Gu = (Int * s.G).real(), Gy = (Int * k.L).real();
  EXPECT_LT((obs.Phi() - Phi).norm(), 1e-13 * Phi.norm());
  EXPECT_LT((obs.Gamma_u() - Gu).norm(), 1e-13 * Gu.norm());
  EXPECT_LT((obs.Gamma_y() - Gy).norm(), 1e-13 * Gy.norm());
}

// Plant at rest at the operating point, estimate started off by e0: then
// e_k = Φᵏ e0 = V e^{Λ t} V⁻¹ e0, so  σ_min(V)‖c_dom‖ e^{αt} ≤ ‖e(t)‖ ≤ κ(V)‖e0‖ e^{αt},
// α = max Re eig(F − LH), c = V⁻¹e0, c_dom its components with Re λ = α.
TEST(KalmanObserver, ErrorDecaysAsObserverPolesPredict) {
  const Msd s;
  const KalmanGain k = kalman_gain(s.F, s.G, s.H, s.Qn, s.Rn);
  const double Ts = 0.01;
  KalmanObserver obs(msd_params(s, k.L, Ts));
  const VectorXd e0 = (VectorXd(2) << 0.05, -0.1).finished();
  obs.reset(0.0, s.x_e + e0);

  Eigen::ComplexEigenSolver<MatrixXd> es(s.F - k.L * s.H);
  const Eigen::MatrixXcd V = es.eigenvectors();
  const Eigen::JacobiSVD<Eigen::MatrixXcd> svd(V);
  const double smax = svd.singularValues()(0), smin = svd.singularValues()(1);
  const double alpha = es.eigenvalues().real().maxCoeff();
  ASSERT_LT(alpha, -0.5);  // the observer is much faster than the plant (−0.2)
  const Eigen::VectorXcd c = V.inverse() * e0;
  double cdom = 0;
  for (Eigen::Index i = 0; i < c.size(); ++i)
    if (es.eigenvalues()(i).real() > alpha - 1e-9) cdom += std::norm(c(i));
  cdom = std::sqrt(cdom);

  for (int step = 1; step <= 600; ++step) {
    obs.update((step - 1) * Ts, s.y_e, s.u_e);
    const double t = step * Ts;
    EXPECT_DOUBLE_EQ(obs.time(), t);
    const double err = (obs.estimate() - s.x_e).norm();
    EXPECT_LE(err, (smax / smin) * e0.norm() * std::exp(alpha * t) * (1 + 1e-9)) << t;
    EXPECT_GE(err, smin * cdom * std::exp(alpha * t) * (1 - 1e-9)) << t;
  }
}

// Simulate the plant (its own ZOH) from rest at the operating point with a force step,
// run the observer on its sampled output, and compare x̂(t_k+1) with x(t_k+1).
struct TrackRun {
  double max_err = 0, final_err = 0;
  std::vector<VectorXd> err;
};
TrackRun track(const Msd& s, const MatrixXd& L, double Ts, double t_end, const VectorXd& e0) {
  const Zoh plant = zoh(s.F, s.G, Ts);
  KalmanObserver obs(msd_params(s, L, Ts));
  obs.reset(0.0, s.x_e + e0);
  VectorXd dx = VectorXd::Zero(2);
  const VectorXd u = s.u_e + VectorXd::Constant(1, 0.5);  // step of 0.5 N at t = 0
  TrackRun run;
  const int steps = static_cast<int>(std::lround(t_end / Ts));
  for (int k = 0; k < steps; ++k) {
    const VectorXd y = s.y_e + s.H * dx;  // y(t_k)
    obs.update(k * Ts, y, u);
    dx = plant.Ad * dx + plant.Bd * (u - s.u_e);  // x(t_k+1)
    run.err.push_back(obs.estimate() - (s.x_e + dx));
    run.max_err = std::max(run.max_err, run.err.back().norm());
  }
  run.final_err = run.err.back().norm();
  return run;
}

TEST(KalmanObserver, TracksSimulatedPlant) {
  const Msd s;
  const KalmanGain k = kalman_gain(s.F, s.G, s.H, s.Qn, s.Rn);
  const VectorXd zero = VectorXd::Zero(2);
  // With exact model and zero initial error the estimate converges to the true state
  // (the observer's fixed point under constant u is the plant's equilibrium) ...
  const TrackRun a = track(s, k.L, 0.01, 250.0, zero);
  EXPECT_LT(a.final_err, 1e-9);
  // ... while the plant moves, holding y over the period lags by O(Ts): the
  // transient error halves with Ts and stays small against the 0.125 m step.
  const TrackRun b = track(s, k.L, 0.005, 250.0, zero);
  EXPECT_GT(a.max_err, 1e-5);
  EXPECT_LT(a.max_err, 0.05 * 0.125);
  EXPECT_NEAR(a.max_err / b.max_err, 2.0, 0.1);
  // Superposition: a wrong initial estimate adds exactly the homogeneous Φᵏ e0.
  const VectorXd e0 = (VectorXd(2) << -0.03, 0.2).finished();
  const TrackRun c = track(s, k.L, 0.01, 5.0, e0);
  const KalmanObserver ref(msd_params(s, k.L, 0.01));
  VectorXd hom = e0;
  for (std::size_t i = 0; i < c.err.size(); ++i) {
    hom = ref.Phi() * hom;
    EXPECT_LT((c.err[i] - a.err[i] - hom).norm(), 1e-13) << i;
  }
}

TEST(KalmanObserver, InvalidParamsNameTheField) {
  const Msd s;
  const MatrixXd L = kalman_gain(s.F, s.G, s.H, s.Qn, s.Rn).L;
  const auto with = [&](const std::function<void(KalmanObserverParams&)>& edit) {
    KalmanObserverParams p = msd_params(s, L, 0.01);
    edit(p);
    return [p] { KalmanObserver o(p); };
  };
  expect_invalid(with([](auto& p) { p.F = MatrixXd::Ones(2, 3); }), "F must be square");
  expect_invalid(with([](auto& p) { p.G = MatrixXd::Ones(3, 1); }), "G is 3x1, expected 2x1");
  expect_invalid(with([](auto& p) { p.H = MatrixXd::Ones(1, 3); }), "H is 1x3, expected 1x2");
  expect_invalid(with([](auto& p) { p.L = MatrixXd::Ones(2, 2); }), "L is 2x2, expected 2x1");
  expect_invalid(with([](auto& p) { p.x_e = VectorXd::Zero(3); }), "x_e has 3 entries, expected 2");
  expect_invalid(with([](auto& p) { p.u_e = VectorXd::Zero(2); }), "u_e has 2 entries, expected 1");
  expect_invalid(with([](auto& p) { p.y_e = VectorXd::Zero(0); }), "y_e has 0 entries, expected 1");
  expect_invalid(with([](auto& p) { p.G(1, 0) = INFINITY; }), "G has a non-finite entry");
  expect_invalid(with([](auto& p) { p.y_e(0) = std::nan(""); }), "y_e has a non-finite entry");
  expect_invalid(with([](auto& p) { p.Ts = 0; }), "Ts must be");
  expect_invalid(with([](auto& p) { p.Ts = -1e-3; }), "Ts must be");
  expect_invalid(with([](auto& p) { p.Ts = std::nan(""); }), "Ts must be");
  expect_invalid(with([](auto& p) { p.L = -p.L * 10; }), "unstable observer");
  expect_invalid(with([](auto& p) { p.state_labels = {"q"}; }), "state_labels has 1 names");

  KalmanObserver o(msd_params(s, L, 0.01));
  expect_invalid([&] { o.update(0, VectorXd::Zero(2), s.u_e); }, "y has 2 entries, expected 1");
  expect_invalid([&] { o.update(0, s.y_e, VectorXd::Zero(3)); }, "u_applied has 3 entries");
  expect_invalid([&] { o.update(0, VectorXd::Constant(1, NAN), s.u_e); }, "y has a non-finite");
  expect_invalid([&] { o.reset(0, VectorXd::Zero(1)); }, "x0_hat has 1 entries, expected 2");
  EXPECT_EQ(o.estimate(), s.x_e);  // failed calls left the estimate alone
}

TEST(KalmanObserver, LabelsAndName) {
  const Msd s;
  const MatrixXd L = kalman_gain(s.F, s.G, s.H, s.Qn, s.Rn).L;
  KalmanObserverParams p = msd_params(s, L, 0.01);
  EXPECT_EQ(KalmanObserver(p).labels(), (std::vector<std::string>{"x_hat[0]", "x_hat[1]"}));
  p.state_labels = {"x", "v"};
  const KalmanObserver o(p);
  EXPECT_EQ(o.labels(), (std::vector<std::string>{"x", "v"}));
  EXPECT_EQ(o.name(), "kalman");
  const Estimator& base = o;
  EXPECT_EQ(base.estimate().size(), 2);
}

// 50-state stiff structure (modes 0.1 … 1e5 rad/s), force noise on every DOF, two
// displacement sensors (1 mm), Ts = 1 ms (ω_max Ts = 100: any explicit discretization
// would explode). The filter ARE must hold, the observer be stable, Φ's eigenvalues
// be e^{λ Ts} of F − LH, and update() must not allocate.
TEST(KalmanObserver, Stiff50StatesExactAndAllocationFree) {
  const test::StiffStructure s = test::stiff_structure(25, 0.1, 1e5, 0.01, 21);
  const Eigen::Index n = s.A.rows();
  MatrixXd Gw = MatrixXd::Zero(n, n / 2);
  Gw.bottomRows(n / 2).setIdentity();
  const MatrixXd Qn = MatrixXd::Identity(n / 2, n / 2), Rn = 1e-6 * MatrixXd::Identity(2, 2);
  const KalmanGain k = kalman_gain(s.A, Gw, s.H, Qn, Rn);
  EXPECT_LT(k.observer_poles.real().maxCoeff(), 0);
  {  // filter ARE, residual relative to the magnitudes of its terms
    const MatrixXd W = Gw * Qn * Gw.transpose(), Ri = Rn.inverse();
    const MatrixXd FP = s.A * k.P, PHt = k.P * s.H.transpose();
    const MatrixXd res = FP + FP.transpose() - PHt * Ri * PHt.transpose() + W;
    const MatrixXd aFP = s.A.cwiseAbs() * k.P.cwiseAbs();
    const MatrixXd mag = aFP + aFP.transpose() +
                         PHt.cwiseAbs() * Ri.cwiseAbs() * PHt.cwiseAbs().transpose() + W.cwiseAbs();
    EXPECT_LT(res.norm() / mag.norm(), 1e-12);
  }
  const double Ts = 1e-3;
  KalmanObserverParams p;
  p.F = s.A, p.G = s.B, p.H = s.H, p.L = k.L;
  p.x_e = VectorXd::Zero(n), p.u_e = VectorXd::Zero(1), p.y_e = VectorXd::Zero(2), p.Ts = Ts;
  KalmanObserver obs(p);

  // Spectrum: eig(Φ) = e^{λ Ts}. The eigenvalues λ of F − LH are themselves only known
  // to ~1e-6 rad/s in these coordinates (entries of 1e10), i.e. e^{λTs} to ~1e-9.
  const Eigen::VectorXcd ephi = eigenvalues(obs.Phi());  // balanced QR (dgeev)
  EXPECT_LT(ephi.cwiseAbs().maxCoeff(), 1.0);
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::complex<double> z = std::exp(k.observer_poles(i) * Ts);
    double best = INFINITY;
    for (Eigen::Index j = 0; j < n; ++j) best = std::min(best, std::abs(ephi(j) - z));
    EXPECT_LT(best, 1e-8) << "lambda = " << k.observer_poles(i);
  }
  // Semigroup: two half periods make one period, Φ(Ts) = Φ(Ts/2)², Γ(Ts) = (I + Φ(Ts/2)) Γ(Ts/2).
  {
    KalmanObserverParams ph = p;
    ph.Ts = Ts / 2;
    const KalmanObserver half(ph);
    const MatrixXd Ph = half.Phi();
    EXPECT_LT((Ph * Ph - obs.Phi()).norm(), 1e-10 * obs.Phi().norm());
    const MatrixXd I = MatrixXd::Identity(n, n);
    EXPECT_LT(((I + Ph) * half.Gamma_u() - obs.Gamma_u()).norm(), 1e-10 * obs.Gamma_u().norm());
    EXPECT_LT(((I + Ph) * half.Gamma_y() - obs.Gamma_y()).norm(), 1e-10 * obs.Gamma_y().norm());
  }

  const VectorXd y = (VectorXd(2) << 1e-3, -2e-3).finished();
  const VectorXd u = VectorXd::Constant(1, 0.5);
  obs.update(0.0, y, u);  // warm
  const double* data = obs.estimate().data();
#ifndef FLEXLAB_NO_MALLOC_COUNT
  g_mallocs = 0;
  g_count_mallocs = true;
#endif
  for (int i = 1; i <= 1000; ++i) obs.update(i * Ts, y, u);
#ifndef FLEXLAB_NO_MALLOC_COUNT
  g_count_mallocs = false;
  EXPECT_EQ(g_mallocs, 0) << "heap allocations during 1000 updates";
  // the counter does see Eigen's allocations:
  g_count_mallocs = true;
  { const VectorXd tmp = obs.estimate() * 2.0; (void)tmp; }
  g_count_mallocs = false;
  EXPECT_GE(g_mallocs, 1);
#endif
  EXPECT_EQ(obs.estimate().data(), data);
  EXPECT_TRUE(obs.estimate().allFinite());
}

}  // namespace test_kalman
}  // namespace flexlab
