// Benchmarks of the cable robot (issue "Feriba-3 cable robot"):
//   build/tests/flexlab_bench --benchmark_filter=Cable
// BM_CableTensions: one tension calculation (closed form) at a pose off the centre.
// BM_CableForwardKinematics: forward kinematics from four encoder angles, warm-started
//   at the last pose (what the controller does each period).
// BM_CableLoop/<run>: the whole control period of fig7_3_circle's run (controller:
//   FK + Kalman + LQR + tensions; plant: RK4 at 0.1 ms) over the 13 s run; counters
//   us_per_period and real_time_factor (simulated / wall time).
#include <benchmark/benchmark.h>

#include <chrono>

#include "control/cable_tension.h"
#include "hardware/experiment/experiment.h"
#include "model/cable_robot.h"
#include "model/json_fields.h"

using namespace flexlab;

namespace {

const std::string kConfig = FLEXLAB_CONFIG_DIR;

void BM_CableTensions(benchmark::State& state) {
  const CableRobot robot = load_cable_robot(kConfig + "/robots/feriba3.json");
  const Eigen::MatrixXd S = structure_matrix(robot, Eigen::Vector3d(0.07, -0.04, 0.15));
  Eigen::VectorXd F(3);
  F << 0.3, -0.2, 0.004;
  CableTensions out;
  const TensionLimits limits{robot.tension_min, robot.tension_max};
  for (auto _ : state) {
    cable_tensions(S, F, limits, TensionMethod::closed_form, out);
    benchmark::DoNotOptimize(out.T.data());
  }
}
BENCHMARK(BM_CableTensions);

void BM_CableForwardKinematics(benchmark::State& state) {
  const CableRobot robot = load_cable_robot(kConfig + "/robots/feriba3.json");
  const Eigen::Vector3d p(0.07, -0.04, 0.15);
  const Eigen::VectorXd phi = motor_angles(robot, p);
  const Eigen::Vector3d guess = p + Eigen::Vector3d(1e-4, -1e-4, 1e-3);  // one period's motion
  for (auto _ : state) benchmark::DoNotOptimize(forward_kinematics(robot, phi, guess).pose.data());
}
BENCHMARK(BM_CableForwardKinematics);

void BM_CableLoop(benchmark::State& state, const char* run) {
  const nlohmann::json config = json_load_file(kConfig + "/experiments/fig7_3_circle.json");
  RunOptions o;
  o.only_run = run;
  double wall = 0, simulated = 0;
  long periods = 0;
  for (auto _ : state) {
    auto prepared = prepare_experiment(config, kConfig, o);
    const auto t0 = std::chrono::steady_clock::now();
    const ExperimentResult r = run_prepared(*prepared);
    wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    simulated += r.runs.at(0).result.t_end;
    periods += r.runs.at(0).result.samples;
  }
  state.counters["us_per_period"] = 1e6 * wall / static_cast<double>(periods);
  state.counters["real_time_factor"] = simulated / wall;
}
BENCHMARK_CAPTURE(BM_CableLoop, lqr_rigid, "lqr_rigid")->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK_CAPTURE(BM_CableLoop, lqr_elastic, "lqr_elastic")->Unit(benchmark::kMillisecond)->Iterations(2);

}  // namespace
