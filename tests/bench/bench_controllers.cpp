// Benchmarks of the L-shape controllers (issue "L-shape controllers"):
//   build/tests/flexlab_bench --benchmark_filter='Mpc|Lqr|ClosedLoop'
// BM_MpcStep1kHz: one MPC period (estimator update + gradient + warm-started QP) for
//   the 1 kHz design (50 states + 2 disturbances, Hp 200, Hc 50, −8 ≤ τ − τ_e ≤ 8 N·m)
//   along a 30° step on the linear model, so the torque bounds are active for a good
//   part of it; counters median_us / p99_us / max_us over every period and
//   active_fraction (periods with a bound active).
// BM_LqrRedesign50: a discrete LQR design of the 50-state model (c2d + DARE + checks),
//   what a live weight change costs off the control path.
// BM_ClosedLoopMpcNonlinear1kHz: the nonlinear ERLS plant under that MPC for 2 s;
//   counter real_time_factor (simulated / wall time).
#include <benchmark/benchmark.h>

#include "latency.h"

#include <algorithm>
#include <chrono>
#include <numbers>
#include <vector>

#include "control/discretize.h"
#include "hardware/experiment/controller_design.h"
#include "hardware/loop.h"
#include "hardware/sim_rig.h"
#include "model/erls_plant.h"
#include "model/linearize.h"

using namespace flexlab;
using nlohmann::json;

namespace {

struct Lshape {
  Mechanism m = load_mechanism(std::string(FLEXLAB_CONFIG_DIR) + "/mechanisms/lshape.json");
  LinearModel lm;
  DesignContext ctx;
  explicit Lshape(double q_deg, double Ts, std::vector<std::string> sensors) {
    lm = linearize(m, Eigen::VectorXd::Constant(1, q_deg * std::numbers::pi / 180));
    ctx.mechanism = &m;
    ctx.model = &lm;
    ctx.Ts = Ts;
    for (const auto& s : sensors) ctx.measured_states.push_back(m.state_index(s));
    if (sensors.empty()) {
      for (int i = 0; i < static_cast<int>(lm.F.rows()); ++i) ctx.measured_states.push_back(i);
    }
  }
};

json mpc_1khz() {
  return {{"type", "mpc"}, {"Hp", 200}, {"Hc", 50}, {"outputs", {"q", "u12"}}, {"Q", {1e3, 1e7}},
          {"R1", 10.0}, {"torque_bounds", {{"min", -8}, {"max", 8}, {"about", "equilibrium"}}},
          {"estimator", {{"process_noise", 1e2}, {"disturbance_noise", 1e3},
                         {"output_disturbance_noise", 1e-5}, {"measurement_noise", {1e-10, 1e-12}}}}};
}

void BM_MpcStep1kHz(benchmark::State& state) {
  Lshape L(0.0, 1e-3, {"q", "u12"});
  auto mpc = design_controller(mpc_1khz(), L.ctx);
  StateSpace ct{L.lm.F, L.lm.G.leftCols(1), Eigen::MatrixXd::Identity(50, 50), Eigen::MatrixXd::Zero(50, 1), 0};
  const StateSpace dt = c2d_zoh(ct, 1e-3);
  const int iq = L.m.state_index("q"), iu = L.m.state_index("u12");
  const double te = L.lm.equilibrium.torque[0];
  std::vector<double> us;
  long active = 0;
  for (auto _ : state) {
    state.PauseTiming();
    mpc->reset(0);
    Eigen::VectorXd x = L.lm.equilibrium.x, y(2), r(1);
    state.ResumeTiming();
    for (int k = 0; k < 1000; ++k) {
      y << x[iq], x[iu];
      r[0] = k < 20 ? 0.0 : std::numbers::pi / 6;
      const auto t0 = std::chrono::steady_clock::now();
      const Eigen::VectorXd& u = mpc->update(k * 1e-3, y, r);
      us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
      if (std::abs(u[0] - te) > 8 - 1e-9) ++active;
      x = L.lm.equilibrium.x + dt.A * (x - L.lm.equilibrium.x) + dt.B * (u[0] - te);
    }
  }
  bench::report_latency(state, us);
  state.counters["active_fraction"] = static_cast<double>(active) / static_cast<double>(us.size());
}
BENCHMARK(BM_MpcStep1kHz)->Unit(benchmark::kMillisecond)->Iterations(5);

void BM_LqrRedesign50(benchmark::State& state) {
  Lshape L(90.0, 1e-3, {});
  const json spec = {{"type", "lqr"}, {"discrete", true},
                     {"weights", {{"u", 1e7}, {"du", 1.0}, {"q", 2e5}, {"dq", 10.0}}}, {"R", 1.0}};
  for (auto _ : state) benchmark::DoNotOptimize(design_controller(spec, L.ctx));
}
BENCHMARK(BM_LqrRedesign50)->Unit(benchmark::kMillisecond);

void BM_MpcRedesign1kHz(benchmark::State& state) {
  Lshape L(0.0, 1e-3, {"q", "u12"});
  for (auto _ : state) benchmark::DoNotOptimize(design_controller(mpc_1khz(), L.ctx));
}
BENCHMARK(BM_MpcRedesign1kHz)->Unit(benchmark::kMillisecond);

void BM_ClosedLoopMpcNonlinear1kHz(benchmark::State& state) {
  Lshape L(0.0, 1e-3, {"q", "u12"});
  double sim = 0, wall = 0;
  for (auto _ : state) {
    SimRigConfig rc;
    for (int k : L.ctx.measured_states) rc.sensors.push_back({k, {}, {}});
    rc.torque_limit = Eigen::VectorXd::Constant(1, 20.0);
    auto rig = std::make_shared<SimRig>(std::make_shared<ErlsPlant>(L.m), rc);
    rig->reset(0, L.lm.equilibrium.x);
    LoopSetup s;
    s.rig = rig;
    s.controller = design_controller(mpc_1khz(), L.ctx);
    s.scenario.Ts = 1e-3;
    s.scenario.duration = 2.0;
    s.scenario.reference_initial = Eigen::VectorXd::Zero(1);
    s.scenario.reference.push_back({0.05, Eigen::VectorXd::Constant(1, std::numbers::pi / 6), 0.0});
    Loop loop(s);
    const auto t0 = std::chrono::steady_clock::now();
    const LoopResult r = loop.run_batch();
    wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    sim += r.t_end;
    if (!r.ok) state.SkipWithError(r.error.c_str());
  }
  state.counters["real_time_factor"] = sim / wall;
}
BENCHMARK(BM_ClosedLoopMpcNonlinear1kHz)->Unit(benchmark::kSecond)->Iterations(2);

}  // namespace
