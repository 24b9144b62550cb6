// HybridForceController (control/hybrid_force.h) on a rigid arm integrated here
// (RK4, τ held per period) with a PD inner loop written here: the reference shift is
// Θ∫f dt of the applied tangential force (the low-pass keeps the area), so the arm
// yields by Θ·F·T and stays; a force inside the dead-band moves nothing; the rate
// limit bounds Δ̇; the inner controller sees the shifted reference; bad parameters
// are named.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <stdexcept>

#include "control/hybrid_force.h"

using namespace flexlab;

namespace test_hybrid_force {

constexpr double kJ = 0.39268, kL1 = 0.5, kMgr = 8.664, kTs = 1e-3;

// τ = kp (r − q) − kd q̇ + mgr cos q (the weight compensated) from y = [q, q̇].
class Pd : public Controller {
 public:
  std::string name() const override { return "pd"; }
  int num_actuators() const override { return 1; }
  void reset(double) override {}
  const Eigen::VectorXd& update(double, const Eigen::VectorXd& y, const Eigen::VectorXd& r) override {
    last_reference = r[0];
    u_[0] = 60 * (r[0] - y[0]) - 6 * y[1] + kMgr * std::cos(y[0]);
    return u_;
  }
  double last_reference = 0;
  Eigen::VectorXd u_ = Eigen::VectorXd::Zero(1);
};

struct Result {
  double q_end, delta_end, max_rate;
};

// The arm at q0 under a tangential force `force(t)`; gravity −mgr·cos q, compensated
// in the estimator (a = τ_g(0) = −mgr, b = 0).
template <class Force>
Result simulate(HybridForceParams p, Force force, double duration, double q0 = std::numbers::pi / 2,
                Pd** inner_out = nullptr) {
  auto inner = std::make_shared<Pd>();
  if (inner_out) *inner_out = inner.get();
  p.estimator = {.J = kJ, .L1 = kL1, .Ts = kTs};
  p.gravity_cos = -kMgr;
  p.gravity_sin = 0;
  p.q_index = 0;
  HybridForceController c(inner, p);
  c.reset(0);
  double q = q0, dq = 0, max_rate = 0, last_delta = 0;
  const Eigen::VectorXd ref = Eigen::VectorXd::Constant(1, q0);
  Eigen::VectorXd y(2);
  const auto acc = [](double q, double tau, double f) { return (tau - kMgr * std::cos(q) + kL1 * f) / kJ; };
  for (int k = 0; k * kTs < duration; ++k) {
    const double t = k * kTs;
    y << q, dq;
    const double tau_total = c.update(t, y, ref)[0];
    max_rate = std::max(max_rate, std::abs(c.delta() - last_delta) / kTs);
    last_delta = c.delta();
    const double f = force(t), h = kTs / 10;
    for (int i = 0; i < 10; ++i) {
      const double k1q = dq, k1v = acc(q, tau_total, f);
      const double k2q = dq + h / 2 * k1v, k2v = acc(q + h / 2 * k1q, tau_total, f);
      const double k3q = dq + h / 2 * k2v, k3v = acc(q + h / 2 * k2q, tau_total, f);
      const double k4q = dq + h * k3v, k4v = acc(q + h * k3q, tau_total, f);
      q += h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q);
      dq += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    }
  }
  return {q, c.delta(), max_rate};
}

TEST(HybridForce, APushShiftsTheReferenceByThetaTimesTheImpulse) {
  HybridForceParams p;  // Θ = 5 deg/(N·s)
  const auto push = [](double t) { return t >= 0.5 && t < 1.5 ? -2.0 : 0.0; };
  Pd* inner = nullptr;
  const Result r = simulate(p, push, 4.0, std::numbers::pi / 2, &inner);
  const double deg = 180 / std::numbers::pi;
  EXPECT_NEAR(r.delta_end * deg, -10.0, 0.1);       // 5 deg/(N·s) × (−2 N) × 1 s
  EXPECT_NEAR(inner->last_reference * deg, 80.0, 0.1);  // the inner loop tracks 90° + Δ
  EXPECT_NEAR(r.q_end * deg, 80.0, 0.05);           // and the arm is there
}

TEST(HybridForce, ADeadBandIgnoresSmallForcesAndTheRateIsLimited) {
  HybridForceParams p;
  p.band = 1.0;
  const Result small = simulate(p, [](double t) { return t >= 0.5 && t < 1.5 ? 0.5 : 0.0; }, 2.0);
  EXPECT_NEAR(small.delta_end, 0.0, 1e-6);
  HybridForceParams fast;
  fast.theta = 1.0;        // rad/(N·s): −2 N would ask 2 rad/s
  fast.rate_limit = 0.2;   // rad/s
  const Result limited = simulate(fast, [](double t) { return t >= 0.5 && t < 1.0 ? -2.0 : 0.0; }, 1.5);
  EXPECT_LE(limited.max_rate, 0.2 + 1e-9);
  EXPECT_LT(limited.delta_end, -0.05);  // it still yields, slower
}

TEST(HybridForce, BadParametersAreNamed) {
  const auto error_of = [](HybridForceParams p, std::shared_ptr<Controller> inner = std::make_shared<Pd>()) {
    try {
      HybridForceController c(inner, p);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  HybridForceParams p;
  p.estimator = {.J = kJ, .L1 = kL1, .Ts = kTs};
  EXPECT_EQ(error_of(p), "");
  EXPECT_EQ(error_of(p, nullptr).rfind("inner:", 0), 0u);
  HybridForceParams bad = p;
  bad.theta = -1;
  EXPECT_EQ(error_of(bad).rfind("theta:", 0), 0u);
  bad = p;
  bad.band = NAN;
  EXPECT_EQ(error_of(bad).rfind("band:", 0), 0u);
  bad = p;
  bad.rate_limit = 0;
  EXPECT_EQ(error_of(bad).rfind("rate_limit:", 0), 0u);
  bad = p;
  bad.estimator.J = 0;
  EXPECT_EQ(error_of(bad).rfind("estimator.J:", 0), 0u);
  bad = p;
  bad.estimator.source = AccelerationSource::accelerometer;
  EXPECT_EQ(error_of(bad).rfind("acc_index:", 0), 0u);
}

}  // namespace test_hybrid_force
