// State feedback through an input delay (a real rig's command acts one period after
// its measurement): with the prediction of state_feedback.h the delayed loop of a
// linear plant follows the undelayed loop exactly, d periods later; without it a
// stiff LQR loop goes unstable. The oracle is the plant simulated here by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <deque>

#include "control/riccati.h"
#include "control/state_feedback.h"

namespace flexlab {
namespace test_state_feedback_delay {

// A lightly damped oscillator (ω = 60 rad/s, ζ = 0.005) sampled at 1 ms (ZOH), with an
// operating point away from zero so that the offsets are exercised.
struct Plant {
  Eigen::Matrix2d A;
  Eigen::Vector2d B;
  Eigen::Vector2d x_e{0.3, 0.0};
  double u_e = 2.0;
  Plant() {
    const double w = 60, z = 0.005, Ts = 1e-3;
    Eigen::Matrix3d M = Eigen::Matrix3d::Zero();  // [[Ac, Bc], [0, 0]] · Ts
    M.topLeftCorner<2, 2>() << 0, 1, -w * w, -2 * z * w;
    M(1, 2) = 1.0;
    Eigen::Matrix3d E = Eigen::Matrix3d::Identity(), term = Eigen::Matrix3d::Identity();
    for (int k = 1; k < 30; ++k) {  // exp(M Ts) by its series (‖M Ts‖ ≈ 3.6)
      term = term * (M * Ts) / k;
      E += term;
    }
    A = E.topLeftCorner<2, 2>();
    B = E.block<2, 1>(0, 2);
  }
  Eigen::Vector2d step(const Eigen::Vector2d& x, double u) const { return x_e + A * (x - x_e) + B * (u - u_e); }
};

// A stiff LQR (closed-loop bandwidth near 1/(4 Ts)): what a period of delay upsets.
StateFeedbackController controller(const Plant& p, int delay) {
  const LqrGain g = dlqr(p.A, p.B, Eigen::Vector2d(1e14, 1e6).asDiagonal().toDenseMatrix(), Eigen::MatrixXd::Identity(1, 1));
  StateFeedbackParams sp;
  sp.K = g.K;
  sp.x_e = p.x_e;
  sp.u_e = Eigen::VectorXd::Constant(1, p.u_e);
  sp.r_e = Eigen::VectorXd::Zero(0);
  sp.Nx = Eigen::MatrixXd::Zero(2, 0);
  sp.Nu = Eigen::MatrixXd::Zero(1, 0);
  sp.input_delay = delay;
  if (delay > 0) {
    sp.A_d = p.A;
    sp.B_d = p.B;
  }
  return StateFeedbackController(sp);
}

// x_k of the loop in which the command computed at k acts from k + plant_delay.
std::vector<Eigen::Vector2d> run(const Plant& p, StateFeedbackController& c, int plant_delay, Eigen::Vector2d x,
                                 int n) {
  std::deque<double> line(plant_delay, p.u_e);
  std::vector<Eigen::Vector2d> xs;
  c.reset(0.0);
  for (int k = 0; k < n; ++k) {
    xs.push_back(x);
    line.push_back(c.update(k * 1e-3, x, Eigen::VectorXd(0))[0]);
    const double acting = line.front();
    line.pop_front();
    x = p.step(x, acting);
  }
  return xs;
}

TEST(StateFeedbackDelay, PredictionMakesTheDelayedLoopTheUndelayedOneLater) {
  const Plant p;
  const Eigen::Vector2d x0(0.35, -0.2);
  for (int d : {1, 2, 3}) {
    auto delayed = controller(p, d);
    const auto xd = run(p, delayed, d, x0, 600);
    // The first d periods run on u_e (nothing of ours acts yet); from x_d on, the
    // loop is the undelayed one started there.
    auto undelayed = controller(p, 0);
    const auto xu = run(p, undelayed, 0, xd[d], 600 - d);
    double err = 0;
    for (int k = 0; k + d < 600; ++k) err = std::max(err, (xd[k + d] - xu[k]).cwiseAbs().maxCoeff());
    EXPECT_LT(err, 1e-12) << "d = " << d;
    EXPECT_LT((xu.back() - p.x_e).norm(), 1e-3 * (x0 - p.x_e).norm()) << "the undelayed loop settles";
  }
}

TEST(StateFeedbackDelay, WithoutPredictionTheSameDelayDestabilisesThisLoop) {
  const Plant p;
  auto naive = controller(p, 0);
  const auto x = run(p, naive, 2, Eigen::Vector2d(0.31, 0.0), 3000);
  EXPECT_GT((x.back() - p.x_e).norm(), 1.0) << "a 2-period delay should destabilise this stiff gain";
}

TEST(StateFeedbackDelay, BadDelayAndMissingModelAreRefused) {
  const Plant p;
  StateFeedbackParams sp = controller(p, 1).params();
  sp.input_delay = -1;
  EXPECT_THROW(StateFeedbackController{sp}, std::invalid_argument);
  sp.input_delay = 1;
  sp.A_d = Eigen::MatrixXd();
  EXPECT_THROW(StateFeedbackController{sp}, std::invalid_argument);
}

}  // namespace test_state_feedback_delay
}  // namespace flexlab
