// The loop analysis of a live session (GET /api/sessions/{id}/loop, server/loop_report.h)
// against an independent assembly: the design mechanism linearised here, its ZOH model,
// the closed loop's eigenvalues and the loop gain K(zI − A)⁻¹B evaluated directly.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <complex>
#include <numbers>
#include <thread>

#include "control/discretize.h"
#include "control/eigenvalues.h"
#include "hardware/experiment/controller_design.h"
#include "model/json_fields.h"
#include "model/linearize.h"
#include "server/live_session.h"
#include "server/live_session_helpers.h"

namespace flexlab {
namespace test_loop_route {

using nlohmann::json;
using namespace std::chrono_literals;
using cd = std::complex<double>;
using session_test::options;
using session_test::run;

SessionSource live(const std::string& name) {
  return {json_load_file(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/" + name + ".json"), name, ""};
}

TEST(LoopRoute, TheLqrLoopIsTheIndependentClosedLoopAndItsMargins) {
  LiveSession s("loop1", live("live_lshape"), options(1.0));
  std::this_thread::sleep_for(50ms);
  const json a = s.loop_analysis();
  const PreparedRun& r = s.current()->run;
  const double Ts = r.design.Ts;
  // Independent: the model at the reported angle, ZOH, the gain from the same spec.
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(1, a["q_deg"][0].get<double>() * std::numbers::pi / 180);
  EXPECT_NEAR(q[0], std::numbers::pi / 2, 1e-6);  // holding 90°
  const LinearModel lm = linearize(*r.mechanism, q);
  StateSpace P{lm.F, lm.G.col(0), Eigen::MatrixXd::Identity(lm.F.rows(), lm.F.rows()),
               Eigen::MatrixXd::Zero(lm.F.rows(), 1), 0.0};
  const StateSpace Pd = c2d_zoh(P, Ts);
  const auto law = design_controller(s.status()["controller"], r.design)->linear_law(Ts, static_cast<int>(lm.F.rows()));
  ASSERT_TRUE(law);
  const Eigen::MatrixXd K = -law->D;  // u = −K x
  const Eigen::VectorXcd z = eigenvalues(Pd.A - Pd.B * K);
  ASSERT_EQ(a["poles"].size(), static_cast<std::size_t>(z.size()));
  // Every independent eigenvalue is among the reported poles.
  double worst = 0;
  for (Eigen::Index i = 0; i < z.size(); ++i) {
    double best = 1e9;
    for (const json& p : a["poles"]) best = std::min(best, std::abs(cd(p["re"], p["im"]) - z[i]));
    worst = std::max(worst, best);
  }
  EXPECT_LT(worst, 1e-8);
  EXPECT_EQ(a["unstable"], 0);
  for (const json& p : a["poles"]) EXPECT_LT(p["abs"].get<double>(), 1.0);
  // The margins, checked on L(z) = K (zI − A)⁻¹ B at the reported crossovers.
  const auto L = [&](double w) {
    const cd zz = std::exp(cd(0, w * Ts));
    const Eigen::MatrixXcd M = zz * Eigen::MatrixXcd::Identity(Pd.A.rows(), Pd.A.rows()) - Pd.A.cast<cd>();
    return (K.cast<cd>() * M.partialPivLu().solve(Pd.B.cast<cd>()))(0, 0);
  };
  ASSERT_TRUE(a["gain_crossover_rad_s"].is_number());
  const double wc = a["gain_crossover_rad_s"];
  EXPECT_NEAR(std::abs(L(wc)), 1.0, 0.02);
  const double pm = 180 + std::arg(L(wc)) * 180 / std::numbers::pi;
  EXPECT_NEAR(a["phase_margin_deg"].get<double>(), pm, 1.0);
  std::printf("LQR at 90 deg: %zu poles, max |z| %.6f; PM %.1f deg at %.1f rad/s; GM %s dB at %s rad/s\n",
              a["poles"].size(), [&] { double m = 0; for (const json& p : a["poles"]) m = std::max(m, p["abs"].get<double>()); return m; }(),
              a["phase_margin_deg"].get<double>(), wc, a["gain_margin_db"].dump().c_str(),
              a["phase_crossover_rad_s"].dump().c_str());
  if (a["phase_crossover_rad_s"].is_number()) {
    const cd l = L(a["phase_crossover_rad_s"].get<double>());
    EXPECT_NEAR(std::abs(std::remainder(std::arg(l) * 180 / std::numbers::pi + 180, 360.0)), 0.0, 1.0);
    EXPECT_NEAR(a["gain_margin_db"].get<double>(), -20 * std::log10(std::abs(l)), 0.2);
  }
}

TEST(LoopRoute, APidLoopIsAnalysedAndAnMpcIsRefusedByName) {
  LiveSession s("loop2", live("live_lshape"), options(1.0));
  run(s, R"({"cmd": "set_controller", "spec": {"type": "pid", "measurement": "q", "kp": 39, "ki": 25, "kd": 3.5,
             "n": 10, "tf": 0.05, "bias": "equilibrium", "torque_limit": 20}})");
  const json a = s.loop_analysis();
  EXPECT_EQ(a["poles"].size(), 50u + 3u);  // the plant's and the PID's three states
  std::printf("PID (kp 39, ki 25, kd 3.5): %d unstable poles; PM %s deg, GM %s dB\n", a["unstable"].get<int>(),
              a["phase_margin_deg"].dump().c_str(), a["gain_margin_db"].dump().c_str());
  run(s, R"({"cmd": "set_controller", "spec": {"type": "mpc", "Hp": 200, "Hc": 20, "outputs": ["q", "u12"],
             "Q": [1e3, 1e7], "R1": 10, "R2": 0, "torque_bounds": {"min": -8, "max": 8, "about": "equilibrium"},
             "estimator": "none"}})");
  try {
    s.loop_analysis();
    FAIL() << "an MPC loop was analysed";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("controller.type:", 0), 0u) << e.what();
  }
}

TEST(LoopRoute, TheLqgPresetsLoopHasThePlantsAndTheFiltersPoles) {
  LiveSession s("loop3", live("live_lshape_lqg"), options(1.0));
  std::this_thread::sleep_for(50ms);
  const json a = s.loop_analysis();
  // 50 plant states and the Kalman filter's 50: the separation principle says the
  // closed loop's poles are the LQR's and the filter's, all inside the unit circle.
  EXPECT_EQ(a["poles"].size(), 100u);
  EXPECT_EQ(a["unstable"], 0);
  EXPECT_TRUE(a["phase_margin_deg"].is_number());
  std::printf("LQG at %.2f deg: PM %s deg at %s rad/s, GM %s dB\n", a["q_deg"][0].get<double>(),
              a["phase_margin_deg"].dump().c_str(), a["gain_crossover_rad_s"].dump().c_str(),
              a["gain_margin_db"].dump().c_str());
}

}  // namespace test_loop_route
}  // namespace flexlab
