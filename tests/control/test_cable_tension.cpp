// Cable tension calculation (eqs. 7-1, 7-2) against oracles built here: structure
// matrices of the Feriba-3 (eq. 7-3: cables towards the corners of a square frame,
// moment arms ±r) at the centre and at random poses; the kernel from cofactors (the
// generalized cross product) and T_p = Sᵀ(SSᵀ)⁻¹F by normal equations; S T = F and
// the limits for many random wrenches; closed form at t_min; maximum margin and
// minimum norm against a brute-force grid of λ; the feasible flag against a scan;
// an infeasible wrench reported, not clipped; argument errors naming the field;
// the out-parameter form reusing its storage; other sizes (n = 2, 6 and 8).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "control/cable_tension.h"

namespace flexlab {
namespace test_cable_tension {

using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr double kRadius = 0.03;      // end-effector and pulley radius [m] (thesis §7.2)
constexpr double kHalfFrame = 0.5;    // the square frame's corners at (±0.5, ±0.5) m
const TensionLimits kLimits{0.5, 3.5};  // [N] (thesis §7.4)
const TensionMethod kMethods[] = {TensionMethod::closed_form, TensionMethod::minimum_norm,
                                  TensionMethod::max_margin};

/// Eq. 7-3 at the end-effector position (x, y): column i = [cos η_i; sin η_i; ±r], η_i the
/// direction from the end-effector to corner i (counter-clockwise from (+, +)).
MatrixXd feriba_structure(double x, double y) {
  const double cx[4] = {kHalfFrame, -kHalfFrame, -kHalfFrame, kHalfFrame};
  const double cy[4] = {kHalfFrame, kHalfFrame, -kHalfFrame, -kHalfFrame};
  MatrixXd S(3, 4);
  for (int i = 0; i < 4; ++i) {
    const double eta = std::atan2(cy[i] - y, cx[i] - x);
    S(0, i) = std::cos(eta);
    S(1, i) = std::sin(eta);
    S(2, i) = (i % 2 == 0 ? 1.0 : -1.0) * kRadius;
  }
  return S;
}

/// The centre and five random poses inside the frame.
std::vector<MatrixXd> feriba_poses() {
  std::vector<MatrixXd> out{feriba_structure(0, 0)};
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> pos(-0.3, 0.3);
  for (int k = 0; k < 5; ++k) out.push_back(feriba_structure(pos(rng), pos(rng)));
  return out;
}

/// Determinant by Gaussian elimination with partial pivoting (small matrices).
double det(MatrixXd A) {
  const Eigen::Index n = A.rows();
  double d = 1;
  for (Eigen::Index k = 0; k < n; ++k) {
    Eigen::Index piv = k;
    for (Eigen::Index i = k + 1; i < n; ++i)
      if (std::abs(A(i, k)) > std::abs(A(piv, k))) piv = i;
    if (A(piv, k) == 0) return 0;
    if (piv != k) {
      A.row(piv).swap(A.row(k));
      d = -d;
    }
    d *= A(k, k);
    for (Eigen::Index i = k + 1; i < n; ++i) A.row(i) -= A(i, k) / A(k, k) * A.row(k);
  }
  return d;
}

/// Oracle kernel: N_i = (−1)^i det(S without column i) (S N = 0 by Laplace expansion of
/// [s_r; S] for every row s_r), normalized, oriented Σ N_i ≥ 0.
VectorXd cofactor_kernel(const MatrixXd& S) {
  const Eigen::Index n = S.rows(), m = S.cols();
  VectorXd N(m);
  for (Eigen::Index i = 0; i < m; ++i) {
    MatrixXd minor(n, n);
    for (Eigen::Index j = 0, c = 0; j < m; ++j)
      if (j != i) minor.col(c++) = S.col(j);
    N[i] = (i % 2 == 0 ? 1.0 : -1.0) * det(minor);
  }
  N.normalize();
  if (N.sum() < 0) N = -N;
  return N;
}

/// Oracle particular solution: Sᵀ (S Sᵀ)⁻¹ F.
VectorXd normal_equation_solution(const MatrixXd& S, const VectorXd& F) {
  return S.transpose() * (S * S.transpose()).ldlt().solve(F);
}

double margin_of(const VectorXd& T, const TensionLimits& l) {
  double g = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < T.size(); ++i) g = std::min({g, T[i] - l.t_min, l.t_max - T[i]});
  return g;
}

VectorXd random_wrench(std::mt19937& rng, double force, double moment) {
  std::uniform_real_distribution<double> f(-force, force), m(-moment, moment);
  VectorXd F(3);
  F << f(rng), f(rng), m(rng);
  return F;
}

/// Grid of λ over [lo, hi] (both included).
std::vector<double> lambda_grid(double lo, double hi, int points) {
  std::vector<double> g(points);
  for (int k = 0; k < points; ++k) g[k] = lo + (hi - lo) * k / (points - 1);
  return g;
}

template <class F>
void expect_field_error(F&& f, const std::string& field) {
  try {
    f();
    ADD_FAILURE() << "no exception; expected std::invalid_argument starting with '" << field << ":'";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind(field + ":", 0), 0u) << e.what();
  }
}

TEST(CableTension, FeribaCentreHasTheUniformKernel) {
  const MatrixXd S = feriba_structure(0, 0);
  const VectorXd F = VectorXd::Zero(3);
  const CableTensions c = cable_tensions(S, F, kLimits, TensionMethod::closed_form);
  EXPECT_LT((c.N - VectorXd::Constant(4, 0.5)).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_LT(c.T_p.cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_TRUE(c.feasible);
  EXPECT_NEAR(c.lambda_lo, 1.0, 1e-14);  // 0.5 N per cable / N_i = 0.5
  EXPECT_NEAR(c.lambda_hi, 7.0, 1e-14);
  EXPECT_LT((c.T - VectorXd::Constant(4, 0.5)).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_NEAR(c.margin, 0.0, 1e-14);
  // Minimum norm wants λ = 0 (all slack) and is clamped to λ_lo.
  const CableTensions n = cable_tensions(S, F, kLimits, TensionMethod::minimum_norm);
  EXPECT_LT((n.T - VectorXd::Constant(4, 0.5)).cwiseAbs().maxCoeff(), 1e-14);
  // Maximum margin: every cable at the middle of [0.5, 3.5].
  const CableTensions m = cable_tensions(S, F, kLimits, TensionMethod::max_margin);
  EXPECT_LT((m.T - VectorXd::Constant(4, 2.0)).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_NEAR(m.margin, 1.5, 1e-14);
  EXPECT_EQ(m.violation, 0.0);
}

TEST(CableTension, RandomWrenchesSolveTheStaticsWithinTheLimits) {
  std::mt19937 rng(11);
  int feasible = 0, infeasible = 0;
  for (const MatrixXd& S : feriba_poses()) {
    const VectorXd N_oracle = cofactor_kernel(S);
    for (int k = 0; k < 300; ++k) {
      const VectorXd F = random_wrench(rng, 3.0, 0.05);
      const VectorXd Tp_oracle = normal_equation_solution(S, F);
      for (TensionMethod method : kMethods) {
        const CableTensions c = cable_tensions(S, F, kLimits, method);
        ASSERT_EQ(c.T.size(), 4);
        EXPECT_LT((S * c.T - F).cwiseAbs().maxCoeff(), 1e-10);
        EXPECT_LT(std::abs(c.residual - (S * c.T - F).cwiseAbs().maxCoeff()), 1e-15);
        EXPECT_LT((c.N - N_oracle).cwiseAbs().maxCoeff(), 1e-12);
        EXPECT_LT((c.T_p - Tp_oracle).cwiseAbs().maxCoeff(), 1e-11);
        EXPECT_LT((c.T - c.T_p - c.lambda * c.N).cwiseAbs().maxCoeff(), 1e-12);
        EXPECT_GE(c.N.sum(), 0.0);
        EXPECT_NEAR(c.margin, margin_of(c.T, kLimits), 1e-15);
        if (c.feasible) {
          EXPECT_GE(c.T.minCoeff(), kLimits.t_min - 1e-12);
          EXPECT_LE(c.T.maxCoeff(), kLimits.t_max + 1e-12);
          EXPECT_GE(c.lambda, c.lambda_lo);
          EXPECT_LE(c.lambda, c.lambda_hi);
          EXPECT_EQ(c.violation, 0.0);
          EXPECT_GE(c.margin, -1e-12);
        } else {
          EXPECT_GT(c.lambda_lo, c.lambda_hi);
          EXPECT_GT(c.violation, 0.0);
          EXPECT_NEAR(c.violation, -c.margin, 1e-15);
        }
      }
      (cable_tensions(S, F, kLimits).feasible ? feasible : infeasible)++;
    }
  }
  // Both kinds of wrench were exercised.
  EXPECT_GT(feasible, 300);
  EXPECT_GT(infeasible, 100);
}

TEST(CableTension, ClosedFormPutsTheSlackestCableAtTminWithTheLeastTotalTension) {
  std::mt19937 rng(12);
  int checked = 0;
  for (const MatrixXd& S : feriba_poses()) {
    const VectorXd N = cofactor_kernel(S);
    if (N.minCoeff() <= 0) continue;  // the statement needs N > 0
    for (int k = 0; k < 200; ++k) {
      const VectorXd F = random_wrench(rng, 2.0, 0.03);
      const CableTensions c = cable_tensions(S, F, kLimits, TensionMethod::closed_form);
      if (!c.feasible) continue;
      ++checked;
      EXPECT_NEAR(c.T.minCoeff(), kLimits.t_min, 1e-12);
      // No feasible λ on a grid has a smaller total tension.
      for (double l : lambda_grid(c.lambda_lo, c.lambda_hi, 201)) {
        EXPECT_LE(c.T.sum(), (c.T_p + l * c.N).sum() + 1e-12);
      }
    }
  }
  EXPECT_GT(checked, 500);
}

TEST(CableTension, MaxMarginIsAtLeastTheMarginOfEveryLambdaOnAGrid) {
  std::mt19937 rng(13);
  int checked_feasible = 0, checked_infeasible = 0;
  for (const MatrixXd& S : feriba_poses()) {
    for (int k = 0; k < 150; ++k) {
      const VectorXd F = random_wrench(rng, 3.0, 0.05);
      const CableTensions c = cable_tensions(S, F, kLimits, TensionMethod::max_margin);
      const VectorXd Tp = normal_equation_solution(S, F), N = cofactor_kernel(S);
      // Feasible: the grid over [λ_lo, λ_hi]; infeasible: a wide one around it.
      const std::vector<double> grid = c.feasible ? lambda_grid(c.lambda_lo, c.lambda_hi, 4001)
                                                  : lambda_grid(c.lambda - 20, c.lambda + 20, 40001);
      const double step = grid[1] - grid[0];
      double grid_best = -std::numeric_limits<double>::infinity();
      for (double l : grid) grid_best = std::max(grid_best, margin_of(Tp + l * N, kLimits));
      EXPECT_GE(c.margin, grid_best - 1e-12);
      // … and the grid comes as close as its resolution allows (slopes |N_i| ≤ 1).
      EXPECT_LE(c.margin, grid_best + step * N.cwiseAbs().maxCoeff() + 1e-12);
      (c.feasible ? checked_feasible : checked_infeasible)++;
    }
  }
  EXPECT_GT(checked_feasible, 100);
  EXPECT_GT(checked_infeasible, 50);
}

/// Random 3 × 4 structure matrices whose kernel has entries of both signs.
std::vector<MatrixXd> mixed_sign_structures() {
  std::vector<MatrixXd> out;
  std::mt19937 rng(21);
  std::normal_distribution<double> d(0.0, 1.0);
  while (out.size() < 6) {
    MatrixXd S(3, 4);
    for (Eigen::Index j = 0; j < 4; ++j)
      for (Eigen::Index i = 0; i < 3; ++i) S(i, j) = d(rng);
    const VectorXd N = cofactor_kernel(S);
    if (N.minCoeff() < -0.1 && N.maxCoeff() > 0.1) out.push_back(S);
  }
  return out;
}

TEST(CableTension, MinimumNormIsTheSmallestFeasibleNorm) {
  std::mt19937 rng(14);
  std::uniform_real_distribution<double> tension(1.0, 3.0);
  int checked = 0, interior = 0;
  std::vector<MatrixXd> structures = feriba_poses();
  const std::size_t feriba_count = structures.size();
  for (const MatrixXd& S : mixed_sign_structures()) structures.push_back(S);
  for (std::size_t s = 0; s < structures.size(); ++s) {
    const MatrixXd& S = structures[s];
    const bool positive_kernel = cofactor_kernel(S).minCoeff() > 0;
    for (int k = 0; k < 150; ++k) {
      // Feriba: random wrenches; the others: wrenches of tensions inside the limits.
      VectorXd F = random_wrench(rng, 3.0, 0.05);
      if (s >= feriba_count) {
        VectorXd T0(4);
        for (Eigen::Index i = 0; i < 4; ++i) T0[i] = tension(rng);
        F = S * T0;
      }
      const CableTensions c = cable_tensions(S, F, kLimits, TensionMethod::minimum_norm);
      if (!c.feasible) continue;
      ++checked;
      const std::vector<double> grid = lambda_grid(c.lambda_lo, c.lambda_hi, 4001);
      double grid_best = std::numeric_limits<double>::infinity();
      for (double l : grid) grid_best = std::min(grid_best, (c.T_p + l * c.N).norm());
      EXPECT_LE(c.T.norm(), grid_best + 1e-12);
      EXPECT_GE(c.T.norm(), grid_best - (grid[1] - grid[0]) - 1e-12);
      // N > 0 and Nᵀ T_p = 0 put some T_p,i ≤ 0 < t_min: λ = 0 is below the interval and
      // minimum norm is the closed form's λ_lo.
      if (positive_kernel) {
        EXPECT_EQ(c.lambda, c.lambda_lo);
      }
      // Inside the interval it is T_p itself, the minimum-norm solution of S T = F.
      if (c.lambda_lo < 0 && 0 < c.lambda_hi) {
        ++interior;
        EXPECT_LT((c.T - normal_equation_solution(S, F)).cwiseAbs().maxCoeff(), 1e-11);
      }
    }
  }
  EXPECT_GT(checked, 300);
  EXPECT_GT(interior, 20);
}

TEST(CableTension, FeasibleFlagAgreesWithABruteForceScanOfLambda) {
  std::mt19937 rng(15);
  const double step = 1e-3;
  int agree = 0, feasible = 0;
  for (const MatrixXd& S : feriba_poses()) {
    const VectorXd N = cofactor_kernel(S);
    for (int k = 0; k < 100; ++k) {
      const VectorXd F = random_wrench(rng, 3.0, 0.05);
      const VectorXd Tp = normal_equation_solution(S, F);
      bool any = false;
      double first = 0, last = 0;
      for (double l = -40; l <= 40; l += step) {
        const VectorXd T = Tp + l * N;
        if (T.minCoeff() >= kLimits.t_min && T.maxCoeff() <= kLimits.t_max) {
          if (!any) first = l;
          any = true;
          last = l;
        }
      }
      const CableTensions c = cable_tensions(S, F, kLimits, TensionMethod::max_margin);
      // A wrench whose best margin is within the grid's reach of 0 is ambiguous to a scan.
      if (std::abs(c.margin) < 2 * step) continue;
      ++agree;
      EXPECT_EQ(c.feasible, any) << "F = " << F.transpose() << ", margin " << c.margin;
      if (any && c.feasible) {
        ++feasible;
        EXPECT_NEAR(c.lambda_lo, first, step);
        EXPECT_NEAR(c.lambda_hi, last, step);
      }
    }
  }
  EXPECT_GT(agree, 500);
  EXPECT_GT(feasible, 100);
}

TEST(CableTension, InfeasibleWrenchIsReportedOnTheSolutionLineNotClipped) {
  const MatrixXd S = feriba_structure(0.05, -0.1);
  VectorXd F(3);
  F << 50.0, 0.0, 0.0;  // far beyond 4 × 3.5 N
  VectorXd first;
  for (TensionMethod method : kMethods) {
    const CableTensions c = cable_tensions(S, F, kLimits, method);
    EXPECT_FALSE(c.feasible) << to_string(method);
    EXPECT_GT(c.lambda_lo, c.lambda_hi);
    EXPECT_GT(c.violation, 1.0);
    EXPECT_LT(c.margin, 0.0);
    EXPECT_LT((S * c.T - F).cwiseAbs().maxCoeff(), 1e-10);
    EXPECT_GT(c.T.maxCoeff(), kLimits.t_max);  // not clipped into the limits
    // The least violation on a wide grid of λ is no better.
    double best = std::numeric_limits<double>::infinity();
    for (double l : lambda_grid(-200, 200, 400001)) {
      const VectorXd T = c.T_p + l * c.N;
      double v = 0;
      for (Eigen::Index i = 0; i < 4; ++i) v = std::max({v, kLimits.t_min - T[i], T[i] - kLimits.t_max});
      best = std::min(best, v);
    }
    EXPECT_LE(c.violation, best + 1e-12);
    EXPECT_GE(c.violation, best - 1e-3);
    // Every method answers with the same least-violating tensions.
    if (first.size() == 0) first = c.T;
    EXPECT_LT((c.T - first).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(CableTension, BadArgumentsNameTheirField) {
  const MatrixXd S = feriba_structure(0, 0);
  const VectorXd F = VectorXd::Zero(3);
  expect_field_error([&] { cable_tensions(MatrixXd::Identity(3, 3), F, kLimits); }, "S");
  expect_field_error([&] { cable_tensions(MatrixXd::Ones(3, 5), F, kLimits); }, "S");
  expect_field_error([&] { cable_tensions(MatrixXd(0, 1), VectorXd(0), kLimits); }, "S");
  MatrixXd deficient = S;
  deficient.row(2) = S.row(0) + S.row(1);  // rank 2
  expect_field_error([&] { cable_tensions(deficient, F, kLimits); }, "S");
  expect_field_error([&] { cable_tensions(MatrixXd::Zero(3, 4), F, kLimits); }, "S");
  MatrixXd with_nan = S;
  with_nan(1, 2) = std::nan("");
  expect_field_error([&] { cable_tensions(with_nan, F, kLimits); }, "S");
  expect_field_error([&] { cable_tensions(S, VectorXd::Zero(2), kLimits); }, "F");
  expect_field_error([&] { cable_tensions(S, VectorXd::Zero(4), kLimits); }, "F");
  VectorXd bad = F;
  bad[2] = std::numeric_limits<double>::infinity();
  expect_field_error([&] { cable_tensions(S, bad, kLimits); }, "F");
  bad[2] = std::nan("");
  expect_field_error([&] { cable_tensions(S, bad, kLimits); }, "F");
  expect_field_error([&] { cable_tensions(S, F, TensionLimits{-0.1, 3.5}); }, "limits");
  expect_field_error([&] { cable_tensions(S, F, TensionLimits{1.0, 1.0}); }, "limits");
  expect_field_error([&] { cable_tensions(S, F, TensionLimits{2.0, 1.0}); }, "limits");
  expect_field_error([&] { cable_tensions(S, F, TensionLimits{0.5, std::nan("")}); }, "limits");
  expect_field_error([&] { cable_tensions(S, F, TensionLimits{0.5, HUGE_VAL}); }, "limits");
  // t_min = 0 is allowed.
  EXPECT_NO_THROW(cable_tensions(S, F, TensionLimits{0.0, 1.0}));
}

TEST(CableTension, MethodNamesRoundTripAndUnknownOnesNameThePath) {
  for (TensionMethod m : kMethods) EXPECT_EQ(tension_method_from_string(to_string(m), "x"), m);
  EXPECT_EQ(to_string(TensionMethod::closed_form), "closed_form");
  EXPECT_EQ(to_string(TensionMethod::minimum_norm), "minimum_norm");
  EXPECT_EQ(to_string(TensionMethod::max_margin), "max_margin");
  expect_field_error([] { tension_method_from_string("lp", "controller.tension.method"); },
                     "controller.tension.method");
}

TEST(CableTension, OutParameterFormReusesItsStorage) {
  const MatrixXd S = feriba_structure(0.1, 0.05);
  std::mt19937 rng(16);
  CableTensions out;
  cable_tensions(S, random_wrench(rng, 1, 0.01), kLimits, TensionMethod::max_margin, out);
  const double* T = out.T.data();
  const double* Tp = out.T_p.data();
  const double* N = out.N.data();
  for (int k = 0; k < 50; ++k) {
    const VectorXd F = random_wrench(rng, 3, 0.05);
    for (TensionMethod method : kMethods) {
      cable_tensions(S, F, kLimits, method, out);
      EXPECT_EQ(out.T.data(), T);
      EXPECT_EQ(out.T_p.data(), Tp);
      EXPECT_EQ(out.N.data(), N);
      const CableTensions fresh = cable_tensions(S, F, kLimits, method);
      EXPECT_EQ(out.T, fresh.T);
      EXPECT_EQ(out.lambda, fresh.lambda);
      EXPECT_EQ(out.feasible, fresh.feasible);
    }
  }
}

TEST(CableTension, OtherSizesIncludingTheHeapPath) {
  std::mt19937 rng(17);
  std::normal_distribution<double> d(0.0, 1.0);
  for (int n : {1, 2, 6, 8}) {
    for (int trial = 0; trial < 20; ++trial) {
      MatrixXd S(n, n + 1);
      for (Eigen::Index j = 0; j < S.cols(); ++j)
        for (Eigen::Index i = 0; i < n; ++i) S(i, j) = d(rng);
      VectorXd F(n);
      for (Eigen::Index i = 0; i < n; ++i) F[i] = 0.3 * d(rng);
      const VectorXd N_oracle = cofactor_kernel(S);
      for (TensionMethod method : kMethods) {
        const CableTensions c = cable_tensions(S, F, kLimits, method);
        EXPECT_LT((S * c.T - F).cwiseAbs().maxCoeff(), 1e-10) << "n = " << n;
        EXPECT_NEAR(c.N.norm(), 1.0, 1e-14);
        EXPECT_LT((S * c.N).cwiseAbs().maxCoeff(), 1e-12);
        EXPECT_LT((c.N - N_oracle).cwiseAbs().maxCoeff(), 1e-9) << "n = " << n;
        EXPECT_LT((c.T_p - normal_equation_solution(S, F)).cwiseAbs().maxCoeff(), 1e-9);
        if (method == TensionMethod::max_margin) {
          const std::vector<double> grid = lambda_grid(c.lambda - 30, c.lambda + 30, 60001);
          double best = -std::numeric_limits<double>::infinity();
          for (double l : grid) best = std::max(best, margin_of(c.T_p + l * c.N, kLimits));
          EXPECT_GE(c.margin, best - 1e-12) << "n = " << n;
        }
      }
    }
  }
}

}  // namespace test_cable_tension
}  // namespace flexlab
