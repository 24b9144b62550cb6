#include "control/mpc_prediction.h"

#include <stdexcept>
#include <string>

#include "control/matrix_checks.h"

namespace flexlab {

MpcPrediction mpc_prediction(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                             const Eigen::MatrixXd& C, int Hp, int Hc) {
  const char* where = "mpc_prediction";
  require_square(where, "A", A);
  const Eigen::Index n = A.rows(), m = B.cols(), p = C.rows();
  require_shape(where, "B", B, n, m, "one row per state");
  require_shape(where, "C", C, p, n, "one column per state");
  require_finite(where, "A", A);
  require_finite(where, "B", B);
  require_finite(where, "C", C);
  if (Hc < 1 || Hc > Hp) {
    throw std::invalid_argument(std::string(where) + ": need 1 <= Hc <= Hp (Hc " +
                                std::to_string(Hc) + ", Hp " + std::to_string(Hp) + ")");
  }
  MpcPrediction P;
  P.Hp = Hp;
  P.Hc = Hc;
  P.Phi.resize(p * Hp, n);
  P.Gamma.resize(p * Hp, m);
  P.Theta = Eigen::MatrixXd::Zero(p * Hp, m * Hc);
  // CΨ_j for j = 1 … Hp (p×m each), built alongside CA^j.
  Eigen::MatrixXd CPsi(p * Hp, m);
  Eigen::MatrixXd Aj = Eigen::MatrixXd::Identity(n, n);  // A^{j−1}
  Eigen::MatrixXd Psi = Eigen::MatrixXd::Zero(n, m);     // Ψ_{j−1}
  for (int j = 1; j <= Hp; ++j) {
    Psi += Aj * B;  // Ψ_j = Ψ_{j−1} + A^{j−1} B
    Aj = A * Aj;    // A^j
    P.Phi.middleRows((j - 1) * p, p) = C * Aj;
    CPsi.middleRows((j - 1) * p, p) = C * Psi;
  }
  P.Gamma = CPsi;
  for (int j = 1; j <= Hp; ++j) {
    for (int l = 0; l < std::min(j, Hc); ++l) {
      P.Theta.block((j - 1) * p, l * m, p, m) = CPsi.middleRows((j - l - 1) * p, p);
    }
  }
  P.L = Eigen::MatrixXd::Zero(m * Hc, m * Hc);
  for (int i = 0; i < Hc; ++i) {
    for (int l = 0; l <= i; ++l) P.L.block(i * m, l * m, m, m).setIdentity();
  }
  return P;
}

}  // namespace flexlab
