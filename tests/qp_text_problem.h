// A QP in the plain text format of the public MPC benchmark problems (tests/data/qp/README.md):
//     line 1: n m_in m_eq
//     then, row-major: P (n×n), q (n), G (m_in×n), h (m_in), A (m_eq×n), b (m_eq)
// for  minimise ½xᵀPx + qᵀx  subject to  Gx ≤ h, Ax = b  — in QpSolver's names
// (control/qp_solver.h) H = P, f = q, A_in = G, b_in = h, A_eq = A, b_eq = b. Used by
// the solver's tests and by the flexlab_qp_problems bench.
#pragma once

#include <Eigen/Dense>
#include <fstream>
#include <stdexcept>
#include <string>

#include "control/qp_solver.h"

namespace flexlab::test {

struct TextQp {
  std::string name;
  Eigen::MatrixXd H, A_eq, A_in;
  Eigen::VectorXd f, b_eq, b_in;
};

/// Reads the file; std::runtime_error naming the file and what is wrong.
inline TextQp read_text_qp(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  long n = -1, m_in = -1, m_eq = -1;
  if (!(in >> n >> m_in >> m_eq) || n < 1 || m_in < 0 || m_eq < 0 || n > 100000 || m_in > 1000000 ||
      m_eq > 100000)
    throw std::runtime_error(path + ": line 1 must be 'n m_in m_eq' (n >= 1)");
  auto read = [&](const char* what, Eigen::Index rows, Eigen::Index cols) {
    Eigen::MatrixXd M(rows, cols);
    for (Eigen::Index i = 0; i < rows; ++i)
      for (Eigen::Index j = 0; j < cols; ++j)
        if (!(in >> M(i, j))) throw std::runtime_error(path + ": " + what + " is short (" + std::to_string(rows) + "x" + std::to_string(cols) + " expected)");
    return M;
  };
  TextQp p;
  const std::size_t slash = path.find_last_of('/');
  p.name = path.substr(slash == std::string::npos ? 0 : slash + 1);
  if (const std::size_t dot = p.name.rfind('.'); dot != std::string::npos) p.name.resize(dot);
  p.H = read("P", n, n);
  p.f = read("q", n, 1);
  p.A_in = read("G", m_in, n);
  p.b_in = read("h", m_in, 1);
  p.A_eq = read("A", m_eq, n);
  p.b_eq = read("b", m_eq, 1);
  double extra = 0;
  if (in >> extra) throw std::runtime_error(path + ": more numbers than n, m_in, m_eq call for");
  return p;
}

/// The benchmark's three residuals of a solution (z, λ_eq, λ_in), in its absolute form:
/// primal max(‖A_eq z − b_eq‖∞, ‖max(A_in z − b_in, 0)‖∞), dual ‖Hz + f + A_eqᵀλ_eq + A_inᵀλ_in‖∞,
/// duality gap |zᵀHz + fᵀz + b_eqᵀλ_eq + b_inᵀλ_in|.
struct QpResiduals {
  double primal = 0, dual = 0, gap = 0;
};
inline QpResiduals qp_residuals(const TextQp& p, const QpResult& r) {
  QpResiduals res;
  if (p.A_eq.rows() > 0) res.primal = (p.A_eq * r.z - p.b_eq).lpNorm<Eigen::Infinity>();
  if (p.A_in.rows() > 0) res.primal = std::max(res.primal, (p.A_in * r.z - p.b_in).cwiseMax(0.0).maxCoeff());
  Eigen::VectorXd g = p.H * r.z + p.f;
  if (p.A_eq.rows() > 0) g += p.A_eq.transpose() * r.lambda_eq;
  if (p.A_in.rows() > 0) g += p.A_in.transpose() * r.lambda_in;
  res.dual = g.lpNorm<Eigen::Infinity>();
  double gap = r.z.dot(p.H * r.z) + p.f.dot(r.z);
  if (p.b_eq.size() > 0) gap += p.b_eq.dot(r.lambda_eq);
  if (p.b_in.size() > 0) gap += p.b_in.dot(r.lambda_in);
  res.gap = std::abs(gap);
  return res;
}

}  // namespace flexlab::test
