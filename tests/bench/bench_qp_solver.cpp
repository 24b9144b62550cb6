// Benchmarks of the dense QP solver (control/qp_solver.h) on the model predictive
// control problem it is written for: 50 input increments Δw over the horizon, a
// constant H = 2(ΘᵀΘ + ρI) with cond(H) ≈ 1e6, and torque bounds
// −w_max ≤ w_prev + cumsum(Δw) ≤ w_max as 2·50 rows [L; −L] of A_in (L the
// lower-triangular ones matrix). Θ = T L maps Δw to the output over the horizon, T the
// Toeplitz matrix of the impulse response of a lightly damped mode (8 Hz, ζ = 0.02,
// Ts = 2 ms). The sequence of QPs is a closed-loop run that tracks a sine the bounded
// torque cannot quite follow, so 5…20 bounds are active in a typical period.
//   build/tests/flexlab_bench --benchmark_filter=Qp
// Each solve is timed alone (manual time); counters: median_us, p99_us, max_us per
// solve, and per solve on average iterations, factor_updates and active rows.
//   BM_QpMpcWarm   — warm-started from the previous period's result.active (the use)
//   BM_QpMpcCold   — the same QPs from an empty warm set
//   BM_QpMpcConstruct — the constructor alone (checks, H = LLᵀ, J = L⁻ᵀ, row norms)
//   BM_QpMpcConstructAndSolve — a solver constructed and solved once per QP (a one-shot
//                    caller: the cold start including the constructor's factorisation)
//   BM_QpMpcSteady — one operating point, f perturbed by 1e-6 relative noise each solve
//                    (the active set never changes: the one-KKT-solve path)
#include <benchmark/benchmark.h>

#include "latency.h"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "control/qp_solver.h"

using namespace flexlab;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

struct MpcQps {
  MatrixXd H, A_in, Theta;
  std::vector<VectorXd> f, b_in, e;  // one QP per control period, in closed-loop order
  std::vector<int> active;           // number of active bounds at each period's optimum
  double cond_H = 0;
};

const MpcQps& mpc_qps() {
  static const MpcQps qps = [] {
    MpcQps q;
    const int N = 50;
    const double Ts = 2e-3, w = 2 * std::numbers::pi * 8, zeta = 0.02, wmax = 1.0;
    // The mode ÿ + 2ζωẏ + ω²y = ω²u, exact zero-order-hold discretisation.
    Eigen::Matrix2d Ac;
    Ac << 0, 1, -w * w, -2 * zeta * w;
    const Eigen::Vector2d Bc(0, w * w);
    Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
    M.topLeftCorner(2, 2) = Ac * Ts;
    M.topRightCorner(2, 1) = Bc * Ts;
    // exp(M) by scaling and squaring of a Taylor series.
    Eigen::Matrix3d E = Eigen::Matrix3d::Identity(), term = Eigen::Matrix3d::Identity();
    const Eigen::Matrix3d Ms = M / 1024.0;
    for (int k = 1; k < 20; ++k) {
      term = term * Ms / k;
      E += term;
    }
    for (int k = 0; k < 10; ++k) E = E * E;
    const Eigen::Matrix2d A = E.topLeftCorner(2, 2);
    const Eigen::Vector2d B = E.topRightCorner(2, 1);
    const Eigen::RowVector2d C(1, 0);
    MatrixXd T = MatrixXd::Zero(N, N), O(N, 2);
    Eigen::Matrix2d Ak = A;  // A^(i+1)
    std::vector<double> h(N);
    Eigen::Vector2d x = B;
    for (int i = 0; i < N; ++i) {
      h[static_cast<std::size_t>(i)] = C * x;  // y_{k+i+1} response to u_k
      x = A * x;
      O.row(i) = C * Ak;
      Ak = A * Ak;
    }
    for (int i = 0; i < N; ++i)
      for (int j = 0; j <= i; ++j) T(i, j) = h[static_cast<std::size_t>(i - j)];
    MatrixXd L = MatrixXd::Zero(N, N);
    for (int i = 0; i < N; ++i) L.row(i).head(i + 1).setOnes();
    const MatrixXd Theta = T * L;
    q.Theta = Theta;
    const Eigen::JacobiSVD<MatrixXd> svd(Theta);
    const double rho = svd.singularValues()[0] * svd.singularValues()[0] / 1e6;
    q.H = 2 * (Theta.transpose() * Theta + rho * MatrixXd::Identity(N, N));
    const Eigen::SelfAdjointEigenSolver<MatrixXd> es(q.H);
    q.cond_H = es.eigenvalues().maxCoeff() / es.eigenvalues().minCoeff();
    q.A_in.resize(2 * N, N);
    q.A_in << L, -L;

    // Closed loop: apply the first Δw, advance the mode, repeat.
    QpSolver solver(q.H, MatrixXd(), q.A_in);
    QpResult r;
    Eigen::Vector2d state = Eigen::Vector2d::Zero();
    double w_prev = 0;
    const int periods = 3000;
    for (int k = 0; k < periods; ++k) {
      VectorXd ref(N);
      for (int i = 0; i < N; ++i) ref[i] = 1.2 * wmax * std::sin(2 * std::numbers::pi * 3.0 * (k + i + 1) * Ts);
      const VectorXd e = O * state + T * VectorXd::Constant(N, w_prev) - ref;
      VectorXd f = 2 * Theta.transpose() * e;
      VectorXd b(2 * N);
      b << VectorXd::Constant(N, wmax - w_prev), VectorXd::Constant(N, wmax + w_prev);
      solver.solve(f, VectorXd(), b, r.active, r);
      if (r.status != QpStatus::optimal) std::abort();
      q.f.push_back(f);
      q.b_in.push_back(b);
      q.e.push_back(e);
      q.active.push_back(static_cast<int>(r.active.size()));
      w_prev += r.z[0];
      state = A * state + B * w_prev;
    }
    return q;
  }();
  return qps;
}

struct Samples {
  std::vector<double> us;
  double iterations = 0, updates = 0, active = 0;
  // One solve, timed alone and counted.
  void timed_solve(benchmark::State& state, QpSolver& solver, const VectorXd& f, const VectorXd& b_in,
                   const std::vector<int>& warm, QpResult& r) {
    const auto t0 = std::chrono::steady_clock::now();
    solver.solve(f, VectorXd(), b_in, warm, r);
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    state.SetIterationTime(sec);
    if (r.status != QpStatus::optimal) state.SkipWithError("QP not optimal");
    us.push_back(sec * 1e6);
    iterations += r.iterations;
    updates += r.factor_updates;
    active += static_cast<double>(r.active.size());
  }
  void report(benchmark::State& state) {
    const double n = static_cast<double>(us.size());
    bench::report_latency(state, us);
    state.counters["iterations"] = iterations / n;
    state.counters["factor_updates"] = updates / n;
    state.counters["active"] = active / n;
  }
};

// Plays the closed-loop sequence forward and back (consecutive QPs are always
// neighbouring periods). Every period is solved (warm from the previous one, or cold);
// only periods with lo…hi active bounds at the optimum are timed, each solve alone.
void run_sequence(benchmark::State& state, bool warm, int lo, int hi) {
  const MpcQps& q = mpc_qps();
  QpSolver solver(q.H, MatrixXd(), q.A_in);
  QpResult r;
  const std::vector<int> none;
  const VectorXd b_eq;
  Samples s;
  s.us.reserve(1 << 20);
  const long K = static_cast<long>(q.f.size());
  solver.solve(q.f[0], b_eq, q.b_in[0], none, r);
  long k = 0;
  for (auto _ : state) {
    std::size_t i = 0;
    for (;;) {  // the next period to time, solving the ones between untimed
      const long phase = ++k % (2 * K);
      i = static_cast<std::size_t>(phase < K ? phase : 2 * K - 1 - phase);
      if (q.active[i] >= lo && q.active[i] <= hi) break;
      solver.solve(q.f[i], b_eq, q.b_in[i], warm ? r.active : none, r);
    }
    s.timed_solve(state, solver, q.f[i], q.b_in[i], warm ? r.active : none, r);
  }
  s.report(state);
  state.counters["cond_H"] = q.cond_H;
}

// The periods with 5…20 active bounds (the specification's case), warm and cold.
void BM_QpMpcWarm(benchmark::State& state) { run_sequence(state, true, 5, 20); }
BENCHMARK(BM_QpMpcWarm)->UseManualTime()->Iterations(30000)->Unit(benchmark::kMicrosecond);

void BM_QpMpcCold(benchmark::State& state) { run_sequence(state, false, 5, 20); }
BENCHMARK(BM_QpMpcCold)->UseManualTime()->Iterations(10000)->Unit(benchmark::kMicrosecond);

// The same periods, each with a solver constructed for it (H, A_in copied in, checked and
// factorised) and solved cold: what solve_qp costs.
void BM_QpMpcConstructAndSolve(benchmark::State& state) {
  const MpcQps& q = mpc_qps();
  std::vector<std::size_t> periods;
  for (std::size_t i = 0; i < q.f.size(); ++i)
    if (q.active[i] >= 5 && q.active[i] <= 20) periods.push_back(i);
  QpResult r;
  std::vector<double> us;
  us.reserve(1 << 16);
  const std::vector<int> none;
  const VectorXd b_eq;
  const MatrixXd A_eq;
  std::size_t k = 0;
  for (auto _ : state) {
    const std::size_t i = periods[k++ % periods.size()];
    const auto t0 = std::chrono::steady_clock::now();
    QpSolver solver(q.H, A_eq, q.A_in);
    solver.solve(q.f[i], b_eq, q.b_in[i], none, r);
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    state.SetIterationTime(sec);
    if (r.status != QpStatus::optimal) state.SkipWithError("QP not optimal");
    us.push_back(sec * 1e6);
  }
  bench::report_latency(state, us);
}
BENCHMARK(BM_QpMpcConstructAndSolve)->UseManualTime()->Iterations(5000)->Unit(benchmark::kMicrosecond);

void BM_QpMpcConstruct(benchmark::State& state) {
  const MpcQps& q = mpc_qps();
  const MatrixXd A_eq;
  std::vector<double> us;
  us.reserve(1 << 16);
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    QpSolver solver(q.H, A_eq, q.A_in);
    benchmark::DoNotOptimize(solver);
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    state.SetIterationTime(sec);
    us.push_back(sec * 1e6);
  }
  bench::report_latency(state, us);
}
BENCHMARK(BM_QpMpcConstruct)->UseManualTime()->Iterations(5000)->Unit(benchmark::kMicrosecond);

// Every period of the closed loop (0…50 active bounds), warm.
void BM_QpMpcWarmAllPeriods(benchmark::State& state) { run_sequence(state, true, 0, 1000); }
BENCHMARK(BM_QpMpcWarmAllPeriods)->UseManualTime()->Iterations(30000)->Unit(benchmark::kMicrosecond);

// One operating point (a period with 10…15 active bounds), f = 2Θᵀ(e + δe) with δe
// noise of 1e-3 of the rms predicted error: output noise, as the state estimate has.
void BM_QpMpcSteady(benchmark::State& state) {
  const MpcQps& q = mpc_qps();
  QpSolver solver(q.H, MatrixXd(), q.A_in);
  QpResult r;
  std::size_t pick = 0;
  for (std::size_t i = 0; i < q.f.size(); ++i) {
    solver.solve(q.f[i], VectorXd(), q.b_in[i], {}, r);
    if (r.active.size() >= 10 && r.active.size() <= 15) {
      pick = i;
      break;
    }
  }
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0.0, 1.0);
  const int jitters = 64;
  std::vector<VectorXd> f(jitters);
  const double rms = q.e[pick].norm() / std::sqrt(static_cast<double>(q.e[pick].size()));
  for (VectorXd& fj : f) {
    VectorXd e = q.e[pick];
    for (Eigen::Index i = 0; i < e.size(); ++i) e[i] += 1e-3 * rms * noise(rng);
    fj = 2 * q.Theta.transpose() * e;
  }
  solver.solve(f[0], VectorXd(), q.b_in[pick], {}, r);
  Samples s;
  s.us.reserve(1 << 20);
  long k = 0;
  for (auto _ : state) {
    s.timed_solve(state, solver, f[static_cast<std::size_t>(k++ % jitters)], q.b_in[pick], r.active, r);
  }
  s.report(state);
}
BENCHMARK(BM_QpMpcSteady)->UseManualTime()->Iterations(60000)->Unit(benchmark::kMicrosecond);

}  // namespace
