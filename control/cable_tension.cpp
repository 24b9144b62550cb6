// Cable tension calculation (thesis eqs. 7-1, 7-2): the solution line
// T(λ) = T_p + N λ of S T = F from a column-pivoted QR of Sᵀ, the interval of λ
// the tension limits leave, and the choice of λ (closed form, minimum norm,
// maximum margin). Small S (n ≤ 6) is factored in fixed-capacity storage, so a
// call allocates nothing once `out` has its sizes.
#include "control/cable_tension.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace flexlab {

namespace {

using Eigen::Dynamic;
using Eigen::Index;

// Largest wrench size factored without heap storage (a spatial robot: n = 6, m = 7).
constexpr int kMaxStackWrench = 6;
// S is rank deficient when its smallest QR pivot is below this fraction of the largest.
constexpr double kRankTolerance = 1e-12;

[[noreturn]] void argument_error(const char* field, const std::string& what) {
  throw std::invalid_argument(std::string(field) + ": " + what);
}

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

void check_arguments(const Eigen::MatrixXd& S, const Eigen::VectorXd& F, const TensionLimits& limits) {
  const Index n = S.rows();
  if (n < 1 || S.cols() != n + 1) {
    argument_error("S", "is " + std::to_string(S.rows()) + "x" + std::to_string(S.cols()) +
                            ", expected n x (n + 1) with n >= 1 (one cable more than wrench entries)");
  }
  for (Index j = 0; j < S.cols(); ++j) {
    for (Index i = 0; i < n; ++i) {
      if (!std::isfinite(S(i, j))) {
        argument_error("S", "entry (" + std::to_string(i) + ", " + std::to_string(j) + ") is " +
                                num(S(i, j)) + ", must be finite");
      }
    }
  }
  if (F.size() != n) {
    argument_error("F", "has " + std::to_string(F.size()) + " entries, expected " + std::to_string(n) +
                            " (the rows of S)");
  }
  for (Index i = 0; i < n; ++i) {
    if (!std::isfinite(F[i])) argument_error("F", "entry " + std::to_string(i) + " is " + num(F[i]) + ", must be finite");
  }
  if (!std::isfinite(limits.t_min) || !std::isfinite(limits.t_max)) {
    argument_error("limits", "t_min = " + num(limits.t_min) + " and t_max = " + num(limits.t_max) +
                                 " must be finite");
  }
  if (limits.t_min < 0) argument_error("limits", "t_min must be >= 0, got " + num(limits.t_min));
  if (!(limits.t_max > limits.t_min)) {
    argument_error("limits", "t_max must be > t_min = " + num(limits.t_min) + ", got " + num(limits.t_max));
  }
}

// The solution line of S T = F: Sᵀ P = Q R (column pivoting), so Pᵀ S = Rᵀ Q₁ᵀ and
//   T_p = Q₁ R⁻ᵀ Pᵀ F  (in the row space of S: the minimum-norm solution),
//   N   = the last column of Q (orthogonal to the row space: the kernel, unit length).
// MaxM, MaxN bound the sizes at compile time (Dynamic: heap storage).
template <int MaxM, int MaxN>
void solution_line(const Eigen::MatrixXd& S, const Eigen::VectorXd& F, Eigen::VectorXd& T_p,
                   Eigen::VectorXd& N) {
  using TransposedS = Eigen::Matrix<double, Dynamic, Dynamic, Eigen::ColMajor, MaxM, MaxN>;
  using CableVector = Eigen::Matrix<double, Dynamic, 1, Eigen::ColMajor, MaxM, 1>;
  using WrenchVector = Eigen::Matrix<double, Dynamic, 1, Eigen::ColMajor, MaxN, 1>;
  const Index n = S.rows(), m = S.cols();

  const TransposedS St = S.transpose();
  const Eigen::ColPivHouseholderQR<TransposedS> qr(St);
  const double largest_pivot = std::abs(qr.matrixQR()(0, 0));
  const double smallest_pivot = std::abs(qr.matrixQR()(n - 1, n - 1));
  if (!(smallest_pivot > kRankTolerance * largest_pivot)) {
    argument_error("S", "must have full row rank " + std::to_string(n) + " (QR pivots " +
                            num(largest_pivot) + " ... " + num(smallest_pivot) + ": rank deficient)");
  }

  WrenchVector z = qr.colsPermutation().transpose() * F;
  qr.matrixQR().topLeftCorner(n, n).template triangularView<Eigen::Upper>().transpose().solveInPlace(z);
  CableVector w = CableVector::Zero(m);
  w.head(n) = z;
  w.applyOnTheLeft(qr.householderQ());
  T_p = w;

  w.setZero();
  w[m - 1] = 1.0;
  w.applyOnTheLeft(qr.householderQ());
  N = w / w.norm();
}

// Σ N_i ≥ 0 (raising λ does not lower the total tension); a zero sum (a kernel
// balanced in sign) is settled by making the first non-zero entry positive.
void orient_kernel(Eigen::VectorXd& N) {
  double sum = N.sum();
  if (sum == 0.0) {
    for (Index i = 0; i < N.size() && sum == 0.0; ++i) sum = N[i];
  }
  if (sum < 0.0) N = -N;
}

// λ ∈ [lo, hi] = ∩_i { t_min ≤ T_p,i + N_i λ ≤ t_max }. A cable with N_i = 0 bounds
// nothing, unless T_p,i breaks a limit: then the interval is empty (lo = +∞, hi = −∞).
void feasible_interval(const Eigen::VectorXd& T_p, const Eigen::VectorXd& N, const TensionLimits& limits,
                       double& lo, double& hi) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  lo = -inf;
  hi = inf;
  for (Index i = 0; i < N.size(); ++i) {
    if (N[i] == 0.0) {
      if (T_p[i] < limits.t_min || T_p[i] > limits.t_max) {
        lo = inf;
        hi = -inf;
        return;
      }
      continue;
    }
    const double a = (limits.t_min - T_p[i]) / N[i], b = (limits.t_max - T_p[i]) / N[i];
    lo = std::max(lo, std::min(a, b));
    hi = std::min(hi, std::max(a, b));
  }
}

// The λ maximizing the margin g(λ) = min_i min(T_p,i + N_i λ − t_min, t_max − T_p,i − N_i λ),
// a concave piecewise-linear function: the minimum of 2m lines ℓ_k(λ) = c_k + s_k λ, half
// rising (s_k > 0), half falling (s_k < 0), plus constants for cables with N_i = 0.
// max_λ min_k ℓ_k is a linear program in (λ, g) with two unknowns, so its optimum is fixed
// by two constraints: one rising line p and one falling line q, met at
//   λ_pq = (c_q − c_p) / (s_p − s_q),   value v_pq = ℓ_p(λ_pq).
// Every such pair bounds the optimum from above (max min over all lines ≤ max min over two),
// and the pair with the smallest v_pq attains it: at its λ no other line is lower (a rising
// line lower there would cross q below v_pq, a falling one would cross p below it). So the
// optimum is the crossing of the pair with the smallest value — exact, O(m²) for m cables.
// The constant lines only cap the value; they do not move the maximizer.
double max_margin_lambda(const Eigen::VectorXd& T_p, const Eigen::VectorXd& N, const TensionLimits& limits) {
  const Index m = N.size();
  double best_value = std::numeric_limits<double>::infinity(), best_lambda = 0.0;
  // Line of cable i: lower limit (T_i − t_min: c = T_p,i − t_min, s = N_i) or upper
  // limit (t_max − T_i: c = t_max − T_p,i, s = −N_i).
  auto line = [&](Index k, double& c, double& s) {
    const Index i = k / 2;
    if (k % 2 == 0) {
      c = T_p[i] - limits.t_min;
      s = N[i];
    } else {
      c = limits.t_max - T_p[i];
      s = -N[i];
    }
  };
  for (Index p = 0; p < 2 * m; ++p) {
    double cp, sp;
    line(p, cp, sp);
    if (!(sp > 0.0)) continue;
    for (Index q = 0; q < 2 * m; ++q) {
      double cq, sq;
      line(q, cq, sq);
      if (!(sq < 0.0)) continue;
      const double lambda = (cq - cp) / (sp - sq);
      const double value = cp + sp * lambda;
      if (value < best_value) {
        best_value = value;
        best_lambda = lambda;
      }
    }
  }
  return best_lambda;
}

}  // namespace

TensionMethod tension_method_from_string(const std::string& s, const std::string& path) {
  if (s == "closed_form") return TensionMethod::closed_form;
  if (s == "minimum_norm") return TensionMethod::minimum_norm;
  if (s == "max_margin") return TensionMethod::max_margin;
  throw std::invalid_argument(path + ": unknown tension method \"" + s +
                              "\" (expected one of: closed_form, minimum_norm, max_margin)");
}

std::string to_string(TensionMethod m) {
  switch (m) {
    case TensionMethod::closed_form: return "closed_form";
    case TensionMethod::minimum_norm: return "minimum_norm";
    case TensionMethod::max_margin: return "max_margin";
  }
  return "unknown";
}

void cable_tensions(const Eigen::MatrixXd& S, const Eigen::VectorXd& F, const TensionLimits& limits,
                    TensionMethod method, CableTensions& out) {
  check_arguments(S, F, limits);
  if (S.rows() <= kMaxStackWrench) {
    solution_line<kMaxStackWrench + 1, kMaxStackWrench>(S, F, out.T_p, out.N);
  } else {
    solution_line<Dynamic, Dynamic>(S, F, out.T_p, out.N);
  }
  orient_kernel(out.N);
  feasible_interval(out.T_p, out.N, limits, out.lambda_lo, out.lambda_hi);
  out.feasible = out.lambda_lo <= out.lambda_hi;

  if (!out.feasible) {
    out.lambda = max_margin_lambda(out.T_p, out.N, limits);
  } else {
    switch (method) {
      case TensionMethod::closed_form:  // Σ T_i is non-decreasing in λ (Σ N_i ≥ 0): least total tension
        out.lambda = out.lambda_lo;
        break;
      case TensionMethod::minimum_norm:  // ‖T(λ)‖² = ‖T_p‖² + λ² (T_p ⟂ N): λ = 0, clamped
        out.lambda = std::clamp(0.0, out.lambda_lo, out.lambda_hi);
        break;
      case TensionMethod::max_margin:
        out.lambda = std::clamp(max_margin_lambda(out.T_p, out.N, limits), out.lambda_lo, out.lambda_hi);
        break;
    }
  }

  out.T = out.T_p + out.N * out.lambda;
  double margin = std::numeric_limits<double>::infinity();
  for (Index i = 0; i < out.T.size(); ++i) {
    margin = std::min(margin, std::min(out.T[i] - limits.t_min, limits.t_max - out.T[i]));
  }
  out.margin = margin;
  out.violation = out.feasible ? 0.0 : std::max(0.0, -margin);
  double residual = 0.0;
  for (Index i = 0; i < S.rows(); ++i) residual = std::max(residual, std::abs(S.row(i).dot(out.T) - F[i]));
  out.residual = residual;
}

CableTensions cable_tensions(const Eigen::MatrixXd& S, const Eigen::VectorXd& F,
                             const TensionLimits& limits, TensionMethod method) {
  CableTensions out;
  cable_tensions(S, F, limits, method, out);
  return out;
}

}  // namespace flexlab
