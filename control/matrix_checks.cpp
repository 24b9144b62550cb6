#include "control/matrix_checks.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace flexlab {

std::string num(double v, int digits) {
  std::ostringstream os;
  os.precision(digits);
  os << v;
  return os.str();
}

namespace {

std::string dims(const Eigen::MatrixXd& M) {
  return std::to_string(M.rows()) + "x" + std::to_string(M.cols());
}

}  // namespace

void fail_argument(const char* where, const std::string& what) {
  throw std::invalid_argument(std::string(where) + ": " + what);
}

void require_finite(const char* where, const char* name, const Eigen::MatrixXd& M) {
  // Fast path: a sum with a NaN or ±inf term is not finite (a sum that overflows is a
  // false alarm the loop then clears); the loop names the entry.
  if (std::isfinite(M.sum())) return;
  for (Eigen::Index j = 0; j < M.cols(); ++j)
    for (Eigen::Index i = 0; i < M.rows(); ++i)
      if (!std::isfinite(M(i, j)))
        fail_argument(where, std::string(name) + " has a non-finite entry (" + num(M(i, j), 6) + ") at (" +
                        std::to_string(i) + "," + std::to_string(j) + ")");
}

void require_shape(const char* where, const char* name, const Eigen::MatrixXd& M,
                   Eigen::Index rows, Eigen::Index cols, const std::string& why) {
  if (M.rows() == rows && M.cols() == cols) return;
  fail_argument(where, std::string(name) + " is " + dims(M) + ", expected " + std::to_string(rows) + "x" +
                  std::to_string(cols) + " (" + why + ")");
}

void require_size(const char* where, const char* name, const Eigen::VectorXd& v,
                  Eigen::Index size, const std::string& why) {
  if (v.size() == size) return;
  fail_argument(where, std::string(name) + " has " + std::to_string(v.size()) + " entries, expected " +
                  std::to_string(size) + " (" + why + ")");
}

void require_square(const char* where, const char* name, const Eigen::MatrixXd& M) {
  if (M.rows() == 0 || M.cols() == 0) fail_argument(where, std::string(name) + " is empty");
  if (M.rows() != M.cols()) fail_argument(where, std::string(name) + " must be square, is " + dims(M));
}

bool is_symmetric(const Eigen::MatrixXd& M) {
  if (M.rows() != M.cols()) return false;
  if (M.size() == 0) return true;
  const double scale = M.cwiseAbs().maxCoeff();
  double worst = 0;  // max |M(i,j) − M(j,i)|, without forming M − Mᵀ
  for (Eigen::Index j = 0; j < M.cols(); ++j)
    for (Eigen::Index i = j + 1; i < M.rows(); ++i) worst = std::max(worst, std::abs(M(i, j) - M(j, i)));
  return worst <= 1e-10 * scale;
}

void require_symmetric_psd(const char* where, const char* name, const Eigen::MatrixXd& M) {
  if (!is_symmetric(M))
    fail_argument(where, std::string(name) + " must be symmetric positive semidefinite (it is not symmetric)");
  const Eigen::MatrixXd S = 0.5 * (M + M.transpose());
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(S, Eigen::EigenvaluesOnly);
  const double lmin = es.eigenvalues().minCoeff();
  const double lmag = es.eigenvalues().cwiseAbs().maxCoeff();
  if (lmin < -1e-10 * lmag)
    fail_argument(where, std::string(name) + " must be symmetric positive semidefinite (smallest eigenvalue " +
                    num(lmin, 6) + ")");
}

void require_symmetric_pd(const char* where, const char* name, const Eigen::MatrixXd& M) {
  if (!is_symmetric(M))
    fail_argument(where, std::string(name) + " must be positive definite (it is not symmetric)");
  const Eigen::MatrixXd S = 0.5 * (M + M.transpose());
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(S, Eigen::EigenvaluesOnly);
  const double lmin = es.eigenvalues().minCoeff();
  const double lmax = es.eigenvalues().maxCoeff();
  const double eps = std::numeric_limits<double>::epsilon();
  if (!(lmax > 0) || !(lmin > static_cast<double>(M.rows()) * eps * lmax))
    fail_argument(where, std::string(name) + " must be positive definite (smallest eigenvalue " + num(lmin, 6) +
                    ", largest " + num(lmax) + ")");
}

}  // namespace flexlab
