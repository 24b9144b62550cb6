// CvodeIntegrator: accuracy on a stiff linear system against the matrix
// exponential, analytic vs difference-quotient Jacobian, piecewise vs one-shot
// integration, and the failure paths (NaN, blow-up, RHS exception, bad t_out).
#include "model/ode_cvode.h"

#include <gtest/gtest.h>

#include <cmath>
#include <regex>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>

namespace flexlab {
namespace test_ode_cvode {

// x' = A x with eigenvalues -1, -1e4 and an oscillator with w = 1e3, zeta = 1e-3
// (states q and q'/w), coupled by a fixed well-conditioned similarity transform.
Eigen::MatrixXd stiff_matrix() {
  const double w = 1e3, zeta = 1e-3;
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(4, 4);
  D(0, 0) = -1.0;
  D(1, 1) = -1e4;
  D(2, 3) = w;
  D(3, 2) = -w;
  D(3, 3) = -2.0 * zeta * w;
  Eigen::MatrixXd T(4, 4);
  T << 1.0, 0.2, -0.1, 0.0,  //
      0.1, 1.0, 0.0, 0.3,    //
      0.0, -0.2, 1.0, 0.1,   //
      0.3, 0.0, 0.2, 1.0;
  return T * D * T.inverse();
}

Eigen::VectorXd stiff_x0() { return Eigen::Vector4d(1.0, -0.5, 0.25, 2.0); }

OdeRhs linear_rhs(const Eigen::MatrixXd& A) {
  return [A](double, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> xd) {
    xd.noalias() = A * x;
  };
}

OdeJacobian linear_jac(const Eigen::MatrixXd& A) {
  return [A](double, const Eigen::Ref<const Eigen::VectorXd>&, Eigen::Ref<Eigen::MatrixXd> J) { J = A; };
}

// Error in tolerance units: |x - ref|_inf / (rtol |ref|_inf + atol).
double error_units(const Eigen::VectorXd& x, const Eigen::VectorXd& ref, const OdeOptions& o) {
  return (x - ref).lpNorm<Eigen::Infinity>() / (o.rtol * ref.lpNorm<Eigen::Infinity>() + o.atol);
}

// CVODE controls the local error; on the lightly damped oscillator the global
// (phase) error grows with every period. Measured at rtol = 1e-6: ~30 units
// after 1.6 periods, ~2000 after 159 periods (t = 1 s). Allowed: 30 units per
// period elapsed, plus 30.
double allowed_units(double t) { return 30.0 * (1.0 + t * 1e3 / (2.0 * M_PI)); }

TEST(CvodeStiffLinear, MatchesMatrixExponential) {
  const Eigen::MatrixXd A = stiff_matrix();
  OdeOptions opt;
  CvodeIntegrator ode(4, linear_rhs(A), opt);
  ode.reset(0.0, stiff_x0());
  for (double t : {0.01, 0.1, 0.5, 1.0}) {
    ode.advance_to(t);
    EXPECT_EQ(ode.time(), t);
    const Eigen::VectorXd exact = (A * t).exp() * stiff_x0();
    EXPECT_LT(error_units(ode.state(), exact, opt), allowed_units(t)) << "t = " << t;
  }
  const OdeStats s = ode.stats();
  EXPECT_GT(s.steps, 0);
  EXPECT_GT(s.rhs_evals, s.steps);
  EXPECT_GT(s.jac_evals, 0);
  EXPECT_GE(s.newton_iters, s.steps);
}

TEST(CvodeStiffLinear, TighterToleranceGivesSmallerError) {
  const Eigen::MatrixXd A = stiff_matrix();
  const Eigen::VectorXd exact = (A * 0.2).exp() * stiff_x0();
  double err[2];
  for (int k = 0; k < 2; ++k) {
    OdeOptions opt;
    opt.rtol = k == 0 ? 1e-5 : 1e-8;
    opt.atol = opt.rtol * 1e-3;
    CvodeIntegrator ode(4, linear_rhs(A), opt);
    ode.reset(0.0, stiff_x0());
    ode.advance_to(0.2);
    err[k] = (ode.state() - exact).lpNorm<Eigen::Infinity>();
  }
  EXPECT_LT(err[1], 0.05 * err[0]);
}

TEST(CvodeStiffLinear, AnalyticJacobianSameAnswerFewerRhsEvals) {
  const Eigen::MatrixXd A = stiff_matrix();
  OdeOptions opt;
  CvodeIntegrator dq(4, linear_rhs(A), opt);
  CvodeIntegrator an(4, linear_rhs(A), opt, linear_jac(A));
  dq.reset(0.0, stiff_x0());
  an.reset(0.0, stiff_x0());
  dq.advance_to(1.0);
  an.advance_to(1.0);
  const Eigen::VectorXd exact = A.exp() * stiff_x0();
  EXPECT_LT(error_units(an.state(), exact, opt), allowed_units(1.0));
  EXPECT_LT(error_units(an.state(), dq.state(), opt), allowed_units(1.0));
  EXPECT_GT(an.stats().jac_evals, 0);
  EXPECT_LT(an.stats().rhs_evals, dq.stats().rhs_evals);
}

TEST(CvodeStiffLinear, MillisecondPiecesMatchOneLongCall) {
  const Eigen::MatrixXd A = stiff_matrix();
  OdeOptions opt;
  CvodeIntegrator whole(4, linear_rhs(A), opt);
  CvodeIntegrator pieces(4, linear_rhs(A), opt);
  whole.reset(0.0, stiff_x0());
  pieces.reset(0.0, stiff_x0());
  whole.advance_to(1.0);
  for (int k = 1; k <= 1000; ++k) pieces.advance_to(k * 1e-3);
  EXPECT_DOUBLE_EQ(pieces.time(), 1.0);
  const Eigen::VectorXd exact = A.exp() * stiff_x0();
  EXPECT_LT(error_units(pieces.state(), exact, opt), allowed_units(1.0));
  EXPECT_LT(error_units(pieces.state(), whole.state(), opt), allowed_units(1.0));
}

TEST(CvodeStiffLinear, ResetEveryMillisecondStaysAccurate) {
  const Eigen::MatrixXd A = stiff_matrix();
  OdeOptions opt;
  CvodeIntegrator ode(4, linear_rhs(A), opt);
  ode.reset(0.0, stiff_x0());
  for (int k = 1; k <= 100; ++k) {
    ode.reset(ode.time(), ode.state());
    ode.advance_to(k * 1e-3);
  }
  const Eigen::VectorXd exact = (A * 0.1).exp() * stiff_x0();
  EXPECT_LT(error_units(ode.state(), exact, opt), allowed_units(0.1));
}

// x' = A x + b u with u held for 1 ms and changed every call (the 1 kHz loop),
// against the exact zero-order-hold solution; with and without reset().
TEST(CvodeStiffLinear, ZeroOrderHoldInputWithAndWithoutReset) {
  const Eigen::MatrixXd A = stiff_matrix();
  const Eigen::Vector4d b(1.0, 50.0, 0.0, 300.0);
  auto u_of = [](int k) { return std::sin(0.37 * k) + (k % 7 == 0 ? 1.0 : 0.0); };
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(5, 5);
  M.topLeftCorner(4, 4) = A;
  M.topRightCorner(4, 1) = b;
  const Eigen::MatrixXd E = (M * 1e-3).exp();
  Eigen::VectorXd exact = stiff_x0();
  for (int k = 0; k < 100; ++k) exact = E.topLeftCorner(4, 4) * exact + E.topRightCorner(4, 1) * u_of(k);
  for (bool with_reset : {false, true}) {
    double u = 0.0;
    OdeOptions opt;
    CvodeIntegrator ode(4, [&](double, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> xd) {
      xd.noalias() = A * x;
      xd += b * u;
    }, opt, linear_jac(A));
    ode.reset(0.0, stiff_x0());
    for (int k = 0; k < 100; ++k) {
      u = u_of(k);
      if (with_reset) ode.reset(ode.time(), ode.state());
      ode.advance_to((k + 1) * 1e-3);
    }
    EXPECT_LT(error_units(ode.state(), exact, opt), allowed_units(0.1)) << "with_reset = " << with_reset;
  }
}

TEST(CvodeStiffLinear, StatsAreCumulativeAcrossReset) {
  const Eigen::MatrixXd A = stiff_matrix();
  CvodeIntegrator ode(4, linear_rhs(A));
  ode.reset(0.0, stiff_x0());
  ode.advance_to(0.05);
  const OdeStats first = ode.stats();
  ode.reset(0.0, stiff_x0());
  const OdeStats after_reset = ode.stats();
  EXPECT_EQ(after_reset.steps, first.steps);
  EXPECT_EQ(after_reset.rhs_evals, first.rhs_evals);
  EXPECT_EQ(after_reset.jac_evals, first.jac_evals);
  ode.advance_to(0.05);
  const OdeStats second = ode.stats();
  EXPECT_EQ(second.steps, 2 * first.steps);  // deterministic: same run twice
  EXPECT_EQ(second.rhs_evals, 2 * first.rhs_evals);
  EXPECT_EQ(second.jac_evals, 2 * first.jac_evals);
  EXPECT_EQ(second.newton_iters, 2 * first.newton_iters);
}

TEST(CvodeStiffLinear, NeverEvaluatesPastTout) {
  const Eigen::MatrixXd A = stiff_matrix();
  double t_max = 0.0;
  OdeRhs rhs = [&](double t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> xd) {
    t_max = std::max(t_max, t);
    xd.noalias() = A * x;
  };
  CvodeIntegrator ode(4, rhs);
  ode.reset(0.0, stiff_x0());
  for (double t : {0.25, 0.2501, 0.7}) {
    ode.advance_to(t);
    EXPECT_LE(t_max, t);
    EXPECT_EQ(ode.time(), t);
  }
}

TEST(CvodeIntegrator, OptionsAndMoveKeepTheRun) {
  const Eigen::MatrixXd A = stiff_matrix();
  OdeOptions opt;
  opt.atol_vector = Eigen::Vector4d(1e-9, 1e-10, 1e-9, 1e-9);
  opt.max_step = 0.01;
  opt.max_order = 3;
  CvodeIntegrator ref(4, linear_rhs(A), opt);
  CvodeIntegrator a(4, linear_rhs(A), opt);
  ref.reset(0.0, stiff_x0());
  a.reset(0.0, stiff_x0());
  ref.advance_to(0.1);
  a.advance_to(0.1);
  CvodeIntegrator b = std::move(a);
  b.advance_to(0.3);
  ref.advance_to(0.3);
  EXPECT_EQ(b.time(), 0.3);
  EXPECT_EQ(b.state(), ref.state());  // bit for bit: moving changes nothing
  EXPECT_EQ(b.stats().steps, ref.stats().steps);
  EXPECT_GE(b.stats().steps, 30);  // max_step = 0.01 over 0.3 s
  CvodeIntegrator c(1, linear_rhs(Eigen::MatrixXd::Identity(1, 1)));
  c = std::move(b);
  EXPECT_EQ(c.size(), 4);
  EXPECT_EQ(c.state(), ref.state());
}

TEST(CvodeIntegrator, RejectsBadArguments) {
  auto rhs = linear_rhs(Eigen::MatrixXd::Identity(2, 2));
  OdeOptions bad_atol;
  bad_atol.atol_vector = Eigen::Vector3d::Ones();
  OdeOptions bad_order;
  bad_order.max_order = 6;
  EXPECT_THROW(CvodeIntegrator(0, rhs), std::invalid_argument);
  EXPECT_THROW(CvodeIntegrator(2, OdeRhs{}), std::invalid_argument);
  EXPECT_THROW(CvodeIntegrator(2, rhs, bad_atol), std::invalid_argument);
  EXPECT_THROW(CvodeIntegrator(2, rhs, bad_order), std::invalid_argument);
  CvodeIntegrator ode(2, rhs);
  EXPECT_THROW(ode.reset(0.0, Eigen::Vector3d::Ones()), std::invalid_argument);
  EXPECT_THROW(ode.reset(0.0, Eigen::Vector2d(1.0, NAN)), std::invalid_argument);
}

TEST(CvodeIntegrator, ToutBeforeTimeThrowsInvalidArgument) {
  CvodeIntegrator ode(1, [](double, const Eigen::Ref<const Eigen::VectorXd>& x,
                            Eigen::Ref<Eigen::VectorXd> xd) { xd = -x; });
  ode.reset(1.0, Eigen::VectorXd::Ones(1));
  ode.advance_to(1.5);
  EXPECT_THROW(ode.advance_to(1.4), std::invalid_argument);
  EXPECT_THROW(ode.advance_to(NAN), std::invalid_argument);
  ode.advance_to(1.5);  // t_out == time() is a no-op
  EXPECT_EQ(ode.time(), 1.5);
  EXPECT_NEAR(ode.state()[0], std::exp(-0.5), 1e-5);
}

double time_in_message(const std::string& msg) {
  std::smatch m;
  if (!std::regex_search(msg, m, std::regex(R"(t = ([-+0-9.eE]+))"))) return NAN;
  return std::stod(m[1]);
}

TEST(CvodeFailure, NaNFromRhsIsReportedWithTime) {
  CvodeIntegrator ode(1, [](double t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> xd) {
    xd[0] = t > 0.5 ? NAN : -x[0];
  });
  ode.reset(0.0, Eigen::VectorXd::Ones(1));
  try {
    ode.advance_to(1.0);
    FAIL() << "no exception";
  } catch (const DivergenceError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("NaN"), std::string::npos) << msg;
    const double t = time_in_message(msg);
    EXPECT_GT(t, 0.5) << msg;
    EXPECT_LE(t, 1.0) << msg;
  }
  EXPECT_LE(ode.time(), 0.5);  // the last accepted step
  EXPECT_TRUE(ode.state().allFinite());
}

TEST(CvodeFailure, BlowUpExceedsDivergenceBound) {
  CvodeIntegrator ode(1, [](double, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> xd) {
    xd = 10.0 * x;
  });
  ode.reset(0.0, Eigen::VectorXd::Ones(1));
  try {
    ode.advance_to(10.0);
    FAIL() << "no exception";
  } catch (const DivergenceError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("divergence_bound"), std::string::npos) << msg;
    const double t = time_in_message(msg);  // |x| = 1e8 at t = ln(1e8) / 10 = 1.842
    EXPECT_GT(t, 1.84) << msg;
    EXPECT_LT(t, 1.95) << msg;
  }
}

struct ModelError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

TEST(CvodeFailure, RhsExceptionIsRethrownNested) {
  bool armed = true;
  CvodeIntegrator ode(1, [&](double t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> xd) {
    if (armed && t > 0.3) throw ModelError("joint limit violated");
    xd = -x;
  });
  ode.reset(0.0, Eigen::VectorXd::Ones(1));
  bool nested_found = false;
  try {
    ode.advance_to(1.0);
    FAIL() << "no exception";
  } catch (const DivergenceError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("joint limit violated"), std::string::npos) << msg;
    EXPECT_GT(time_in_message(msg), 0.3) << msg;
    try {
      std::rethrow_if_nested(e);
    } catch (const ModelError& inner) {
      nested_found = std::string(inner.what()) == "joint limit violated";
    }
  }
  EXPECT_TRUE(nested_found);
  // The integrator is usable again after a reset.
  armed = false;
  ode.reset(0.0, Eigen::VectorXd::Ones(1));
  ode.advance_to(1.0);
  EXPECT_NEAR(ode.state()[0], std::exp(-1.0), 1e-5);
}

TEST(CvodeFailure, JacobianExceptionIsRethrownNested) {
  CvodeIntegrator ode(
      1, [](double, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> xd) { xd = -x; }, {},
      [](double, const Eigen::Ref<const Eigen::VectorXd>&, Eigen::Ref<Eigen::MatrixXd>) {
        throw ModelError("no Jacobian today");
      });
  ode.reset(0.0, Eigen::VectorXd::Ones(1));
  EXPECT_THROW(
      {
        try {
          ode.advance_to(1.0);
        } catch (const DivergenceError& e) {
          EXPECT_NE(std::string(e.what()).find("no Jacobian today"), std::string::npos) << e.what();
          throw;
        }
      },
      DivergenceError);
}

TEST(CvodeFailure, MaxStepsPerCall) {
  OdeOptions opt;
  opt.max_steps = 5;
  opt.max_step = 1e-3;
  CvodeIntegrator ode(1, [](double, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> xd) {
    xd = -x;
  }, opt);
  ode.reset(0.0, Eigen::VectorXd::Ones(1));
  ode.advance_to(0.003);  // a few steps: fine
  try {
    ode.advance_to(1.0);
    FAIL() << "no exception";
  } catch (const DivergenceError& e) {
    EXPECT_NE(std::string(e.what()).find("max_steps"), std::string::npos) << e.what();
  }
}

}  // namespace test_ode_cvode
}  // namespace flexlab
