#include "control/robust/mixed_sensitivity.h"

#include <string>

#include "control/matrix_checks.h"

namespace flexlab {

namespace {

void check_weight(const StateSpace& w, const char* name, Eigen::Index size, const char* why) {
  const char* where = "mixed_sensitivity_plant";
  validate(w, where, name);
  if (num_inputs(w) != size || num_outputs(w) != size)
    fail_argument(where, std::string(name) + " is " + std::to_string(num_outputs(w)) + "x" +
                             std::to_string(num_inputs(w)) + ", expected " + std::to_string(size) + "x" +
                             std::to_string(size) + " (" + why + ")");
  if (is_discrete(w)) fail_argument(where, std::string(name) + ": must be continuous (Ts = 0)");
}

}  // namespace

StateSpace mixed_sensitivity_plant(const StateSpace& G, const MixedSensitivityWeights& w) {
  const char* where = "mixed_sensitivity_plant";
  validate(G, where, "G");
  if (is_discrete(G)) fail_argument(where, "G: must be continuous (Ts = 0)");
  const Eigen::Index p = num_outputs(G), m = num_inputs(G);
  check_weight(w.Ws, "Ws", p, "G's outputs");
  check_weight(w.WT, "WT", p, "G's outputs");
  check_weight(w.Wu, "Wu", m, "G's inputs");
  const Eigen::Index ng = num_states(G), ns = num_states(w.Ws), nt = num_states(w.WT), nu = num_states(w.Wu);
  const Eigen::Index n = ng + ns + nt + nu;
  const Eigen::Index is = ng, it = ng + ns, iu = ng + ns + nt;  // state offsets
  StateSpace P;
  P.A = Eigen::MatrixXd::Zero(n, n);
  P.B = Eigen::MatrixXd::Zero(n, p + m);
  P.C = Eigen::MatrixXd::Zero(3 * p + m, n);
  P.D = Eigen::MatrixXd::Zero(3 * p + m, p + m);
  // G: ẋ_G = A_G x_G + B_G u.
  P.A.block(0, 0, ng, ng) = G.A;
  P.B.block(0, p, ng, m) = G.B;
  // e = r − C_G x_G − D_G u drives Ws: ẋ_s = A_s x_s + B_s e, z1 = C_s x_s + D_s e.
  P.A.block(is, 0, ns, ng) = -w.Ws.B * G.C;
  P.A.block(is, is, ns, ns) = w.Ws.A;
  P.B.block(is, 0, ns, p) = w.Ws.B;
  P.B.block(is, p, ns, m) = -w.Ws.B * G.D;
  P.C.block(0, 0, p, ng) = -w.Ws.D * G.C;
  P.C.block(0, is, p, ns) = w.Ws.C;
  P.D.block(0, 0, p, p) = w.Ws.D;
  P.D.block(0, p, p, m) = -w.Ws.D * G.D;
  // y_G = C_G x_G + D_G u drives WT: z2 = C_t x_t + D_t y_G.
  P.A.block(it, 0, nt, ng) = w.WT.B * G.C;
  P.A.block(it, it, nt, nt) = w.WT.A;
  P.B.block(it, p, nt, m) = w.WT.B * G.D;
  P.C.block(p, 0, p, ng) = w.WT.D * G.C;
  P.C.block(p, it, p, nt) = w.WT.C;
  P.D.block(p, p, p, m) = w.WT.D * G.D;
  // u drives Wu: z3 = C_u x_u + D_u u.
  P.A.block(iu, iu, nu, nu) = w.Wu.A;
  P.B.block(iu, p, nu, m) = w.Wu.B;
  P.C.block(2 * p, iu, m, nu) = w.Wu.C;
  P.D.block(2 * p, p, m, m) = w.Wu.D;
  // The measurement e.
  P.C.block(2 * p + m, 0, p, ng) = -G.C;
  P.D.block(2 * p + m, 0, p, p) = Eigen::MatrixXd::Identity(p, p);
  P.D.block(2 * p + m, p, p, m) = -G.D;
  return P;
}

MixedSensitivity mixed_sensitivity(const StateSpace& G, const MixedSensitivityWeights& w,
                                   const HinfOptions& options) {
  MixedSensitivity r;
  r.plant = mixed_sensitivity_plant(G, w);
  r.synthesis = hinf_synthesis(r.plant, static_cast<int>(num_outputs(G)), static_cast<int>(num_inputs(G)), options);
  return r;
}

}  // namespace flexlab
