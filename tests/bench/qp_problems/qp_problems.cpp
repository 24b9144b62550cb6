// The QP solver (control/qp_solver.h) on problems in the benchmark text format
// (tests/data/qp/README.md), e.g. the dense subset of the public MPC QP benchmark
// (qpsolvers/mpc_qpbenchmark) converted to that format:
//   build/tests/flexlab_qp_problems tests/data/qp/*.txt [--repeat N]
// One line per problem: status, iterations, the three residuals of the benchmark's
// high-accuracy test (primal, dual, duality gap; qp_text_problem.h), the objective,
// and the median over N repeats of
//   cold  — QpSolver constructed and solved once (what a one-shot caller pays),
//   solve — a cold solve on a constructed solver (empty warm set),
//   warm  — a solve warm-started from its own optimal active set.
// Exit status 1 when a file cannot be read.
#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "control/qp_solver.h"
#include "qp_text_problem.h"

using namespace flexlab;

namespace {

template <class F>
double median_us(int repeat, F&& f) {
  std::vector<double> us;
  us.reserve(static_cast<std::size_t>(repeat));
  for (int k = 0; k < repeat; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
  }
  std::nth_element(us.begin(), us.begin() + static_cast<long>(us.size() / 2), us.end());
  return us[us.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  int repeat = 200;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--repeat" && i + 1 < argc) {
      repeat = std::max(1, std::atoi(argv[++i]));
    } else if (a == "-h" || a == "--help") {
      std::printf("usage: flexlab_qp_problems FILE... [--repeat N]\n");
      return 0;
    } else {
      files.push_back(a);
    }
  }
  if (files.empty()) {
    std::fprintf(stderr, "usage: flexlab_qp_problems FILE... [--repeat N]\n");
    return 2;
  }
  std::printf("%-14s %4s %4s %4s %-10s %5s %9s %9s %9s %16s %9s %9s %9s\n", "problem", "n", "m_in", "m_eq",
              "status", "iter", "primal", "dual", "gap", "objective", "cold_us", "solve_us", "warm_us");
  int bad = 0;
  for (const std::string& file : files) {
    test::TextQp p;
    try {
      p = test::read_text_qp(file);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s\n", e.what());
      bad = 1;
      continue;
    }
    QpResult r;
    {
      QpSolver s(p.H, p.A_eq, p.A_in);
      s.solve(p.f, p.b_eq, p.b_in, {}, r);
    }
    const test::QpResiduals res = test::qp_residuals(p, r);
    const double objective = 0.5 * r.z.dot(p.H * r.z) + p.f.dot(r.z);
    QpResult scratch;
    const double cold = median_us(repeat, [&] {
      QpSolver s(p.H, p.A_eq, p.A_in);
      s.solve(p.f, p.b_eq, p.b_in, {}, scratch);
    });
    QpSolver s(p.H, p.A_eq, p.A_in);
    const std::vector<int> none;
    const double solve = median_us(repeat, [&] { s.solve(p.f, p.b_eq, p.b_in, none, scratch); });
    const std::vector<int> warm_set = r.active;
    const double warm = median_us(repeat, [&] { s.solve(p.f, p.b_eq, p.b_in, warm_set, scratch); });
    std::printf("%-14s %4ld %4ld %4ld %-10s %5d %9.1e %9.1e %9.1e %16.10g %9.1f %9.1f %9.1f\n", p.name.c_str(),
                static_cast<long>(p.H.rows()), static_cast<long>(p.A_in.rows()), static_cast<long>(p.A_eq.rows()),
                to_string(r.status), r.iterations, res.primal, res.dual, res.gap, objective, cold, solve, warm);
    if (r.status != QpStatus::optimal) std::printf("  %s\n", r.message.c_str());
  }
  return bad;
}
