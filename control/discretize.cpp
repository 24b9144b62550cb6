#include "control/discretize.h"

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>

#include "control/balance.h"
#include "control/matrix_checks.h"

namespace flexlab {

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

void require_continuous(const char* where, const StateSpace& sys) {
  validate(sys, where);
  if (is_discrete(sys))
    fail_argument(where, "sys is already discrete (sys.Ts = " + num(sys.Ts) +
                    " s); expected a continuous system (Ts = 0)");
}

void require_period(const char* where, double Ts) {
  if (!(std::isfinite(Ts) && Ts > 0))
    fail_argument(where, "Ts must be a finite sample period > 0 s, is " + num(Ts));
}

/// α of the bilinear map s = α (z − 1)/(z + 1).
double tustin_alpha(const char* where, double Ts, double prewarp) {
  if (!std::isfinite(prewarp) || prewarp < 0)
    fail_argument(where, "prewarp_rad_s must be finite and >= 0 rad/s (0: no prewarping), is " +
                    num(prewarp));
  if (prewarp == 0) return 2.0 / Ts;
  const double nyquist = std::numbers::pi / Ts;
  if (!(prewarp < nyquist))
    fail_argument(where, "prewarp_rad_s = " + num(prewarp) +
                    " rad/s must be below the Nyquist frequency pi/Ts = " + num(nyquist) + " rad/s");
  return prewarp / std::tan(0.5 * prewarp * Ts);
}

bool numerically_singular(const Eigen::PartialPivLU<MatrixXd>& lu, Index n, double& rc) {
  rc = lu.rcond();
  return !(rc >= static_cast<double>(n) * std::numeric_limits<double>::epsilon());
}

}  // namespace

StateSpace c2d_zoh(const StateSpace& sys, double Ts) {
  const char* where = "c2d_zoh";
  require_continuous(where, sys);
  require_period(where, Ts);
  const Index n = num_states(sys), m = num_inputs(sys);
  StateSpace d{MatrixXd(n, n), MatrixXd(n, m), sys.C, sys.D, Ts};
  if (n == 0) return d;
  MatrixXd M = MatrixXd::Zero(n + m, n + m);
  M.topLeftCorner(n, n) = sys.A * Ts;
  M.topRightCorner(n, m) = sys.B * Ts;
  // exp(S⁻¹MS) = S⁻¹ exp(M) S exactly for diagonal S of powers of two; balancing
  // shrinks ‖M‖ (1e10·Ts → ~1e5·Ts), so scaling-and-squaring loses far less accuracy.
  const VectorXd s = balancing_scaling(M);
  const MatrixXd Eb = (s.cwiseInverse().asDiagonal() * M * s.asDiagonal()).exp();
  const MatrixXd E = s.asDiagonal() * Eb * s.cwiseInverse().asDiagonal();
  if (!E.allFinite())
    fail_argument(where, "the matrix exponential of [A B; 0 0]*Ts overflowed (sys.A has an unstable mode "
                "with Re(lambda)*Ts too large; Ts = " + num(Ts) + " s)");
  d.A = E.topLeftCorner(n, n);
  d.B = E.topRightCorner(n, m);
  return d;
}

StateSpace c2d_tustin(const StateSpace& sys, double Ts, double prewarp_rad_s) {
  const char* where = "c2d_tustin";
  require_continuous(where, sys);
  require_period(where, Ts);
  const double alpha = tustin_alpha(where, Ts, prewarp_rad_s);
  const Index n = num_states(sys);
  StateSpace d{sys.A, sys.B, sys.C, sys.D, Ts};
  if (n == 0) return d;
  // Balanced coordinates x = S x̃ (exact): Ã = S⁻¹AS, B̃ = S⁻¹B, C̃ = CS.
  const VectorXd s = balancing_scaling(sys.A);
  const MatrixXd Ab = s.cwiseInverse().asDiagonal() * sys.A * s.asDiagonal();
  const MatrixXd Bb = s.cwiseInverse().asDiagonal() * sys.B;
  const MatrixXd Cb = sys.C * s.asDiagonal();
  MatrixXd F = -Ab;
  F.diagonal().array() += alpha;
  const Eigen::PartialPivLU<MatrixXd> lu(F);
  double rc = 0;
  if (numerically_singular(lu, n, rc))
    fail_argument(where, "sys.A has a pole at s = alpha = " + num(alpha) +
                    " rad/s (alpha I - A is singular, reciprocal condition " + num(rc) +
                    "): the bilinear map is undefined; change Ts or prewarp_rad_s");
  const MatrixXd Finv = lu.solve(MatrixXd::Identity(n, n));
  MatrixXd Adb = 2.0 * alpha * Finv;  // F⁻¹(αI + A) = F⁻¹(2αI − F) = 2αF⁻¹ − I
  Adb.diagonal().array() -= 1.0;
  const MatrixXd FinvB = Finv * Bb;
  d.A = s.asDiagonal() * Adb * s.cwiseInverse().asDiagonal();
  d.B = s.asDiagonal() * (2.0 * FinvB);
  d.C = (alpha * (Cb * Finv)) * s.cwiseInverse().asDiagonal();
  d.D = sys.D + Cb * FinvB;
  return d;
}

StateSpace d2c_tustin(const StateSpace& sys, double prewarp_rad_s) {
  const char* where = "d2c_tustin";
  validate(sys, where);
  if (!is_discrete(sys))
    fail_argument(where, "sys is continuous (sys.Ts = 0); expected a discrete system (Ts > 0)");
  const double alpha = tustin_alpha(where, sys.Ts, prewarp_rad_s);
  const Index n = num_states(sys);
  StateSpace c{sys.A, sys.B, sys.C, sys.D, 0.0};
  if (n == 0) return c;
  // E = (Ad + I)⁻¹:  A = α(Ad − I)E = α(I − 2E),  B = αE Bd,  C = 2 Cd E,  D = Dd − Cd E Bd.
  const VectorXd s = balancing_scaling(sys.A);
  MatrixXd Fb = s.cwiseInverse().asDiagonal() * sys.A * s.asDiagonal();
  Fb.diagonal().array() += 1.0;
  const MatrixXd Bb = s.cwiseInverse().asDiagonal() * sys.B;
  const MatrixXd Cb = sys.C * s.asDiagonal();
  const Eigen::PartialPivLU<MatrixXd> lu(Fb);
  double rc = 0;
  if (numerically_singular(lu, n, rc))
    fail_argument(where, "sys.A has a pole at z = -1 (A + I is singular, reciprocal condition " + num(rc) +
                    "): no continuous system maps to it under the bilinear transform");
  const MatrixXd E = lu.solve(MatrixXd::Identity(n, n));
  MatrixXd Ab = -2.0 * alpha * E;
  Ab.diagonal().array() += alpha;
  const MatrixXd EB = E * Bb;
  c.A = s.asDiagonal() * Ab * s.cwiseInverse().asDiagonal();
  c.B = s.asDiagonal() * (alpha * EB);
  c.C = (2.0 * (Cb * E)) * s.cwiseInverse().asDiagonal();
  c.D = sys.D - Cb * EB;
  return c;
}

}  // namespace flexlab
