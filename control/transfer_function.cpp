#include "control/transfer_function.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "control/interconnect.h"
#include "control/matrix_checks.h"

namespace flexlab {

namespace {

/// Drops leading zeros; checks finite and non-empty.
std::vector<double> trimmed(const std::vector<double>& p, const char* name) {
  const char* where = "transfer_function";
  if (p.empty()) fail_argument(where, std::string(name) + ": no coefficients");
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!std::isfinite(p[i])) fail_argument(where, std::string(name) + "[" + std::to_string(i) + "] is not finite");
  std::size_t first = 0;
  while (first < p.size() && p[first] == 0) ++first;
  return {p.begin() + static_cast<long>(first), p.end()};
}

}  // namespace

StateSpace transfer_function(const std::vector<double>& num, const std::vector<double>& den, double Ts) {
  const char* where = "transfer_function";
  const std::vector<double> a = trimmed(den, "den");
  if (a.empty()) fail_argument(where, "den: all coefficients are zero");
  std::vector<double> b = trimmed(num, "num");
  if (b.size() > a.size())
    fail_argument(where, "num: degree " + std::to_string(b.size() - 1) + " above den's " +
                             std::to_string(a.size() - 1) + " (improper)");
  if (a.size() > 200) fail_argument(where, "den: degree above 200");
  const int n = static_cast<int>(a.size()) - 1;
  std::vector<double> bt(a.size(), 0.0);
  for (std::size_t i = 0; i < b.size(); ++i) bt[a.size() - b.size() + i] = b[i] / a[0];
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n), B(n, 1), C = Eigen::MatrixXd::Zero(1, n), D(1, 1);
  D(0, 0) = bt[0];
  for (int i = 0; i < n; ++i) {
    const double ai = a[static_cast<std::size_t>(i) + 1] / a[0];
    A(i, 0) = -ai;
    if (i + 1 < n) A(i, i + 1) = 1;
    B(i, 0) = bt[static_cast<std::size_t>(i) + 1] - ai * bt[0];
  }
  if (n > 0) C(0, 0) = 1;
  return state_space(A, B, C, D, Ts);
}

std::vector<double> poly_from_roots(const std::vector<double>& roots) {
  std::vector<double> p = {1.0};
  for (double r : roots) {
    if (!std::isfinite(r)) fail_argument("poly_from_roots", "roots: a root is not finite");
    std::vector<double> q(p.size() + 1, 0.0);
    for (std::size_t i = 0; i < p.size(); ++i) {
      q[i] += p[i];
      q[i + 1] -= r * p[i];
    }
    p = q;
  }
  return p;
}

StateSpace diagonal_repeat(const StateSpace& w, int n) {
  validate(w, "diagonal_repeat", "w");
  if (n < 1 || n > 1000) fail_argument("diagonal_repeat", "n: must be 1 … 1000, is " + std::to_string(n));
  StateSpace r = w;
  for (int i = 1; i < n; ++i) r = append(r, w);
  return r;
}

}  // namespace flexlab
