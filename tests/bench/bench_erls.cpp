// Benchmarks of the ERLS L-shape model: right-hand-side evaluation, and the
// real-time factor of the nonlinear plant with the torque updated every 1 ms
// (zero-order hold) over 10 s of simulated time.
//   build/tests/flexlab_bench --benchmark_filter=Erls
#include <benchmark/benchmark.h>

#include <cmath>

#include "model/equilibrium.h"
#include "model/erls_dynamics.h"
#include "model/erls_plant.h"
#include "model/mechanism.h"

using namespace flexlab;

namespace {

Mechanism lshape() { return load_mechanism(std::string(FLEXLAB_CONFIG_DIR) + "/mechanisms/lshape.json"); }

void BM_ErlsRhsEvaluation(benchmark::State& state) {
  const Mechanism m = lshape();
  ErlsWorkspace ws(m);
  Eigen::VectorXd x = static_equilibrium(m, Eigen::VectorXd::Constant(1, 0.7)).x;
  x[24] = 1.5;  // spinning, so every gyroscopic term is live
  x.head(24).setConstant(1e-3);
  ErlsInput in{Eigen::VectorXd::Constant(1, 2.0), {{5, {0, 1, 0}, {0, 0, 0}}}};
  Eigen::VectorXd xd(50);
  for (auto _ : state) {
    erls_state_derivative(m, x, in, ws, xd);
    benchmark::DoNotOptimize(xd.data());
  }
}
BENCHMARK(BM_ErlsRhsEvaluation);

// 10 s at 1 kHz: a torque that changes every period (a smooth swing about the
// horizontal plus the gravity torque), like a controller would command.
void BM_ErlsRealTimeFactor(benchmark::State& state) {
  const Mechanism m = lshape();
  const double T = 10.0, Ts = 1e-3;
  const int steps = static_cast<int>(T / Ts);
  double sim_time = 0, steps_taken = 0, rhs = 0;
  for (auto _ : state) {
    ErlsPlant plant(m);
    const Equilibrium eq = static_equilibrium(m, Eigen::VectorXd::Zero(1));
    plant.reset(0.0, eq.x);
    for (int k = 0; k < steps; ++k) {
      const double t = k * Ts;
      const double tau = eq.torque[0] * std::cos(plant.state()[49]) + 1.0 * std::sin(2.0 * t);
      plant.set_input(Eigen::VectorXd::Constant(1, tau), {});
      plant.advance_to((k + 1) * Ts);
    }
    sim_time += T;
    steps_taken += plant.solver_stats().steps;
    rhs += plant.solver_stats().rhs_evals;
  }
  state.counters["real_time_factor"] =
      benchmark::Counter(sim_time, benchmark::Counter::kIsRate);
  state.counters["cvode_steps_per_run"] = steps_taken / state.iterations();
  state.counters["rhs_evals_per_run"] = rhs / state.iterations();
}
BENCHMARK(BM_ErlsRealTimeFactor)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
