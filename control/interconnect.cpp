#include "control/interconnect.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "control/matrix_checks.h"

namespace flexlab {

namespace {

using Eigen::Index;
using Eigen::MatrixXd;

std::string cnt(Index k, const char* what) { return std::to_string(k) + " " + what; }

void check_pair(const char* where, const StateSpace& s1, const char* n1, const StateSpace& s2,
                const char* n2) {
  validate(s1, where, n1);
  validate(s2, where, n2);
  const double a = s1.Ts, b = s2.Ts;
  if (std::abs(a - b) > 1e-12 * std::max(a, b))
    fail_argument(where, std::string(n1) + ".Ts = " + num(a, 6) + " s and " + n2 + ".Ts = " + num(b, 6) +
                    " s differ: both systems must be continuous (Ts = 0) or have the same "
                    "sample period");
}

MatrixXd blkdiag(const MatrixXd& X, const MatrixXd& Y) {
  MatrixXd Z = MatrixXd::Zero(X.rows() + Y.rows(), X.cols() + Y.cols());
  Z.topLeftCorner(X.rows(), X.cols()) = X;
  Z.bottomRightCorner(Y.rows(), Y.cols()) = Y;
  return Z;
}

}  // namespace

StateSpace series(const StateSpace& sys1, const StateSpace& sys2) {
  const char* where = "series";
  check_pair(where, sys1, "sys1", sys2, "sys2");
  if (num_inputs(sys2) != num_outputs(sys1))
    fail_argument(where, "sys2 has " + cnt(num_inputs(sys2), "inputs") + ", sys1 has " +
                    cnt(num_outputs(sys1), "outputs") + " (the output of sys1 drives sys2)");
  const Index n1 = num_states(sys1), n2 = num_states(sys2);
  const Index m = num_inputs(sys1), p = num_outputs(sys2);
  StateSpace s;
  s.Ts = sys1.Ts;
  s.A = MatrixXd::Zero(n1 + n2, n1 + n2);
  s.A.topLeftCorner(n1, n1) = sys1.A;
  s.A.bottomLeftCorner(n2, n1) = sys2.B * sys1.C;
  s.A.bottomRightCorner(n2, n2) = sys2.A;
  s.B.resize(n1 + n2, m);
  s.B.topRows(n1) = sys1.B;
  s.B.bottomRows(n2) = sys2.B * sys1.D;
  s.C.resize(p, n1 + n2);
  s.C.leftCols(n1) = sys2.D * sys1.C;
  s.C.rightCols(n2) = sys2.C;
  s.D = sys2.D * sys1.D;
  return s;
}

StateSpace parallel(const StateSpace& sys1, const StateSpace& sys2) {
  const char* where = "parallel";
  check_pair(where, sys1, "sys1", sys2, "sys2");
  if (num_inputs(sys2) != num_inputs(sys1))
    fail_argument(where, "sys2 has " + cnt(num_inputs(sys2), "inputs") + ", sys1 has " +
                    cnt(num_inputs(sys1), "inputs") + " (both are driven by the same input)");
  if (num_outputs(sys2) != num_outputs(sys1))
    fail_argument(where, "sys2 has " + cnt(num_outputs(sys2), "outputs") + ", sys1 has " +
                    cnt(num_outputs(sys1), "outputs") + " (the outputs are summed)");
  StateSpace s;
  s.Ts = sys1.Ts;
  s.A = blkdiag(sys1.A, sys2.A);
  s.B.resize(s.A.rows(), num_inputs(sys1));
  s.B.topRows(num_states(sys1)) = sys1.B;
  s.B.bottomRows(num_states(sys2)) = sys2.B;
  s.C.resize(num_outputs(sys1), s.A.rows());
  s.C.leftCols(num_states(sys1)) = sys1.C;
  s.C.rightCols(num_states(sys2)) = sys2.C;
  s.D = sys1.D + sys2.D;
  return s;
}

StateSpace feedback(const StateSpace& plant, const StateSpace& controller, int sign) {
  const char* where = "feedback";
  check_pair(where, plant, "plant", controller, "controller");
  if (sign != -1 && sign != 1)
    fail_argument(where, "sign must be -1 (negative feedback) or +1, is " + std::to_string(sign));
  const Index m = num_inputs(plant), p = num_outputs(plant);
  if (num_inputs(controller) != p)
    fail_argument(where, "controller has " + cnt(num_inputs(controller), "inputs") + ", plant has " +
                    cnt(p, "outputs") + " (the controller reads the plant's output)");
  if (num_outputs(controller) != m)
    fail_argument(where, "controller has " + cnt(num_outputs(controller), "outputs") + ", plant has " +
                    cnt(m, "inputs") + " (the controller drives the plant's input)");
  const double sg = sign;
  const Index n1 = num_states(plant), n2 = num_states(controller);
  MatrixXd W = -sg * plant.D * controller.D;  // I − σ D1 D2
  W.diagonal().array() += 1.0;
  const Eigen::PartialPivLU<MatrixXd> lu(W);
  const double rc = lu.rcond();
  if (!(rc >= static_cast<double>(p) * std::numeric_limits<double>::epsilon()))
    fail_argument(where, "I - sign*plant.D*controller.D is singular (reciprocal condition " + num(rc) +
                    "): the algebraic loop through the feedthrough terms has no unique solution "
                    "(ill-posed feedback)");
  // y = Cy x + Dy r,  u = Cu x + Du r, with x = [x1; x2].
  MatrixXd Cx(p, n1 + n2);
  Cx.leftCols(n1) = plant.C;
  Cx.rightCols(n2) = sg * plant.D * controller.C;
  const MatrixXd Cy = lu.solve(Cx);
  const MatrixXd Dy = lu.solve(plant.D);
  MatrixXd Cu = sg * controller.D * Cy;
  Cu.rightCols(n2) += sg * controller.C;
  MatrixXd Du = sg * controller.D * Dy;
  Du.diagonal().array() += 1.0;
  StateSpace s;
  s.Ts = plant.Ts;
  s.A = blkdiag(plant.A, controller.A);
  s.A.topRows(n1) += plant.B * Cu;
  s.A.bottomRows(n2) += controller.B * Cy;
  s.B.resize(n1 + n2, m);
  s.B.topRows(n1) = plant.B * Du;
  s.B.bottomRows(n2) = controller.B * Dy;
  s.C = Cy;
  s.D = Dy;
  return s;
}

StateSpace append(const StateSpace& sys1, const StateSpace& sys2) {
  check_pair("append", sys1, "sys1", sys2, "sys2");
  return StateSpace{blkdiag(sys1.A, sys2.A), blkdiag(sys1.B, sys2.B), blkdiag(sys1.C, sys2.C),
                    blkdiag(sys1.D, sys2.D), sys1.Ts};
}

StateSpace lower_lft(const StateSpace& P, const StateSpace& K, int measurements, int controls) {
  const char* where = "lower_lft";
  check_pair(where, P, "P", K, "K");
  const Index m = num_inputs(P), p = num_outputs(P);
  if (measurements < 1 || measurements >= p)
    fail_argument(where, "measurements must be >= 1 and < P's " + cnt(p, "outputs") +
                    " (the last measurements outputs feed K; at least one output z remains), is " +
                    std::to_string(measurements));
  if (controls < 1 || controls >= m)
    fail_argument(where, "controls must be >= 1 and < P's " + cnt(m, "inputs") +
                    " (K drives the last controls inputs; at least one input w remains), is " +
                    std::to_string(controls));
  const Index p2 = measurements, m2 = controls, p1 = p - p2, m1 = m - m2;
  if (num_inputs(K) != p2)
    fail_argument(where, "K has " + cnt(num_inputs(K), "inputs") + ", expected measurements = " +
                    std::to_string(p2) + " (K reads P's last measurements outputs)");
  if (num_outputs(K) != m2)
    fail_argument(where, "K has " + cnt(num_outputs(K), "outputs") + ", expected controls = " +
                    std::to_string(m2) + " (K drives P's last controls inputs)");
  const Index n1 = num_states(P), n2 = num_states(K);
  const MatrixXd B1 = P.B.leftCols(m1), B2 = P.B.rightCols(m2);
  const MatrixXd C1 = P.C.topRows(p1), C2 = P.C.bottomRows(p2);
  const MatrixXd D11 = P.D.topLeftCorner(p1, m1), D12 = P.D.topRightCorner(p1, m2);
  const MatrixXd D21 = P.D.bottomLeftCorner(p2, m1), D22 = P.D.bottomRightCorner(p2, m2);
  MatrixXd W = -D22 * K.D;  // I − D22 D_K
  W.diagonal().array() += 1.0;
  const Eigen::PartialPivLU<MatrixXd> lu(W);
  const double rc = lu.rcond();
  if (!(rc >= static_cast<double>(p2) * std::numeric_limits<double>::epsilon()))
    fail_argument(where, "I - D22*K.D is singular (reciprocal condition " + num(rc) +
                    "; D22 is P.D's lower right measurements x controls block): the algebraic "
                    "loop through the feedthrough terms has no unique solution (ill-posed LFT)");
  // y = Cy x + Dy w,  u = Cu x + Du w, with x = [x_P; x_K].
  MatrixXd Cx(p2, n1 + n2);
  Cx.leftCols(n1) = C2;
  Cx.rightCols(n2) = D22 * K.C;
  const MatrixXd Cy = lu.solve(Cx);
  const MatrixXd Dy = lu.solve(D21);
  MatrixXd Cu = K.D * Cy;
  Cu.rightCols(n2) += K.C;
  const MatrixXd Du = K.D * Dy;
  StateSpace s;
  s.Ts = P.Ts;
  s.A = blkdiag(P.A, K.A);
  s.A.topRows(n1) += B2 * Cu;
  s.A.bottomRows(n2) += K.B * Cy;
  s.B.resize(n1 + n2, m1);
  s.B.topRows(n1) = B1 + B2 * Du;
  s.B.bottomRows(n2) = K.B * Dy;
  s.C = D12 * Cu;
  s.C.leftCols(n1) += C1;
  s.D = D11 + D12 * Du;
  return s;
}

}  // namespace flexlab
