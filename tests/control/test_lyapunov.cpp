// Lyapunov and Stein equations against the Kronecker-product linear system
// (I⊗Aᵀ + Aᵀ⊗I) vec X = vec C  and  (Aᵀ⊗Aᵀ − I) vec X = vec C.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <stdexcept>
#include <string>

#include "control/lyapunov.h"
#include "lti_fixtures.h"

namespace flexlab {
namespace test_lyapunov {

using Eigen::MatrixXd;

MatrixXd kron(const MatrixXd& a, const MatrixXd& b) {
  MatrixXd k(a.rows() * b.rows(), a.cols() * b.cols());
  for (Eigen::Index i = 0; i < a.rows(); ++i)
    for (Eigen::Index j = 0; j < a.cols(); ++j)
      k.block(i * b.rows(), j * b.cols(), b.rows(), b.cols()) = a(i, j) * b;
  return k;
}

MatrixXd unvec(const Eigen::VectorXd& v, Eigen::Index n) {
  return Eigen::Map<const MatrixXd>(v.data(), n, n);
}

TEST(Lyapunov, ContinuousMatchesKroneckerSolve) {
  std::mt19937 rng(17);
  const Eigen::Index n = 6;
  MatrixXd A = test::randn(n, n, rng);
  A -= (A.eigenvalues().real().maxCoeff() + 0.5) * MatrixXd::Identity(n, n);  // stable
  const MatrixXd Cf = test::randn(n, n, rng), C = Cf + Cf.transpose();
  const MatrixXd I = MatrixXd::Identity(n, n);
  const MatrixXd Kr = kron(I, A.transpose()) + kron(A.transpose(), I);
  const MatrixXd Xref = unvec(Kr.partialPivLu().solve(Eigen::Map<const Eigen::VectorXd>(C.data(), n * n)), n);
  const MatrixXd X = solve_lyapunov(A, C);
  EXPECT_LT((X - Xref).norm(), 1e-11 * Xref.norm());
  EXPECT_LT((A.transpose() * X + X * A - C).norm(), 1e-12 * (2 * A.norm() * X.norm()));
}

TEST(Lyapunov, SteinMatchesKroneckerSolve) {
  std::mt19937 rng(23);
  const Eigen::Index n = 5;
  MatrixXd A = test::randn(n, n, rng);
  A *= 0.9 / A.eigenvalues().cwiseAbs().maxCoeff();
  const MatrixXd Cf = test::randn(n, n, rng), C = Cf + Cf.transpose();
  const MatrixXd Kr = kron(A.transpose(), A.transpose()) - MatrixXd::Identity(n * n, n * n);
  const MatrixXd Xref = unvec(Kr.partialPivLu().solve(Eigen::Map<const Eigen::VectorXd>(C.data(), n * n)), n);
  const MatrixXd X = solve_stein(A, C);
  EXPECT_LT((X - Xref).norm(), 1e-11 * Xref.norm());
}

TEST(Lyapunov, SingularEquationAndBadInputsThrow) {
  const MatrixXd A = (MatrixXd(2, 2) << 1, 0, 0, -1).finished();  // λ1 + λ2 = 0
  EXPECT_THROW(solve_lyapunov(A, MatrixXd::Identity(2, 2)), std::runtime_error);
  const MatrixXd Ad = (MatrixXd(2, 2) << 2, 0, 0, 0.5).finished();  // λ1 λ2 = 1
  EXPECT_THROW(solve_stein(Ad, MatrixXd::Identity(2, 2)), std::runtime_error);
  const MatrixXd S = -MatrixXd::Identity(2, 2);
  try {
    solve_lyapunov(S, (MatrixXd(2, 2) << 1, 2, 0, 1).finished());
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("C must be symmetric"), std::string::npos);
  }
  EXPECT_THROW(solve_lyapunov(S, MatrixXd::Identity(3, 3)), std::invalid_argument);
}

}  // namespace test_lyapunov
}  // namespace flexlab
