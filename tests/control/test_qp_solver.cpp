// The dense QP solver (control/qp_solver.h) against independent checks: the KKT
// conditions, brute-force enumeration of active sets on small problems, constructed
// solutions (z*, λ* chosen first, f and b made to fit), Farkas-infeasible problems,
// closed forms (−H⁻¹f, clamping), warm starts against cold solves, and input checks.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "control/matrix_checks.h"
#include "control/qp_solver.h"

#include "lti_fixtures.h"

namespace flexlab {
namespace test_qp_solver {

using test::expect_invalid;

using Eigen::MatrixXd;
using Eigen::VectorXd;

MatrixXd gaussian(Eigen::Index r, Eigen::Index c, std::mt19937& rng) {
  std::normal_distribution<double> d(0.0, 1.0);
  MatrixXd M(r, c);
  for (Eigen::Index j = 0; j < c; ++j)
    for (Eigen::Index i = 0; i < r; ++i) M(i, j) = d(rng);
  return M;
}

VectorXd gaussian(Eigen::Index n, std::mt19937& rng) { return gaussian(n, 1, rng); }

double uniform(double lo, double hi, std::mt19937& rng) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

// Symmetric positive definite, eigenvalues log-spaced over [1, cond], random eigenvectors.
MatrixXd spd(Eigen::Index n, double cond, std::mt19937& rng) {
  const Eigen::HouseholderQR<MatrixXd> qr(gaussian(n, n, rng));
  const MatrixXd Q = qr.householderQ() * MatrixXd::Identity(n, n);
  VectorXd ev(n);
  for (Eigen::Index i = 0; i < n; ++i)
    ev[i] = n == 1 ? 1.0 : std::pow(cond, static_cast<double>(i) / static_cast<double>(n - 1));
  MatrixXd H = Q * ev.asDiagonal() * Q.transpose();
  return 0.5 * (H + H.transpose());
}

struct Problem {
  MatrixXd H, A_eq, A_in;
  VectorXd f, b_eq, b_in;
};

double cost(const Problem& p, const VectorXd& z) { return 0.5 * z.dot(p.H * z) + p.f.dot(z); }

// The size of the terms of a_iᵀz − b_i, row by row: |a_i|ᵀ(|z| + |z_u|) + |b_i|, with
// z_u = −H⁻¹f the unconstrained minimiser. A computed z carries rounding relative to the
// terms it is computed from (z_u and the constraint correction), not only to |z|: an
// optimum at z ≈ 0 pressed there by a large f is only known to ε·|z_u|.
VectorXd term_size(const MatrixXd& A, const VectorXd& b, const Problem& p, const VectorXd& z) {
  const VectorXd zu = p.H.llt().solve(p.f);
  return A.cwiseAbs() * (z.cwiseAbs() + zu.cwiseAbs()) + b.cwiseAbs();
}

// The KKT conditions at `r`, each relative to the magnitudes of its own terms.
void expect_kkt(const Problem& p, const QpResult& r, double tol = 1e-8) {
  ASSERT_EQ(r.status, QpStatus::optimal) << r.message;
  ASSERT_EQ(r.z.size(), p.H.rows());
  ASSERT_EQ(r.lambda_eq.size(), p.A_eq.rows());
  ASSERT_EQ(r.lambda_in.size(), p.A_in.rows());
  const VectorXd& z = r.z;
  const VectorXd stat = p.H * z + p.f + p.A_eq.transpose() * r.lambda_eq + p.A_in.transpose() * r.lambda_in;
  const VectorXd mag = p.H.cwiseAbs() * z.cwiseAbs() + p.f.cwiseAbs() +
                       p.A_eq.transpose().cwiseAbs() * r.lambda_eq.cwiseAbs() +
                       p.A_in.transpose().cwiseAbs() * r.lambda_in.cwiseAbs();
  EXPECT_LE(stat.cwiseAbs().maxCoeff(), tol * mag.maxCoeff()) << "stationarity";
  if (p.A_eq.rows() > 0) {
    const VectorXd res = p.A_eq * z - p.b_eq;
    const VectorXd m = term_size(p.A_eq, p.b_eq, p, z);
    for (Eigen::Index i = 0; i < res.size(); ++i)
      EXPECT_LE(std::abs(res[i]), tol * m[i] + 1e-300) << "equality " << i;
  }
  std::set<int> active(r.active.begin(), r.active.end());
  EXPECT_EQ(active.size(), r.active.size()) << "duplicate in active";
  const VectorXd m_in = term_size(p.A_in, p.b_in, p, z);
  for (Eigen::Index i = 0; i < p.A_in.rows(); ++i) {
    const double s = p.A_in.row(i).dot(z) - p.b_in[i];
    const double m = m_in[i];
    EXPECT_LE(s, tol * m) << "inequality " << i;
    EXPECT_GE(r.lambda_in[i], 0.0) << "inequality " << i;
    EXPECT_LE(std::abs(r.lambda_in[i] * s), tol * r.lambda_in[i] * m + 1e-300)
        << "complementarity " << i;
    if (!active.count(static_cast<int>(i))) {
      EXPECT_EQ(r.lambda_in[i], 0.0) << "off the active set " << i;
    }
  }
  for (int i : r.active) {
    EXPECT_GE(i, 0);
    EXPECT_LT(i, p.A_in.rows());
  }
}

QpResult solve_cold(const Problem& p) {
  return solve_qp(p.H, p.f, p.A_eq, p.b_eq, p.A_in, p.b_in);
}

// A problem with a known solution: z*, the active rows and λ* ≥ 0 are chosen first,
// then b (active rows tight, the others slack) and f = −Hz* − A_eqᵀλ_eq − A_inᵀλ_in.
// `zero_multipliers` of the active rows get λ = 0 (tight but not binding); the
// first `duplicates` active rows are repeated (same b); `dependent_eq` appends an
// equality that is a combination of the others (consistent).
struct Constructed {
  Problem p;
  VectorXd z_star;
};

Constructed constructed(int n, int m_eq, int m_in, int n_active, int zero_multipliers,
                        int duplicates, bool dependent_eq, double cond, unsigned seed) {
  std::mt19937 rng(seed);
  Constructed c;
  Problem& p = c.p;
  p.H = spd(n, cond, rng);
  c.z_star = gaussian(n, rng);
  p.A_eq = gaussian(m_eq, n, rng);
  VectorXd lambda_eq = gaussian(m_eq, rng);
  if (dependent_eq && m_eq >= 2) {
    p.A_eq.conservativeResize(m_eq + 1, n);
    p.A_eq.row(m_eq) = 2.0 * p.A_eq.row(0) - 0.5 * p.A_eq.row(1);
    lambda_eq.conservativeResize(m_eq + 1);
    lambda_eq[m_eq] = 0;
  }
  p.b_eq = p.A_eq * c.z_star;
  MatrixXd A = gaussian(m_in, n, rng);
  VectorXd lambda = VectorXd::Zero(m_in), b(m_in);
  for (int i = 0; i < m_in; ++i) {
    if (i < n_active) {
      b[i] = A.row(i).dot(c.z_star);
      lambda[i] = i < zero_multipliers ? 0.0 : uniform(0.1, 2.0, rng);
    } else {
      b[i] = A.row(i).dot(c.z_star) + uniform(0.05, 1.0, rng) * A.row(i).norm();
    }
  }
  // Duplicates of the first active rows, then shuffle the rows.
  const int m = m_in + duplicates;
  MatrixXd Ad(m, n);
  VectorXd bd(m), ld(m);
  Ad.topRows(m_in) = A;
  bd.head(m_in) = b;
  ld.head(m_in) = lambda;
  for (int k = 0; k < duplicates; ++k) {
    Ad.row(m_in + k) = A.row(k % std::max(n_active, 1));
    bd[m_in + k] = b[k % std::max(n_active, 1)];
    ld[m_in + k] = 0;
  }
  std::vector<int> perm(static_cast<std::size_t>(m));
  for (int i = 0; i < m; ++i) perm[static_cast<std::size_t>(i)] = i;
  std::shuffle(perm.begin(), perm.end(), rng);
  p.A_in.resize(m, n);
  p.b_in.resize(m);
  VectorXd lambda_in(m);
  for (int i = 0; i < m; ++i) {
    p.A_in.row(i) = Ad.row(perm[static_cast<std::size_t>(i)]);
    p.b_in[i] = bd[perm[static_cast<std::size_t>(i)]];
    lambda_in[i] = ld[perm[static_cast<std::size_t>(i)]];
  }
  p.f = -p.H * c.z_star - p.A_eq.transpose() * lambda_eq - p.A_in.transpose() * lambda_in;
  return c;
}

// ---------------------------------------------------------------------------------------
// 1. KKT conditions on random and constructed problems.

TEST(QpKkt, ConstructedProblemsSolveToTheirKnownSolution) {
  struct Case {
    int n, m_eq, m_in, n_active, zero_mult, duplicates;
    bool dependent_eq;
    double cond;
  };
  const std::vector<Case> cases = {
      {5, 0, 8, 2, 0, 0, false, 1e2},    {5, 1, 10, 3, 1, 2, false, 1e3},
      {10, 2, 20, 6, 2, 3, true, 1e4},   {20, 3, 40, 12, 4, 5, false, 1e4},
      {30, 0, 60, 20, 5, 6, false, 1e5}, {40, 5, 80, 30, 10, 8, true, 1e6},
      {60, 4, 120, 45, 10, 10, false, 1e4},
      // More active rows than variables: a degenerate vertex with redundant rows.
      {8, 0, 20, 12, 4, 4, false, 1e3},  {12, 2, 30, 16, 6, 3, true, 1e3},
  };
  int k = 0;
  for (const Case& cs : cases)
    for (unsigned seed = 1; seed <= 4; ++seed, ++k) {
      SCOPED_TRACE("case " + std::to_string(k) + " n=" + std::to_string(cs.n));
      const Constructed c = constructed(cs.n, cs.m_eq, cs.m_in, cs.n_active, cs.zero_mult,
                                        cs.duplicates, cs.dependent_eq, cs.cond, 100 * seed + k);
      const QpResult r = solve_cold(c.p);
      expect_kkt(c.p, r);
      EXPECT_LE((r.z - c.z_star).norm(), 1e-7 * (1 + c.z_star.norm()));
    }
}

TEST(QpKkt, RandomFeasibleProblemsSatisfyKkt) {
  // Random data, feasible by construction at a random point z0 (b ≥ A z0); optimum unknown.
  for (unsigned seed = 1; seed <= 40; ++seed) {
    std::mt19937 rng(seed);
    const int n = 5 + static_cast<int>(seed * 7 % 56);
    const int m_eq = static_cast<int>(seed % 4), m_in = n + static_cast<int>(seed * 13 % (2 * n));
    Problem p;
    p.H = spd(n, std::pow(10.0, 1 + seed % 6), rng);
    p.f = 10 * gaussian(n, rng);
    const VectorXd z0 = gaussian(n, rng);
    p.A_eq = gaussian(m_eq, n, rng);
    p.b_eq = p.A_eq * z0;
    p.A_in = gaussian(m_in, n, rng);
    p.b_in = p.A_in * z0;
    for (int i = 0; i < m_in; ++i) p.b_in[i] += uniform(0.0, 1.0, rng);
    if (seed % 3 == 0) {  // duplicated rows with the same and with a larger bound
      p.A_in.row(1) = p.A_in.row(0);
      p.b_in[1] = p.b_in[0];
      p.A_in.row(3) = p.A_in.row(2);
      p.b_in[3] = p.b_in[2] + 0.1;
    }
    SCOPED_TRACE("seed " + std::to_string(seed) + " n=" + std::to_string(n));
    const QpResult r = solve_cold(p);
    expect_kkt(p, r);
    EXPECT_GT(r.active.size(), 0u);  // the random f pushes against the constraints
  }
}

TEST(QpKkt, DependentConsistentEqualitiesAreSolved) {
  // x0 + x1 = 1 stated three times (scaled), x2 − x0 = 0.5, and x ≤ 0.8.
  Problem p;
  p.H = MatrixXd::Identity(3, 3);
  p.f = (VectorXd(3) << -3, 1, -2).finished();
  p.A_eq = (MatrixXd(4, 3) << 1, 1, 0, 2, 2, 0, -1, 0, 1, -0.5, -0.5, 0).finished();
  p.b_eq = (VectorXd(4) << 1, 2, 0.5, -0.5).finished();
  p.A_in = MatrixXd::Identity(3, 3);
  p.b_in = VectorXd::Constant(3, 0.8);
  QpSolver s(p.H, p.A_eq, p.A_in);
  EXPECT_EQ(s.dependent_equalities(), (std::vector<int>{1, 3}));
  QpResult r;
  s.solve(p.f, p.b_eq, p.b_in, {}, r);
  expect_kkt(p, r, 1e-12);
  EXPECT_EQ(r.lambda_eq[1], 0.0);
  EXPECT_EQ(r.lambda_eq[3], 0.0);
}

TEST(QpKkt, FeasibleSetThatIsASinglePointIsFound) {
  // 4n rows through z0 in random directions: their cone spans everything, so the
  // feasible set is {z0} and far more than n rows are active with mixed row scales.
  for (unsigned seed = 1; seed <= 10; ++seed) {
    std::mt19937 rng(seed);
    const int n = 4 + static_cast<int>(seed * 3 % 20);
    Problem p;
    p.H = spd(n, 1e4, rng);
    p.f = 100 * gaussian(n, rng);
    const VectorXd z0 = gaussian(n, rng);
    p.A_eq.resize(0, n);
    p.b_eq.resize(0);
    p.A_in = gaussian(4 * n, n, rng);
    for (int i = 0; i < 4 * n; ++i) p.A_in.row(i) *= std::pow(10.0, uniform(-3, 3, rng));
    p.b_in = p.A_in * z0;
    SCOPED_TRACE("seed " + std::to_string(seed));
    const QpResult r = solve_cold(p);
    expect_kkt(p, r);
    EXPECT_LE((r.z - z0).norm(), 1e-8 * z0.norm());
    EXPECT_GE(static_cast<int>(r.active.size()), std::min(n, 4 * n));
  }
}

TEST(QpKkt, IllConditionedVertexWithImpliedRowsIsNotCalledInfeasible) {
  // a1 = (s, 1+c), a2 = (−s, −c) meet at z* = (1, 1) at an angle ~1/s; a3 = a1 + a2 and
  // a4 = −a3 with b3 = b1 + b2, b4 = −b3 are implied there, so {z*} is the feasible set.
  // Rounding in z* grows like ε·s and makes a3 or a4 look violated although they are
  // combinations of the working set's rows with a zero margin: they must be passed
  // over, not turned into a (false) infeasibility certificate.
  for (double sc : {1e4, 1e6, 1e8, 1e10})
    for (double c : {0.0, 0.3, 0.7})
      for (int corner = 0; corner < 4; ++corner)
        for (bool warm : {false, true}) {
          Problem p;
          p.H = MatrixXd::Identity(2, 2);
          p.A_eq.resize(0, 2);
          p.b_eq.resize(0);
          p.A_in = (MatrixXd(4, 2) << sc, 1 + c, -sc, -c, 0, 1, 0, -1).finished();
          const VectorXd z_star = VectorXd::Ones(2);
          p.b_in = p.A_in * z_star;
          p.b_in[2] = p.b_in[0] + p.b_in[1];
          p.b_in[3] = -p.b_in[2];
          p.f = -(VectorXd(2) << (corner & 1 ? 3 : -2), (corner & 2 ? 4 : -3)).finished();
          QpSolver solver(p.H, p.A_eq, p.A_in);
          QpResult r;
          solver.solve(p.f, p.b_eq, p.b_in, warm ? std::vector<int>{0, 1} : std::vector<int>{}, r);
          SCOPED_TRACE("s " + num(sc) + " c " + num(c) + " corner " + std::to_string(corner));
          ASSERT_EQ(r.status, QpStatus::optimal) << r.message;
          EXPECT_LE((r.z - z_star).norm(), 1e-15 * sc);
        }
}

// ---------------------------------------------------------------------------------------
// 2. Brute force: every subset of the inequalities as equalities.

struct BruteForce {
  bool feasible = false;
  VectorXd z;
  double cost = std::numeric_limits<double>::infinity();
};

BruteForce brute_force(const Problem& p) {
  const Eigen::Index n = p.H.rows(), me = p.A_eq.rows(), mi = p.A_in.rows();
  BruteForce best;
  for (unsigned mask = 0; mask < (1u << mi); ++mask) {
    std::vector<Eigen::Index> S;
    for (Eigen::Index i = 0; i < mi; ++i)
      if (mask & (1u << i)) S.push_back(i);
    const Eigen::Index q = me + static_cast<Eigen::Index>(S.size());
    if (q > n) continue;
    MatrixXd A(q, n);
    VectorXd b(q);
    A.topRows(me) = p.A_eq;
    b.head(me) = p.b_eq;
    for (std::size_t k = 0; k < S.size(); ++k) {
      A.row(me + static_cast<Eigen::Index>(k)) = p.A_in.row(S[k]);
      b[me + static_cast<Eigen::Index>(k)] = p.b_in[S[k]];
    }
    if (q > 0 && Eigen::FullPivLU<MatrixXd>(A).rank() < q) continue;  // not independent
    MatrixXd K = MatrixXd::Zero(n + q, n + q);
    K.topLeftCorner(n, n) = p.H;
    K.topRightCorner(n, q) = A.transpose();
    K.bottomLeftCorner(q, n) = A;
    VectorXd rhs(n + q);
    rhs << -p.f, b;
    const Eigen::FullPivLU<MatrixXd> lu(K);
    VectorXd x = lu.solve(rhs);
    for (int refine = 0; refine < 3; ++refine) x += lu.solve(rhs - K * x);
    const VectorXd z = x.head(n), lambda = x.tail(q);
    bool ok = true;
    for (std::size_t k = 0; k < S.size(); ++k) ok = ok && lambda[me + static_cast<Eigen::Index>(k)] >= -1e-10;
    const VectorXd m = term_size(p.A_in, p.b_in, p, z);
    for (Eigen::Index i = 0; i < mi; ++i) ok = ok && p.A_in.row(i).dot(z) - p.b_in[i] <= 1e-10 * m[i];
    if (!ok) continue;
    const double c = cost(p, z);
    if (!best.feasible || c < best.cost) best = {true, z, c};
  }
  return best;
}

TEST(QpBruteForce, SmallProblemsMatchEnumerationOfActiveSets) {
  int optimal = 0, infeasible = 0;
  for (unsigned seed = 1; seed <= 600; ++seed) {
    std::mt19937 rng(seed);
    const int n = 1 + static_cast<int>(seed % 4);
    const int m_in = 1 + static_cast<int>(seed * 5 % 6);
    const int m_eq = seed % 5 == 0 ? 1 : 0;
    Problem p;
    p.H = spd(n, std::pow(10.0, seed % 4), rng);
    p.f = 3 * gaussian(n, rng);
    p.A_eq = gaussian(m_eq, n, rng);
    p.b_eq = gaussian(m_eq, rng);
    if (seed % 7 == 0) {  // integer data: degenerate vertices, duplicate and opposite rows
      std::uniform_int_distribution<int> k(-2, 2);
      p.A_in.resize(m_in, n);
      p.b_in.resize(m_in);
      for (int i = 0; i < m_in; ++i) {
        for (int j = 0; j < n; ++j) p.A_in(i, j) = k(rng);
        p.b_in[i] = k(rng);
      }
    } else {
      p.A_in = gaussian(m_in, n, rng);
      p.b_in = gaussian(m_in, rng) - 0.3 * VectorXd::Ones(m_in);
    }
    SCOPED_TRACE("seed " + std::to_string(seed));
    const BruteForce bf = brute_force(p);
    const QpResult r = solve_cold(p);
    if (!bf.feasible) {
      EXPECT_EQ(r.status, QpStatus::infeasible);
      ++infeasible;
      continue;
    }
    ++optimal;
    ASSERT_EQ(r.status, QpStatus::optimal) << r.message;
    EXPECT_LE((r.z - bf.z).norm(), 1e-9 * (1 + bf.z.norm()));
    EXPECT_LE(std::abs(cost(p, r.z) - bf.cost), 1e-9 * (1 + std::abs(bf.cost)));
    expect_kkt(p, r);
  }
  EXPECT_GT(optimal, 300);    // both outcomes are exercised
  EXPECT_GT(infeasible, 20);
}

// ---------------------------------------------------------------------------------------
// 3. Infeasible problems.

void expect_infeasible(const Problem& p, const std::string& mentions = "") {
  const QpResult r = solve_cold(p);
  EXPECT_EQ(r.status, QpStatus::infeasible) << to_string(r.status);
  EXPECT_FALSE(r.message.empty());
  if (!mentions.empty()) {
    EXPECT_NE(r.message.find(mentions), std::string::npos) << r.message;
  }
}

TEST(QpInfeasible, ContradictoryBoundsOnOneVariable) {
  Problem p;  // x ≤ 0 and x ≥ 1
  p.H = MatrixXd::Constant(1, 1, 2.0);
  p.A_in = (MatrixXd(2, 1) << 1, -1).finished();
  p.b_in = (VectorXd(2) << 0, -1).finished();
  p.b_eq.resize(0);
  p.A_eq.resize(0, 1);
  for (double f : {-5.0, -1.0, 0.0, 1.0, 5.0}) {
    p.f = VectorXd::Constant(1, f);
    expect_infeasible(p, "cannot be satisfied together with inequality");
  }
}

TEST(QpInfeasible, ContradictoryBoxInManyVariables) {
  std::mt19937 rng(5);
  const int n = 10;
  Problem p;
  p.H = spd(n, 1e3, rng);
  p.f = gaussian(n, rng);
  p.A_eq.resize(0, n);
  p.b_eq.resize(0);
  p.A_in.resize(2 * n, n);
  p.A_in << MatrixXd::Identity(n, n), -MatrixXd::Identity(n, n);
  p.b_in = VectorXd::Ones(2 * n);  // −1 ≤ x ≤ 1 …
  p.b_in[n + 6] = -1.5;            // … but x6 ≥ 1.5
  expect_infeasible(p, "inequality 6");
}

TEST(QpInfeasible, EqualityAgainstInequalities) {
  Problem p;  // x0 + x1 = 3, x0 ≤ 1, x1 ≤ 1
  p.H = MatrixXd::Identity(2, 2);
  p.f = VectorXd::Zero(2);
  p.A_eq = (MatrixXd(1, 2) << 1, 1).finished();
  p.b_eq = VectorXd::Constant(1, 3);
  p.A_in = MatrixXd::Identity(2, 2);
  p.b_in = VectorXd::Ones(2);
  expect_infeasible(p, "equality 0");
  p.b_eq[0] = 2;  // exactly at the corner: feasible
  const QpResult r = solve_cold(p);
  expect_kkt(p, r);
  EXPECT_NEAR(r.z[0], 1, 1e-12);
}

TEST(QpInfeasible, InconsistentEqualities) {
  Problem p;  // x0 + x1 = 1 and 2x0 + 2x1 = 3 (dependent rows, inconsistent)
  p.H = MatrixXd::Identity(3, 3);
  p.f = VectorXd::Ones(3);
  p.A_eq = (MatrixXd(2, 3) << 1, 1, 0, 2, 2, 0).finished();
  p.b_eq = (VectorXd(2) << 1, 3).finished();
  p.A_in.resize(0, 3);
  p.b_in.resize(0);
  expect_infeasible(p, "equality 1 is inconsistent");
  // More equalities than variables, inconsistent.
  std::mt19937 rng(3);
  p.A_eq = gaussian(4, 3, rng);
  p.b_eq = gaussian(4, rng);
  expect_infeasible(p, "equality 3");
  // A zero inequality row with a negative bound: 0 ≤ −1.
  p.A_eq.resize(0, 3);
  p.b_eq.resize(0);
  p.A_in = MatrixXd::Zero(1, 3);
  p.b_in = VectorXd::Constant(1, -1);
  expect_infeasible(p, "zero row");
}

TEST(QpInfeasible, RandomProblemsWithAFarkasCertificate) {
  // Rows a_1…a_k with Σ w_i a_i = 0 (w > 0) and Σ w_i b_i < 0: no z satisfies them
  // (0 = Σ w_i a_iᵀz ≤ Σ w_i b_i < 0), mixed in with feasible-looking random rows.
  for (unsigned seed = 1; seed <= 30; ++seed) {
    std::mt19937 rng(seed);
    const int n = 3 + static_cast<int>(seed % 25), k = 2 + static_cast<int>(seed % 5);
    const int m_other = n + static_cast<int>(seed % 10);
    Problem p;
    p.H = spd(n, 1e3, rng);
    p.f = gaussian(n, rng);
    p.A_eq = gaussian(static_cast<int>(seed % 3), n, rng);
    p.b_eq = gaussian(p.A_eq.rows(), rng);
    MatrixXd C = gaussian(k, n, rng);
    VectorXd w(k), bc(k);
    for (int i = 0; i < k; ++i) w[i] = uniform(0.5, 2.0, rng);
    C.row(k - 1) = -(w.head(k - 1).transpose() * C.topRows(k - 1)) / w[k - 1];
    bc = gaussian(k, rng);
    bc[k - 1] -= (w.dot(bc) + uniform(0.01, 1.0, rng)) / w[k - 1];  // Σ w b < 0
    ASSERT_LT(w.dot(bc), 0);
    p.A_in.resize(k + m_other, n);
    p.b_in.resize(k + m_other);
    p.A_in.topRows(k) = C;
    p.b_in.head(k) = bc;
    p.A_in.bottomRows(m_other) = gaussian(m_other, n, rng);
    p.b_in.tail(m_other) = VectorXd::Ones(m_other) + gaussian(m_other, rng).cwiseAbs();
    // Shuffle the rows so the certificate is not at the front.
    Eigen::PermutationMatrix<Eigen::Dynamic> P(k + m_other);
    P.setIdentity();
    std::shuffle(P.indices().data(), P.indices().data() + P.indices().size(), rng);
    p.A_in = P * p.A_in;
    p.b_in = P * p.b_in;
    SCOPED_TRACE("seed " + std::to_string(seed));
    expect_infeasible(p, "inequality");
  }
}

TEST(QpInfeasible, NearlyParallelRowsMetOnlyFarAwayAreReportedAsSuch) {
  // x ≤ 1 and x + εy ≥ 2: both hold only at y ≥ 1/ε. With |y| ≤ 10 the problem is
  // infeasible; without that bound the optimum is at y ≈ 1/ε, beyond 1e6 times the
  // problem's size for ε = 1e-8 — reported infeasible, saying why (a documented limit);
  // for ε = 1e-3 it is found.
  Problem p;
  p.H = MatrixXd::Identity(2, 2);
  p.f = VectorXd::Zero(2);
  p.A_eq.resize(0, 2);
  p.b_eq.resize(0);
  for (double eps : {1e-8, 1e-3}) {
    p.A_in = (MatrixXd(4, 2) << 1, 0, -1, -eps, 0, 1, 0, -1).finished();
    p.b_in = (VectorXd(4) << 1, -2, 10, 10).finished();
    SCOPED_TRACE("eps " + num(eps));
    if (eps < 1e-3) {
      expect_infeasible(p, "inequality");
    } else {
      expect_infeasible(p, "cannot be satisfied together with");
    }
    p.A_in.conservativeResize(2, Eigen::NoChange);
    p.b_in.conservativeResize(2);
    const QpResult r = solve_cold(p);
    if (eps < 1e-3) {
      EXPECT_EQ(r.status, QpStatus::infeasible);
      EXPECT_NE(r.message.find("beyond"), std::string::npos) << r.message;
    } else {
      expect_kkt(p, r);
      EXPECT_NEAR(r.z[1], 1 / eps, 1e-6 / eps);
    }
  }
}

// ---------------------------------------------------------------------------------------
// 4. Warm start.

TEST(QpWarmStart, PerturbedProblemWarmEqualsColdInNoMoreIterations) {
  for (unsigned seed = 1; seed <= 12; ++seed) {
    const int n = 10 + 4 * static_cast<int>(seed);
    Constructed c = constructed(n, static_cast<int>(seed % 3), 2 * n, n / 2, 2, 2, false, 1e4, seed);
    Problem& p = c.p;
    QpSolver warm(p.H, p.A_eq, p.A_in), cold(p.H, p.A_eq, p.A_in);
    QpResult rw, rc;
    warm.solve(p.f, p.b_eq, p.b_in, {}, rw);
    ASSERT_EQ(rw.status, QpStatus::optimal);
    std::mt19937 rng(seed + 1000);
    int one_solve = 0;
    for (int step = 0; step < 20; ++step) {
      p.f += p.H * (1e-4 * gaussian(n, rng));  // moves the unconstrained optimum by ~1e-4
      p.b_in += 1e-4 * gaussian(p.b_in.size(), rng).cwiseAbs();
      const std::vector<int> previous = rw.active;
      warm.solve(p.f, p.b_eq, p.b_in, previous, rw);
      cold.solve(p.f, p.b_eq, p.b_in, {}, rc);
      SCOPED_TRACE("seed " + std::to_string(seed) + " step " + std::to_string(step));
      expect_kkt(p, rw);
      ASSERT_EQ(rc.status, QpStatus::optimal);
      EXPECT_LE((rw.z - rc.z).norm(), 1e-9 * (1 + rc.z.norm()));
      EXPECT_LE(rw.iterations, rc.iterations);
      one_solve += rw.iterations == 1;
    }
    EXPECT_GT(one_solve, 5) << "seed " << seed;  // small changes usually keep the active set
  }
}

TEST(QpWarmStart, GarbageWarmSetsGiveTheColdAnswer) {
  const Constructed c = constructed(15, 2, 40, 9, 2, 4, true, 1e4, 77);
  Problem p = c.p;
  // Add |x0| ≤ 5 as two rows: together as equalities they contradict (x0 = 5 and −5).
  const Eigen::Index m = p.A_in.rows();
  p.A_in.conservativeResize(m + 2, Eigen::NoChange);
  p.b_in.conservativeResize(m + 2);
  p.A_in.row(m).setZero();
  p.A_in(m, 0) = 1;
  p.A_in.row(m + 1).setZero();
  p.A_in(m + 1, 0) = -1;
  p.b_in[m] = p.b_in[m + 1] = 5;
  const QpResult cold = solve_cold(p);
  expect_kkt(p, cold);
  const int mi = static_cast<int>(p.A_in.rows());
  std::vector<int> all(static_cast<std::size_t>(mi)), reversed, duplicates;
  for (int i = 0; i < mi; ++i) all[static_cast<std::size_t>(i)] = i;
  reversed.assign(all.rbegin(), all.rend());
  for (int i = 0; i < mi; ++i) duplicates.insert(duplicates.end(), {i % 5, i % 5, mi - 1});
  std::vector<int> complement;
  for (int i = 0; i < mi; ++i)
    if (std::find(cold.active.begin(), cold.active.end(), i) == cold.active.end()) complement.push_back(i);
  const std::vector<std::vector<int>> garbage = {
      all, reversed, duplicates, complement, {mi - 2, mi - 1}, {mi - 1, mi - 2, mi - 1}, cold.active};
  QpSolver s(p.H, p.A_eq, p.A_in);
  for (std::size_t k = 0; k < garbage.size(); ++k) {
    SCOPED_TRACE("warm set " + std::to_string(k));
    QpResult r;
    s.solve(p.f, p.b_eq, p.b_in, garbage[k], r);
    expect_kkt(p, r);
    EXPECT_LE((r.z - cold.z).norm(), 1e-9 * (1 + cold.z.norm()));
  }
  // Out-of-range indices are a caller error, named; the solver is usable afterwards.
  QpResult r;
  for (const std::vector<int>& bad : {std::vector<int>{0, mi}, std::vector<int>{-1}}) {
    try {
      s.solve(p.f, p.b_eq, p.b_in, bad, r);
      ADD_FAILURE() << "no exception";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("warm_active"), std::string::npos) << e.what();
    }
  }
  s.solve(p.f, p.b_eq, p.b_in, cold.active, r);
  expect_kkt(p, r);
  EXPECT_EQ(r.iterations, 1);  // the optimal set: one KKT solve
  EXPECT_LE((r.z - cold.z).norm(), 1e-9 * (1 + cold.z.norm()));
}

TEST(QpWarmStart, RefactorisationDuringWarmStartsChangesNothing) {
  // Refactorising the kept working set at every warm solve (refactor_after_updates = 1)
  // against never within the run (the default limit is far): the same answers, and a
  // refactorised warm start still needs no more iterations than a cold one.
  Constructed c = constructed(25, 3, 60, 14, 2, 2, true, 1e5, 31);
  Problem& p = c.p;
  QpOptions often;
  often.refactor_after_updates = 1;
  QpSolver a(p.H, p.A_eq, p.A_in, often), b(p.H, p.A_eq, p.A_in);
  QpResult ra, rb, rc;
  a.solve(p.f, p.b_eq, p.b_in, {}, ra);
  b.solve(p.f, p.b_eq, p.b_in, {}, rb);
  std::mt19937 rng(4);
  for (int step = 0; step < 30; ++step) {
    p.f += p.H * (1e-3 * gaussian(p.f.size(), rng));
    const std::vector<int> wa = ra.active, wb = rb.active;
    a.solve(p.f, p.b_eq, p.b_in, wa, ra);
    b.solve(p.f, p.b_eq, p.b_in, wb, rb);
    rc = solve_cold(p);
    SCOPED_TRACE("step " + std::to_string(step));
    expect_kkt(p, ra);
    expect_kkt(p, rb);
    EXPECT_LE((ra.z - rc.z).norm(), 1e-9 * (1 + rc.z.norm()));
    EXPECT_LE((rb.z - rc.z).norm(), 1e-9 * (1 + rc.z.norm()));
    EXPECT_LE(ra.iterations, rc.iterations);
    EXPECT_GE(ra.factor_updates, static_cast<int>(ra.active.size()) > 0 ? 1 : 0);  // rebuilt
  }
}

TEST(QpWarmStart, SolverRecoversAfterAnInfeasibleProblem) {
  Problem p;  // 0 ≤ x ≤ 1 in 2-D, then the box made empty, then feasible again
  p.H = MatrixXd::Identity(2, 2);
  p.f = (VectorXd(2) << -3, 2).finished();
  p.A_eq.resize(0, 2);
  p.b_eq.resize(0);
  p.A_in.resize(4, 2);
  p.A_in << MatrixXd::Identity(2, 2), -MatrixXd::Identity(2, 2);
  p.b_in = (VectorXd(4) << 1, 1, 0, 0).finished();
  QpSolver s(p.H, p.A_eq, p.A_in);
  QpResult r;
  s.solve(p.f, p.b_eq, p.b_in, {}, r);
  expect_kkt(p, r);
  EXPECT_NEAR(r.z[0], 1, 1e-14);
  EXPECT_NEAR(r.z[1], 0, 1e-14);
  const std::vector<int> previous = r.active;
  const VectorXd empty_box = (VectorXd(4) << 1, 1, -2, 0).finished();  // x0 ≥ 2 and x0 ≤ 1
  s.solve(p.f, p.b_eq, empty_box, previous, r);
  EXPECT_EQ(r.status, QpStatus::infeasible);
  EXPECT_FALSE(r.message.empty());
  s.solve(p.f, p.b_eq, p.b_in, r.active, r);  // warm from the failed solve's working set
  expect_kkt(p, r);
  EXPECT_TRUE(r.message.empty());
  EXPECT_NEAR(r.z[0], 1, 1e-14);
}

// The MPC shape: Δw over a horizon of N, bounds lo ≤ w_prev + cumsum(Δw) ≤ hi, a cost on
// a lightly damped output; a receding-horizon sequence warm-started from step to step.
TEST(QpWarmStart, MpcSequenceWarmMatchesColdAtEveryStep) {
  const int N = 30;
  std::mt19937 rng(11);
  MatrixXd L = MatrixXd::Zero(N, N);
  for (int i = 0; i < N; ++i) L.row(i).head(i + 1).setOnes();
  MatrixXd T = MatrixXd::Zero(N, N);  // impulse response of a lightly damped mode
  for (int i = 0; i < N; ++i)
    for (int j = 0; j <= i; ++j) T(i, j) = std::exp(-0.05 * (i - j)) * std::sin(0.4 * (i - j + 1));
  const MatrixXd Theta = T * L;
  const MatrixXd H = 2 * (Theta.transpose() * Theta + 1e-3 * MatrixXd::Identity(N, N));
  MatrixXd A_in(2 * N, N);
  A_in << L, -L;
  QpSolver warm(H, MatrixXd(), A_in), cold(H, MatrixXd(), A_in);
  QpResult rw, rc;
  double w_prev = 0;
  int total_warm = 0, total_cold = 0;
  for (int k = 0; k < 200; ++k) {
    const double ref = (k / 50) % 2 == 0 ? 4.0 : -4.0;
    const VectorXd e = T * VectorXd::Constant(N, w_prev) - VectorXd::Constant(N, ref);
    const VectorXd f = 2 * Theta.transpose() * e;
    VectorXd b(2 * N);
    b << VectorXd::Constant(N, 1.0 - w_prev), VectorXd::Constant(N, 1.0 + w_prev);
    warm.solve(f, VectorXd(), b, rw.active, rw);
    cold.solve(f, VectorXd(), b, {}, rc);
    SCOPED_TRACE("step " + std::to_string(k));
    const Problem p{H, MatrixXd::Zero(0, N), A_in, f, VectorXd(), b};
    expect_kkt(p, rw);
    ASSERT_EQ(rc.status, QpStatus::optimal);
    EXPECT_LE((rw.z - rc.z).norm(), 1e-9 * (1 + rc.z.norm()));
    total_warm += rw.iterations;
    total_cold += rc.iterations;
    w_prev += rw.z[0];
  }
  EXPECT_LT(total_warm, total_cold / 2);
}

// ---------------------------------------------------------------------------------------
// 5. Closed forms.

TEST(QpClosedForm, UnconstrainedEqualsMinusHInverseF) {
  std::mt19937 rng(21);
  const int n = 12;
  const MatrixXd H = spd(n, 1e5, rng);
  const VectorXd f = gaussian(n, rng);
  const VectorXd expected = -H.llt().solve(f);
  const QpResult r = solve_qp(H, f, MatrixXd(), VectorXd(), MatrixXd(), VectorXd());
  ASSERT_EQ(r.status, QpStatus::optimal);
  EXPECT_LE((r.z - expected).norm(), 1e-10 * expected.norm());
  EXPECT_TRUE(r.active.empty());
  // Inactive inequalities (|z_i| ≤ 2 max|z*|) change nothing.
  MatrixXd A(2 * n, n);
  A << MatrixXd::Identity(n, n), -MatrixXd::Identity(n, n);
  const VectorXd b = VectorXd::Constant(2 * n, 2 * expected.cwiseAbs().maxCoeff());
  const QpResult r2 = solve_qp(H, f, MatrixXd(), VectorXd(), A, b);
  ASSERT_EQ(r2.status, QpStatus::optimal);
  EXPECT_LE((r2.z - expected).norm(), 1e-10 * expected.norm());
  EXPECT_TRUE(r2.active.empty());
  EXPECT_EQ(r2.lambda_in.cwiseAbs().maxCoeff(), 0.0);
}

TEST(QpClosedForm, BoxConstrainedScalarIsClamping) {
  const double h = 2.5, lo = -0.75, hi = 1.5;
  const MatrixXd H = MatrixXd::Constant(1, 1, h);
  const MatrixXd A = (MatrixXd(2, 1) << 1, -1).finished();
  const VectorXd b = (VectorXd(2) << hi, -lo).finished();
  QpSolver s(H, MatrixXd(), A);
  QpResult r;
  for (double f = -10; f <= 10; f += 0.25) {
    s.solve(VectorXd::Constant(1, f), VectorXd(), b, r.active, r);
    ASSERT_EQ(r.status, QpStatus::optimal) << r.message;
    const double expected = std::clamp(-f / h, lo, hi);
    EXPECT_NEAR(r.z[0], expected, 1e-14) << "f=" << f;
    // Multipliers: h z + f + λ_hi − λ_lo = 0.
    EXPECT_NEAR(r.lambda_in[0], std::max(0.0, -(h * hi + f)), 1e-13) << "f=" << f;
    EXPECT_NEAR(r.lambda_in[1], std::max(0.0, h * lo + f), 1e-13) << "f=" << f;
  }
}

TEST(QpClosedForm, DiagonalHessianWithBoxIsComponentwiseClamping) {
  std::mt19937 rng(8);
  const int n = 20;
  VectorXd h(n), f = 5 * gaussian(n, rng), lo(n), hi(n);
  for (int i = 0; i < n; ++i) {
    h[i] = std::pow(10.0, uniform(-3, 3, rng));
    lo[i] = -uniform(0.1, 2, rng);
    hi[i] = uniform(0.1, 2, rng);
    f[i] *= h[i];
  }
  MatrixXd A(2 * n, n);
  A << MatrixXd::Identity(n, n), -MatrixXd::Identity(n, n);
  VectorXd b(2 * n);
  b << hi, -lo;
  const QpResult r = solve_qp(MatrixXd(h.asDiagonal()), f, MatrixXd(), VectorXd(), A, b);
  ASSERT_EQ(r.status, QpStatus::optimal);
  for (int i = 0; i < n; ++i) EXPECT_NEAR(r.z[i], std::clamp(-f[i] / h[i], lo[i], hi[i]), 1e-12);
}

// ---------------------------------------------------------------------------------------
// 6. Bad input.

TEST(QpBadInput, HessianMustBeSymmetricPositiveDefinite) {
  const MatrixXd A = MatrixXd::Identity(2, 2);
  const MatrixXd indefinite = (MatrixXd(2, 2) << 1, 0, 0, -1).finished();
  const MatrixXd singular = (MatrixXd(2, 2) << 1, 1, 1, 1).finished();
  const MatrixXd unsymmetric = (MatrixXd(2, 2) << 2, 1, 0, 2).finished();
  for (const MatrixXd& H : {indefinite, singular, unsymmetric, MatrixXd::Zero(2, 2).eval()})
    expect_invalid([&] { QpSolver s(H, MatrixXd(), A); }, "H must be positive definite");
  expect_invalid([&] { QpSolver s(MatrixXd::Identity(2, 3), MatrixXd(), A); }, "H must be square");
  expect_invalid([&] { QpSolver s(MatrixXd(), MatrixXd(), A); }, "H is empty");
  MatrixXd nan = MatrixXd::Identity(2, 2);
  nan(1, 0) = std::nan("");
  expect_invalid([&] { QpSolver s(nan, MatrixXd(), A); }, "H has a non-finite entry");
}

TEST(QpBadInput, ConstraintMatricesAreChecked) {
  const MatrixXd H = MatrixXd::Identity(3, 3);
  expect_invalid([&] { QpSolver s(H, MatrixXd::Ones(1, 2), MatrixXd()); }, "A_eq is 1x2, expected 1x3");
  expect_invalid([&] { QpSolver s(H, MatrixXd(), MatrixXd::Ones(4, 4)); }, "A_in is 4x4, expected 4x3");
  MatrixXd bad = MatrixXd::Ones(2, 3);
  bad(1, 2) = std::numeric_limits<double>::infinity();
  expect_invalid([&] { QpSolver s(H, bad, MatrixXd()); }, "A_eq has a non-finite entry");
  expect_invalid([&] { QpSolver s(H, MatrixXd(), bad); }, "A_in has a non-finite entry");
  QpOptions o;
  o.feasibility_tolerance = -1;
  expect_invalid([&] { QpSolver s(H, MatrixXd(), MatrixXd(), o); }, "feasibility_tolerance");
}

TEST(QpBadInput, RightHandSidesAreChecked) {
  const MatrixXd H = MatrixXd::Identity(3, 3);
  QpSolver s(H, MatrixXd::Ones(1, 3), MatrixXd::Ones(2, 3));
  EXPECT_EQ(s.num_variables(), 3);
  EXPECT_EQ(s.num_equalities(), 1);
  EXPECT_EQ(s.num_inequalities(), 2);
  QpResult r;
  const VectorXd f = VectorXd::Ones(3), be = VectorXd::Ones(1), bi = VectorXd::Ones(2);
  expect_invalid([&] { s.solve(VectorXd::Ones(2), be, bi, {}, r); }, "f has 2 entries, expected 3");
  expect_invalid([&] { s.solve(f, VectorXd::Ones(2), bi, {}, r); }, "b_eq has 2 entries, expected 1");
  expect_invalid([&] { s.solve(f, be, VectorXd::Ones(3), {}, r); }, "b_in has 3 entries, expected 2");
  VectorXd fn = f, ben = be, bin = bi;
  fn[1] = std::nan("");
  ben[0] = std::nan("");
  bin[1] = -std::numeric_limits<double>::infinity();
  expect_invalid([&] { s.solve(fn, be, bi, {}, r); }, "f has a non-finite entry");
  expect_invalid([&] { s.solve(f, ben, bi, {}, r); }, "b_eq has a non-finite entry");
  expect_invalid([&] { s.solve(f, be, bin, {}, r); }, "b_in has a non-finite entry");
  expect_invalid([&] { solve_qp(H, fn, MatrixXd(), VectorXd(), MatrixXd(), VectorXd()); }, "f has");
  s.solve(f, be, bi, {}, r);  // still usable
  EXPECT_EQ(r.status, QpStatus::optimal);
}

TEST(QpStatusNames, ToString) {
  EXPECT_STREQ(to_string(QpStatus::optimal), "optimal");
  EXPECT_STREQ(to_string(QpStatus::infeasible), "infeasible");
  EXPECT_STREQ(to_string(QpStatus::iteration_limit), "iteration_limit");
}

TEST(QpIterationLimit, ReportedWhenTooFewIterations) {
  const Constructed c = constructed(20, 0, 40, 10, 0, 0, false, 1e3, 9);
  QpOptions o;
  o.max_iterations = 3;
  QpSolver s(c.p.H, c.p.A_eq, c.p.A_in, o);
  QpResult r;
  s.solve(c.p.f, c.p.b_eq, c.p.b_in, {}, r);
  EXPECT_EQ(r.status, QpStatus::iteration_limit);
  EXPECT_NE(r.message.find("iteration limit"), std::string::npos) << r.message;
  EXPECT_LE(r.iterations, 3);
}

}  // namespace test_qp_solver
}  // namespace flexlab
