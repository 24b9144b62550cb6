// Cable tension calculation (CTC, thesis eqs. 7-1, 7-2): the cable tensions T
// (m entries, [N]) that put the wrench F (n entries: [Fx, Fy] [N], M [N·m]) on the
// end-effector, S T = F, with every tension inside [t_min, t_max].
//
// For m = n + 1 cables (the Feriba-3: n = 3, m = 4) the solutions form a line
//     T(λ) = T_p + N λ,   T_p = S⁺ F (minimum norm),  N the unit kernel basis of S
// (oriented so that Σ N_i ≥ 0), and the limits cut it to the interval
//     λ ∈ [λ_lo, λ_hi] = ∩_i { λ : t_min ≤ T_p,i + N_i λ ≤ t_max }.
// The wrench is feasible iff that interval is non-empty. λ is then chosen by
//   "closed_form"  (the thesis's λ(T_min)): the smallest tensions, λ = λ_lo when
//                  N > 0 — the slackest cable sits at t_min;
//   "minimum_norm" the λ minimizing ‖T‖₂ (λ = −Nᵀ T_p = 0), clamped to the interval;
//   "max_margin"   the λ maximizing the tension margin min_i min(T_i − t_min, t_max − T_i).
// An infeasible wrench is reported as such (feasible = false, violation > 0) and
// T is the λ that violates the limits least (the maximum-margin λ): never a
// silently clipped answer. The margin is min_i min(T_i − t_min, t_max − T_i) [N]
// (negative when infeasible). Allocation-free once the workspace has its sizes.
#pragma once

#include <Eigen/Dense>
#include <string>

namespace flexlab {

enum class TensionMethod { closed_form, minimum_norm, max_margin };

/// "closed_form" | "minimum_norm" | "max_margin"; std::invalid_argument (naming
/// `path`) otherwise.
TensionMethod tension_method_from_string(const std::string& s, const std::string& path);
std::string to_string(TensionMethod m);

struct TensionLimits {
  double t_min = 0.5;  // [N], ≥ 0
  double t_max = 3.5;  // [N], > t_min
};

struct CableTensions {
  Eigen::VectorXd T;        // chosen tensions [N]
  Eigen::VectorXd T_p;      // particular solution S⁺F [N]
  Eigen::VectorXd N;        // unit kernel basis of S
  double lambda = 0;        // the chosen λ [N]
  double lambda_lo = 0, lambda_hi = 0;  // the feasible interval (lo > hi: empty)
  bool feasible = false;
  double margin = 0;        // [N]; < 0 when infeasible
  double violation = 0;     // max over i of the limit violation [N]; 0 when feasible
  double residual = 0;      // ‖S T − F‖∞
};

/// Solves for one wrench. S is n × (n + 1) with full row rank (std::invalid_argument
/// "S: …" otherwise; "F: …" for a wrong size or non-finite entry; "limits: …" for
/// t_min < 0 or t_max ≤ t_min). `out` is reused (no allocation once sized).
void cable_tensions(const Eigen::MatrixXd& S, const Eigen::VectorXd& F, const TensionLimits& limits,
                    TensionMethod method, CableTensions& out);
CableTensions cable_tensions(const Eigen::MatrixXd& S, const Eigen::VectorXd& F,
                             const TensionLimits& limits, TensionMethod method = TensionMethod::closed_form);

}  // namespace flexlab
