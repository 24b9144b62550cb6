// ModalKalmanFilter against the plain DiscreteKalmanFilter on the full ZOH model: the
// Kalman filter does not depend on coordinates, so where the full filter exists (every
// mode well damped) the two must estimate the same states from the same data — also
// with a mode the input cannot reach, which the modal filter drops. And its
// linear_filter() must reproduce its own estimates.
#include <gtest/gtest.h>

#include <cmath>

#include "control/discrete_kalman.h"
#include "control/discretize.h"
#include "control/modal_kalman.h"
#include "control/modal_realization.h"

#include "lti_fixtures.h"

namespace flexlab {
namespace test_modal_kalman {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using test::expect_invalid;

struct Case {
  StateSpace sys;  // continuous, deviations
  VectorXd x_e, u_e, y_e;
};

// Two damped oscillators (ζ 0.2 and 0.3) and a real pole, mixed; unreachable = true
// makes the second oscillator unreachable from u.
Case make_case(bool unreachable) {
  MatrixXd Am = MatrixXd::Zero(5, 5);
  Am.block(0, 0, 2, 2) << -1, 5, -5, -1;
  Am.block(2, 2, 2, 2) << -3, 10, -10, -3;
  Am(4, 4) = -2;
  std::mt19937 rng(11);
  MatrixXd Bm = test::randn(5, 1, rng), Cm = test::randn(2, 5, rng);
  if (unreachable) Bm.middleRows(2, 2).setZero();
  const MatrixXd S = MatrixXd::Identity(5, 5) + 0.4 * test::randn(5, 5, rng);
  Case c;
  c.sys = StateSpace{S * Am * S.inverse(), S * Bm, Cm * S.inverse(), MatrixXd::Zero(2, 1), 0.0};
  c.x_e = VectorXd::LinSpaced(5, 0.1, 0.5);
  c.u_e = VectorXd::Constant(1, 0.2);
  c.y_e = c.sys.C * c.x_e;
  return c;
}

void expect_same_estimates(bool unreachable) {
  const Case c = make_case(unreachable);
  const double Ts = 0.02, qn = 2.0;
  const MatrixXd Rd = (MatrixXd(2, 2) << 1e-3, 0, 0, 4e-3).finished();
  ModalKalmanParams mp{c.sys, MatrixXd::Constant(1, 1, qn), 0.0, Rd, c.x_e, c.u_e, c.y_e, Ts, 1e-8, {}};
  ModalKalmanFilter modal(mp);
  EXPECT_EQ(modal.dropped_modes(), unreachable ? 1 : 0);
  EXPECT_EQ(modal.order(), unreachable ? 3 : 5);
  const StateSpace d = c2d_zoh(c.sys, Ts);
  DiscreteKalmanParams fp{d.A, d.B, d.C, d.B * (qn / Ts) * d.B.transpose(), Rd, c.x_e, c.u_e, c.y_e, Ts, {}};
  if (unreachable) fp.Qd += 1e-30 * MatrixXd::Identity(5, 5);  // PSD to rounding
  DiscreteKalmanFilter plain(fp);
  // Start both off by a vector in the kept modes' span (an unreachable mode's estimate
  // stays where it starts in both filters).
  const ModalRealization mr = modal_realization(c.sys);
  const VectorXd x0_hat = c.x_e + mr.T * VectorXd::LinSpaced(mr.T.cols(), 0.3, -0.2);
  modal.reset(0, x0_hat);
  plain.reset(0, x0_hat);
  VectorXd x = c.x_e + mr.T * VectorXd::Constant(mr.T.cols(), 0.1);  // the truth
  double worst = 0;
  for (int k = 0; k < 300; ++k) {
    const VectorXd u = VectorXd::Constant(1, c.u_e(0) + std::sin(0.3 * k));
    const VectorXd y = c.y_e + c.sys.C * (x - c.x_e) + 1e-3 * VectorXd::Constant(2, std::cos(1.7 * k));
    worst = std::max(worst, (modal.filtered(k * Ts, y) - plain.filtered(k * Ts, y)).norm());
    modal.update(k * Ts, y, u);
    plain.update(k * Ts, y, u);
    worst = std::max(worst, (modal.estimate() - plain.estimate()).norm());
    x = c.x_e + d.A * (x - c.x_e) + d.B * (u - c.u_e);
  }
  EXPECT_LT(worst, 1e-9) << (unreachable ? "with" : "without") << " an unreachable mode";
}

TEST(ModalKalman, EstimatesWhatTheFullFilterEstimates) { expect_same_estimates(false); }

TEST(ModalKalman, DroppingAnUnreachableModeChangesNoEstimate) { expect_same_estimates(true); }

TEST(ModalKalman, ItsLinearFilterReproducesItsEstimates) {
  const Case c = make_case(true);
  const double Ts = 0.02;
  ModalKalmanParams mp{c.sys, MatrixXd::Constant(1, 1, 1.0), 0.5, MatrixXd::Identity(2, 2) * 1e-2,
                       c.x_e, c.u_e, c.y_e, Ts, 1e-8, {}};
  ModalKalmanFilter f(mp);
  const auto lf = f.linear_filter();
  ASSERT_TRUE(lf.has_value());
  f.reset(0, c.x_e);
  VectorXd xh = VectorXd::Zero(5);  // deviations
  double worst = 0;
  for (int k = 0; k < 50; ++k) {
    const VectorXd y = c.y_e + VectorXd::Constant(2, 0.1 * std::sin(0.5 * k));
    const VectorXd u = c.u_e + VectorXd::Constant(1, std::cos(0.2 * k));
    f.update(k * Ts, y, u);
    const VectorXd xf = xh + lf->M * ((y - c.y_e) - lf->C * xh);
    xh = lf->A * xf + lf->B * (u - c.u_e);
    worst = std::max(worst, (f.estimate() - c.x_e - xh).norm());
  }
  EXPECT_LT(worst, 1e-10);
}

TEST(ModalKalman, RefusesBadParametersByName) {
  const Case c = make_case(false);
  ModalKalmanParams mp{c.sys, MatrixXd::Constant(1, 1, 1.0), 0.0, MatrixXd::Identity(2, 2),
                       c.x_e, c.u_e, c.y_e, 0.01, 1e-8, {}};
  auto bad = mp;
  bad.modal_noise = -1;
  expect_invalid([&] { ModalKalmanFilter f(bad); }, "modal_noise");
  bad = mp;
  bad.modal_noise = std::nan("");
  expect_invalid([&] { ModalKalmanFilter f(bad); }, "modal_noise");
  bad = mp;
  bad.Qn = MatrixXd::Constant(1, 1, -1);
  expect_invalid([&] { ModalKalmanFilter f(bad); }, "Qn");
  bad = mp;
  bad.Ts = 0;
  expect_invalid([&] { ModalKalmanFilter f(bad); }, "Ts");
  bad = mp;
  bad.Rd = MatrixXd::Identity(3, 3);
  expect_invalid([&] { ModalKalmanFilter f(bad); }, "Rd");
  bad = mp;
  bad.x_e = VectorXd::Zero(4);
  expect_invalid([&] { ModalKalmanFilter f(bad); }, "x_e");
}

}  // namespace test_modal_kalman
}  // namespace flexlab
