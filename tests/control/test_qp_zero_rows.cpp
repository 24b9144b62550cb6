// Zero rows in the QP solver (control/qp_solver.h): a row of zeros, or one numerically
// zero against the problem's other rows, whose right-hand side is rounding noise must be
// judged with the same scale-aware tolerance as every other row (it holds), and one whose
// right-hand side is clearly negative must stay infeasible. Checked on problems with a
// known solution (z*, λ* chosen first, f and b made to fit) and on LIPMWALK10 of the
// public MPC QP benchmark (tests/data/qp/README.md; its row 0 is zero with h = −2.78e-17),
// whose optimality is certified independently by its residuals and a dual bound.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "control/qp_solver.h"
#include "lti_fixtures.h"
#include "qp_text_problem.h"

namespace flexlab {
namespace test_qp_zero_rows {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// A problem whose solution is z* with the first k inequalities active at multipliers
// in [0.5, 2] and the others slack by [0.1, 1]·‖a_i‖; one equality row, consistent.
struct Known {
  MatrixXd H, A_eq, A_in;
  VectorXd f, b_eq, b_in, z_star;
};

Known known_problem(int n, int m, int k, double row_scale, std::mt19937& rng) {
  Known p;
  const MatrixXd X = test::randn(n, n, rng);
  p.H = X * X.transpose() + MatrixXd::Identity(n, n);
  p.A_in = row_scale * test::randn(m, n, rng);
  p.A_eq = row_scale * test::randn(1, n, rng);
  p.z_star = test::randn(n, 1, rng);
  std::uniform_real_distribution<double> lam(0.5, 2.0), slack(0.1, 1.0);
  p.b_in = p.A_in * p.z_star;
  VectorXd g = p.H * p.z_star;
  for (int i = 0; i < m; ++i) {
    if (i < k) {
      g += lam(rng) * p.A_in.row(i).transpose();
    } else {
      p.b_in[i] += slack(rng) * p.A_in.row(i).norm();
    }
  }
  p.b_eq = p.A_eq * p.z_star;
  g += 0.7 * p.A_eq.row(0).transpose();
  p.f = -g;
  return p;
}

// Inserts `row` (right-hand side b) as inequality `at`.
void insert_inequality(Known& p, int at, const Eigen::RowVectorXd& row, double b) {
  const Eigen::Index m = p.A_in.rows();
  MatrixXd A(m + 1, p.A_in.cols());
  VectorXd bb(m + 1);
  A << p.A_in.topRows(at), row, p.A_in.bottomRows(m - at);
  bb << p.b_in.head(at), b, p.b_in.tail(m - at);
  p.A_in = A;
  p.b_in = bb;
}

QpResult solve(const Known& p) {
  QpSolver s(p.H, p.A_eq, p.A_in);
  QpResult r;
  s.solve(p.f, p.b_eq, p.b_in, {}, r);
  return r;
}

TEST(QpZeroRows, RoundingNoiseOnAZeroRowHoldsAndTheSolutionIsUnchanged) {
  std::mt19937 rng(7);
  const double eps = std::numeric_limits<double>::epsilon();
  int cases = 0;
  for (int n : {4, 16, 50})
    for (double scale : {1e-6, 1.0, 1e6})           // rows (and b) in any units
      for (double noise : {-8.0, -1.0, 1.0, 8.0}) {  // b = noise · ε · max|b|
        Known p = known_problem(n, 2 * n, n / 3, scale, rng);
        const double b = noise * eps * p.b_in.cwiseAbs().maxCoeff();
        const int at = static_cast<int>(rng() % static_cast<unsigned>(p.A_in.rows()));
        insert_inequality(p, at, Eigen::RowVectorXd::Zero(n), b);
        // A numerically zero row too: entries at rounding of the others' size.
        insert_inequality(p, 0, 1e-3 * eps * scale * test::randn(1, n, rng), -b);
        const QpResult r = solve(p);
        ASSERT_EQ(r.status, QpStatus::optimal) << "n " << n << " scale " << scale << " b " << b << ": " << r.message;
        EXPECT_LE((r.z - p.z_star).norm(), 1e-8 * (1 + p.z_star.norm())) << n << " " << scale;
        EXPECT_EQ(r.lambda_in[at + 1], 0.0);
        EXPECT_EQ(r.lambda_in[0], 0.0);
        ++cases;
      }
  EXPECT_EQ(cases, 36);
}

TEST(QpZeroRows, AClearlyNegativeRightHandSideOnAZeroRowStaysInfeasible) {
  std::mt19937 rng(8);
  for (int n : {4, 16, 50})
    for (double scale : {1e-6, 1.0, 1e6})
      for (double rel : {-1e-6, -1e-3, -1.0}) {  // b = rel · max|b|: far beyond rounding
        Known p = known_problem(n, 2 * n, n / 3, scale, rng);
        const double b = rel * p.b_in.cwiseAbs().maxCoeff();
        const int at = n / 2;
        insert_inequality(p, at, Eigen::RowVectorXd::Zero(n), b);
        const QpResult r = solve(p);
        ASSERT_EQ(r.status, QpStatus::infeasible) << n << " " << scale << " " << b;
        EXPECT_NE(r.message.find("inequality " + std::to_string(at) + " has a zero row"), std::string::npos)
            << r.message;
      }
}

TEST(QpZeroRows, AZeroEqualityRowIsConsistentWithinRoundingAndInconsistentBeyond) {
  std::mt19937 rng(9);
  const double eps = std::numeric_limits<double>::epsilon();
  for (int n : {4, 16, 50}) {
    Known p = known_problem(n, 2 * n, n / 3, 1.0, rng);
    MatrixXd A_eq(2, n);
    A_eq << p.A_eq, Eigen::RowVectorXd::Zero(n);
    VectorXd b_eq(2);
    const double size = p.b_in.cwiseAbs().maxCoeff();
    for (double b : {-4 * eps * size, 4 * eps * size}) {
      b_eq << p.b_eq[0], b;
      QpSolver s(p.H, A_eq, p.A_in);
      QpResult r;
      s.solve(p.f, b_eq, p.b_in, {}, r);
      ASSERT_EQ(r.status, QpStatus::optimal) << n << " " << b << ": " << r.message;
      EXPECT_LE((r.z - p.z_star).norm(), 1e-8 * (1 + p.z_star.norm()));
      EXPECT_EQ(s.dependent_equalities(), std::vector<int>{1});
    }
    b_eq << p.b_eq[0], 1e-3 * size;
    QpSolver s(p.H, A_eq, p.A_in);
    QpResult r;
    s.solve(p.f, b_eq, p.b_in, {}, r);
    EXPECT_EQ(r.status, QpStatus::infeasible);
    EXPECT_NE(r.message.find("equality 1 is inconsistent"), std::string::npos) << r.message;
  }
}

TEST(QpZeroRows, ADuplicateRowWhoseRightHandSideDiffersByRoundingIsNotInfeasible) {
  std::mt19937 rng(10);
  const double eps = std::numeric_limits<double>::epsilon();
  for (int n : {4, 16, 50}) {
    Known p = known_problem(n, 2 * n, n / 3, 1.0, rng);
    // Row 0 is active at z*; a copy of it whose b is lower by a few ulps of the row's terms.
    const double b = p.b_in[0] - 4 * eps * (std::abs(p.b_in[0]) + p.A_in.row(0).cwiseAbs() * p.z_star.cwiseAbs());
    insert_inequality(p, static_cast<int>(p.A_in.rows()), p.A_in.row(0), b);
    const QpResult r = solve(p);
    ASSERT_EQ(r.status, QpStatus::optimal) << n << ": " << r.message;
    EXPECT_LE((r.z - p.z_star).norm(), 1e-8 * (1 + p.z_star.norm()));
  }
}

// LIPMWALK10 (16 variables, 32 inequalities): reported infeasible before the zero row was
// judged with a tolerance. Optimal with the benchmark's high-accuracy residuals ≤ 1e-9;
// the objective is within 1e-9 (relative) of the true optimum because the dual function
// at the returned λ ≥ 0, a lower bound on it, is that close; and it matches the
// reference −1.07142 to the digits published.
TEST(QpPublicProblem, Lipmwalk10IsSolvedToTheBenchmarksHighAccuracy) {
  const test::TextQp p = test::read_text_qp(std::string(FLEXLAB_TEST_DATA_DIR) + "/qp/LIPMWALK10.txt");
  ASSERT_EQ(p.H.rows(), 16);
  ASSERT_EQ(p.A_in.rows(), 32);
  ASSERT_EQ(p.A_in.row(0).norm(), 0.0);  // the case: a zero row ...
  ASSERT_LT(p.b_in[0], 0.0);             // ... whose h is rounding below zero
  ASSERT_GT(p.b_in[0], -1e-15);
  QpSolver s(p.H, p.A_eq, p.A_in);
  QpResult r;
  s.solve(p.f, p.b_eq, p.b_in, {}, r);
  ASSERT_EQ(r.status, QpStatus::optimal) << r.message;
  const test::QpResiduals res = test::qp_residuals(p, r);
  EXPECT_LE(res.primal, 1e-9);
  EXPECT_LE(res.dual, 1e-9);
  EXPECT_LE(res.gap, 1e-9);
  const double primal = 0.5 * r.z.dot(p.H * r.z) + p.f.dot(r.z);
  ASSERT_TRUE((r.lambda_in.array() >= 0).all());
  const VectorXd w = p.f + p.A_in.transpose() * r.lambda_in;
  const double dual = -0.5 * w.dot(p.H.llt().solve(w)) - p.b_in.dot(r.lambda_in);
  EXPECT_LE(dual, primal + 1e-12);
  EXPECT_LE(primal - dual, 1e-9 * std::abs(primal)) << "primal " << primal << " dual " << dual;
  EXPECT_NEAR(primal, -1.07142, 1e-5);
  // The same problem with row 0's h clearly negative has no solution.
  test::TextQp q = p;
  q.b_in[0] = -1e-3;
  s.solve(q.f, q.b_eq, q.b_in, {}, r);
  EXPECT_EQ(r.status, QpStatus::infeasible);
  EXPECT_NE(r.message.find("inequality 0 has a zero row"), std::string::npos) << r.message;
}

}  // namespace test_qp_zero_rows
}  // namespace flexlab
