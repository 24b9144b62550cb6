#include "control/state_space.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "control/balance.h"
#include "control/eigenvalues.h"
#include "control/matrix_checks.h"

namespace flexlab {

namespace {

using Eigen::Index;
using Eigen::MatrixXd;

std::string dims(const MatrixXd& M) {
  return std::to_string(M.rows()) + "x" + std::to_string(M.cols());
}

}  // namespace

void validate(const StateSpace& sys, const char* where, const char* name) {
  const std::string s(name);
  const std::string nA = s + ".A", nB = s + ".B", nC = s + ".C", nD = s + ".D";
  if (sys.A.rows() != sys.A.cols())
    fail_argument(where, nA + " must be square, is " + dims(sys.A));
  const Index n = sys.A.rows();
  const Index m = sys.D.cols(), p = sys.D.rows();
  if (m == 0 || p == 0)
    fail_argument(where, nD + " is " + dims(sys.D) + ": a system needs >= 1 input and >= 1 output (" + nD +
                    " is outputs x inputs, also for a system without states)");
  const std::string why_n = nA + " is " + dims(sys.A);
  const std::string why_d = nD + " is " + dims(sys.D) + " (outputs x inputs)";
  require_shape(where, nB.c_str(), sys.B, n, m, why_n + ", " + why_d);
  require_shape(where, nC.c_str(), sys.C, p, n, why_n + ", " + why_d);
  require_finite(where, nA.c_str(), sys.A);
  require_finite(where, nB.c_str(), sys.B);
  require_finite(where, nC.c_str(), sys.C);
  require_finite(where, nD.c_str(), sys.D);
  if (!(std::isfinite(sys.Ts) && sys.Ts >= 0))
    fail_argument(where, s + ".Ts must be finite and >= 0 s (0: continuous, > 0: sample period), is " +
                    num(sys.Ts));
}

StateSpace state_space(MatrixXd A, MatrixXd B, MatrixXd C, MatrixXd D, double Ts) {
  StateSpace sys{std::move(A), std::move(B), std::move(C), std::move(D), Ts};
  validate(sys, "state_space");
  return sys;
}

StateSpace static_gain(const MatrixXd& K, double Ts) {
  StateSpace sys{MatrixXd(0, 0), MatrixXd(0, K.cols()), MatrixXd(K.rows(), 0), K, Ts};
  validate(sys, "static_gain", "K");
  return sys;
}

Eigen::VectorXcd poles(const StateSpace& sys) {
  validate(sys, "poles");
  if (num_states(sys) == 0) return Eigen::VectorXcd(0);
  return eigenvalues(sys.A);
}

bool is_stable(const StateSpace& sys) {
  validate(sys, "is_stable");
  if (num_states(sys) == 0) return true;
  const Eigen::VectorXcd p = eigenvalues(sys.A);
  if (is_discrete(sys)) return (p.array().abs() < 1.0).all();
  return (p.array().real() < 0.0).all();
}

MatrixXd dc_gain(const StateSpace& sys) {
  const char* where = "dc_gain";
  validate(sys, where);
  const Index n = num_states(sys);
  if (n == 0) return sys.D;
  // M x = B with M = −A (continuous) or I − A (discrete); G = D + C M⁻¹ B.
  // Balanced: M̃ = S⁻¹ M S, B̃ = S⁻¹ B, C̃ = C S give the same C M⁻¹ B.
  MatrixXd M = -sys.A;
  if (is_discrete(sys)) M.diagonal().array() += 1.0;
  const Eigen::VectorXd s = balancing_scaling(M);
  const MatrixXd Mb = s.cwiseInverse().asDiagonal() * M * s.asDiagonal();
  const Eigen::PartialPivLU<MatrixXd> lu(Mb);
  const double rc = lu.rcond();
  if (!(rc >= static_cast<double>(n) * std::numeric_limits<double>::epsilon()))
    fail_argument(where, std::string("sys.A has a pole at ") + (is_discrete(sys) ? "z = 1" : "s = 0") +
                    " (" + (is_discrete(sys) ? "I - A" : "A") +
                    " is numerically singular, reciprocal condition " + num(rc) +
                    "), e.g. an integrator: the DC gain is infinite");
  return sys.D + (sys.C * s.asDiagonal()) * lu.solve(s.cwiseInverse().asDiagonal() * sys.B);
}

}  // namespace flexlab
