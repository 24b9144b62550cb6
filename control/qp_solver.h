// Dense strictly convex quadratic programming, for model predictive control.
//
//     minimise ½ zᵀHz + fᵀz   subject to   A_eq z = b_eq,   A_in z ≤ b_in,
//
// H n×n symmetric positive definite, A_eq m_eq×n, A_in m_in×n. Optimality (KKT):
//     Hz + f + A_eqᵀλ_eq + A_inᵀλ_in = 0,   A_eq z = b_eq,   A_in z ≤ b_in,
//     λ_in ≥ 0,   λ_in,i (a_iᵀz − b_i) = 0,
// so λ is the sensitivity of the optimal cost to the right-hand side: ∂J*/∂b = −λ.
// Units are whatever the caller's are (z in [z], f in [J]/[z], H in [J]/[z]², a row
// a_i in [b_i]/[z], λ_i in [J]/[b_i]); every tolerance is relative, so rescaling z, a
// row or the cost changes nothing.
//
// Method: the Goldfarb–Idnani dual active-set method (Math. Programming 27, 1983),
// implemented here from the paper's equations. H = LLᵀ once; for a working set W of
// linearly independent constraint rows N (n×q, equalities first) the solver keeps
//     J = L⁻ᵀQ = [J₁ J₂],   L⁻¹N = Q[R; 0]   (Q orthogonal, R q×q upper triangular),
// updated by Givens rotations when a row enters or leaves W (never re-inverted). Then
// the equality-constrained minimiser over W is z = J₁R⁻ᵀb_W − J₂J₂ᵀf with multipliers
// λ_W = −R⁻¹(R⁻ᵀb_W + J₁ᵀf). Starting from a (z, W) with λ_W,in ≥ 0 (dual feasible),
// each iteration takes the most violated inequality p (violation a_pᵀz − b_p over
// ‖a_p‖), moves z along −J₂J₂ᵀa_p while raising λ_p, and either reaches a_pᵀz = b_p
// (p joins W) or a multiplier of W reaches zero first (that row leaves W, p is kept).
// The cost rises strictly at every addition, so no working set repeats: no cycling,
// also for degenerate problems (duplicate rows, vertices with more than n active
// rows, zero multipliers). A violated p whose row is a combination Σ r_j a_j of W's rows
// is infeasible with them when no inequality coefficient r_j is positive and the
// margin Σ r_j b_j − b_p exceeds τ(|b_p| + Σ|r_j b_j| + ‖a_p‖‖z‖) (a Farkas
// certificate: on W's rows a_pᵀz = Σ r_j b_j); within that, p holds wherever W does,
// its apparent violation is rounding in z, and it is passed over until W changes.
// When no inequality is violated, z and λ are recomputed from the factorisation (not
// from the accumulated steps) and checked again before `optimal` is returned.
// Equalities: the independent rows are factorised once in the constructor and never
// leave W; a row that depends on earlier rows (relative tolerance 1e-10 in the
// H⁻¹-metric) is left out and must then be satisfied by the others' solution, else
// the problem is infeasible ("equality k is inconsistent ...").
// Factorisation: H = LLᵀ (a left-looking Cholesky), J = L⁻ᵀ by a blocked triangular inverse; the
// Householder reflection of J's free columns that brings a row into W costs 2–4n(n − q).
//
// Warm start: the factorisation of the last working set is kept in the solver. A warm
// set is turned into the start by dropping the kept rows it does not contain and
// adding its other rows in the order given (rows that duplicate or depend on rows
// already in W are skipped), then computing z, λ_W and dropping, one at a time, the
// inequality with the most negative multiplier until λ_W,in ≥ 0 — a valid dual start
// whatever the warm set was; the method then proceeds as above, so a poor warm set
// costs iterations, never correctness. If the warm set is the previous result.active,
// the start costs one KKT solve (2n² + q² flops) and the optimality check (m_in·n).
// Indices outside 0…m_in−1 in warm_active are a caller error: std::invalid_argument
// naming warm_active (duplicates are ignored). An empty warm set is a cold start
// (W = the equalities), independent of the solver's history. warm_active may be the
// very out.active being written (it is read before out is touched).
//
// Tolerances (τ = feasibility_tolerance): inequality i counts as violated when
// a_iᵀz − b_i > τ(|b_i| + s_i‖z‖), s_i = ‖a_i‖ — or, for a numerically zero row
// (‖a_i‖ ≤ 64ε times the median norm of the nonzero rows), s_i = that median: its
// entries and b_i are rounding of the other rows' size, so a zero row with b_i = −3e-17
// holds and one with b_i = −1e-6 is infeasible ("inequality i has a zero row ...").
// The same s_i (for equalities too) scales every other comparison: the margin of a
// dependent row, the consistency of a dependent equality, the problem's size. Rows are linearly dependent on W when the part of
// L⁻¹a outside span(L⁻¹N) is below 1e-10 of ‖L⁻¹a‖. The problem's size S is the larger
// of ‖z‖ at the start and max |b_i|/‖a_i‖; ‖z‖ in the tolerance is capped at 1e6·S, and
// a step longer than 1e6·S (a row so nearly parallel to W's rows that it is met only
// that far away) ends the solve as infeasible, saying so. Limitations that follow:
// a problem infeasible by less than these tolerances may be returned optimal with
// violations within them (a row passed over as above: up to its margin tolerance, and
// the rounding of z at an ill-conditioned vertex), and a feasible problem whose
// optimum lies beyond 1e6·S (nearly parallel rows) is reported infeasible.
//
// Inputs are checked (std::invalid_argument naming the argument, as matrix_checks.h):
// shapes, finite entries, H symmetric positive definite as require_symmetric_pd judges
// it (λ_min > n ε λ_max), read off the factorisation: λ_min ≥ 1/‖J‖_F², λ_max ≤ ‖H‖_F;
// the eigenvalues are computed only when that bound cannot decide (cond(H) within
// n^1.5 of 1/(n ε)) or the Cholesky fails. A_eq / A_in may have zero rows
// (0×n or 0×0). Cost: constructor O(n³ + m_eq n²); solve O(n² + m_in n) per working-set
// change. solve() allocates nothing once warmed (the QpResult passed in is reused; its
// first use sizes it) except to build the message of a non-optimal result. A QpSolver
// is not thread-safe: one per thread.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

namespace flexlab {

enum class QpStatus { optimal, infeasible, iteration_limit };
const char* to_string(QpStatus s);

struct QpOptions {
  int max_iterations = 0;              // 0: automatic, 10·(n + m_eq + m_in) + 10
  double feasibility_tolerance = 1e-9; // τ above, relative
  // The kept factorisation is rebuilt (from the equalities' one, adding the warm set)
  // at the first warm solve after this many Givens updates, so rounding cannot
  // accumulate over hours of warm starts. 0: automatic, max(1000, 4n²).
  long refactor_after_updates = 0;
};

struct QpResult {
  QpStatus status = QpStatus::infeasible;
  Eigen::VectorXd z;            // the solution, n (meaningful only when optimal)
  Eigen::VectorXd lambda_eq;    // multipliers of the equalities, m_eq (0 for dependent rows)
  Eigen::VectorXd lambda_in;    // multipliers of the inequalities, m_in, ≥ 0, 0 off `active`
  std::vector<int> active;      // inequality indices of the final working set, in its order
  int iterations = 0;           // KKT solves from the factorisation + Goldfarb–Idnani steps
  int factor_updates = 0;       // Givens updates of the factorisation (rows added/dropped),
                                // including those that turned the warm set into the start
  std::string message;          // why, when not optimal; empty when optimal
};

// A solver for a fixed H, A_eq, A_in (factorised once in the constructor), solving for
// varying f, b_eq, b_in.
class QpSolver {
 public:
  QpSolver(Eigen::MatrixXd H, Eigen::MatrixXd A_eq, Eigen::MatrixXd A_in,
           QpOptions options = {});

  // warm_active: inequality indices to try as the initial working set (e.g. the previous
  // solve's result.active); empty = cold start. Sizes: f n, b_eq m_eq, b_in m_in.
  void solve(const Eigen::VectorXd& f, const Eigen::VectorXd& b_eq, const Eigen::VectorXd& b_in,
             const std::vector<int>& warm_active, QpResult& out);

  int num_variables() const { return n_; }
  int num_equalities() const { return m_eq_; }
  int num_inequalities() const { return m_in_; }
  // Equality rows left out of the factorisation as linearly dependent on earlier rows.
  const std::vector<int>& dependent_equalities() const { return eq_dependent_; }

 private:
  void restore_equality_factor();
  bool row_is_dependent() const;  // for d_ = Jᵀa: is a (numerically) in span(N)?
  // Appends the row whose Jᵀa is in d_; ws_[q_] = index. J2d2: J₂d₂ if known (or null).
  void add_row(int index, const Eigen::VectorXd* J2d2 = nullptr);
  void drop_row(int pos);         // removes working-set position pos
  void clear_skips();
  void kkt_solve(const Eigen::VectorXd& f, const Eigen::VectorXd& b_eq,
                 const Eigen::VectorXd& b_in);
  void settle(const Eigen::VectorXd& f, const Eigen::VectorXd& b_eq,
              const Eigen::VectorXd& b_in, QpResult& out);
  int most_violated(const Eigen::VectorXd& b_in);
  std::string combination_text(int p, const Eigen::VectorXd& b_in, bool sentence = true) const;
  void write_result(QpResult& out, QpStatus status) const;

  int n_ = 0, m_eq_ = 0, m_in_ = 0;
  QpOptions options_;
  int max_iterations_ = 0;
  Eigen::MatrixXd A_eq_t_;  // A_eqᵀ (columns = rows a_i)
  Eigen::MatrixXd A_in_;    // as given: A_in z is one product, a row's Jᵀa_i a strided read
  Eigen::VectorXd eq_norm_, in_norm_;  // ‖a_i‖₂
  // The norm a row's tolerance uses: ‖a_i‖₂, or typical_row_ for a numerically zero row.
  Eigen::VectorXd eq_scale_, in_scale_, in_inv_scale_;
  double typical_row_ = 1.0;        // median ‖a_i‖ over the nonzero rows (1 if none)
  std::vector<int> eq_independent_, eq_dependent_;
  Eigen::MatrixXd J_eq_, R_eq_;  // factorisation of W = the independent equalities
  // The working set and its factorisation, kept between solves (the warm start).
  int q_eq_ = 0, q_ = 0;
  std::vector<int> ws_;             // position → equality (pos < q_eq_) or inequality index
  std::vector<char> in_ws_, mark_;  // per inequality
  std::vector<char> skip_;          // per inequality: dependent on W and consistent with it
  std::vector<int> skipped_;        // the inequalities with skip_ set
  Eigen::MatrixXd J_, R_;
  long updates_ = 0, updates_since_refresh_ = 0, refresh_limit_ = 0;
  double z_cap_ = 0;                // 1e6·S: cap on ‖z‖ in the tolerances and on a step
  double z_size() const { return std::min(z_.norm(), z_cap_); }  // ‖z‖ in the tolerances
  // Workspace.
  Eigen::VectorXd z_, lambda_, d_, r_, g_, y_, dz_, Az_;
  Eigen::VectorXd hv_, hw_;  // the Householder vector of add_row and J₂v
};

// One-shot solve (cold start). A_eq / A_in may be 0×n or 0×0 for none.
QpResult solve_qp(const Eigen::MatrixXd& H, const Eigen::VectorXd& f, const Eigen::MatrixXd& A_eq,
                  const Eigen::VectorXd& b_eq, const Eigen::MatrixXd& A_in,
                  const Eigen::VectorXd& b_in);

}  // namespace flexlab
