#include "control/steady_state_target.h"

#include <stdexcept>
#include <string>

#include "control/matrix_checks.h"

namespace flexlab {

SteadyStateTarget steady_state_target(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                      const Eigen::MatrixXd& Cr, bool discrete) {
  const char* where = "steady_state_target";
  require_square(where, "A", A);
  const Eigen::Index n = A.rows(), m = B.cols(), nr = Cr.rows();
  require_shape(where, "B", B, n, m, "one row per state");
  require_shape(where, "Cr", Cr, nr, n, "one column per state");
  require_finite(where, "A", A);
  require_finite(where, "B", B);
  require_finite(where, "Cr", Cr);
  if (m != nr) {
    throw std::invalid_argument(std::string(where) + ": Cr has " + std::to_string(nr) +
                                " rows, expected one per input (" + std::to_string(m) + ")");
  }
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + m, n + m);
  M.topLeftCorner(n, n) = discrete ? Eigen::MatrixXd(A - Eigen::MatrixXd::Identity(n, n)) : A;
  M.topRightCorner(n, m) = B;
  M.bottomLeftCorner(m, n) = Cr;
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n + m, m);
  rhs.bottomRows(m).setIdentity();
  // Row/column equilibration keeps stiff models (entries 1…1e10) well conditioned.
  const Eigen::VectorXd rs = M.rowwise().lpNorm<Eigen::Infinity>().cwiseMax(1e-300).cwiseInverse();
  const Eigen::MatrixXd Ms = rs.asDiagonal() * M;
  const Eigen::VectorXd cs = Ms.colwise().lpNorm<Eigen::Infinity>().transpose().cwiseMax(1e-300).cwiseInverse();
  const Eigen::MatrixXd Mss = Ms * cs.asDiagonal();
  Eigen::FullPivLU<Eigen::MatrixXd> lu(Mss);
  if (lu.rank() < n + m || lu.rcond() < 1e-14) {
    throw std::runtime_error(std::string(where) +
                             ": the target system is singular: the inputs cannot hold the "
                             "referenced outputs at rest (rcond " + num(lu.rcond()) + ")");
  }
  const Eigen::MatrixXd z = cs.asDiagonal() * lu.solve(rs.asDiagonal() * rhs);
  return {z.topRows(n), z.bottomRows(m)};
}

}  // namespace flexlab
