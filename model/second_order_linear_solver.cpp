#include "model/second_order_linear_solver.h"

#include <nvector/nvector_serial.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>
#include <cstddef>
#include <new>
#include <utility>
#include <vector>

namespace flexlab {

namespace {

// Column-major view of the dense 2m × 2m matrix.
Eigen::Map<Eigen::MatrixXd> full(SUNMatrix A) { return {SM_DATA_D(A), SM_ROWS_D(A), SM_COLUMNS_D(A)}; }

struct Content {
  explicit Content(int m_) : m(m_), LU(m_, m_), piv(m_), rhs(m_) {}
  int m;
  double gamma = 0.0;
  Eigen::MatrixXd LU;  // R = P⁻¹ L U, unit L below the diagonal
  std::vector<int> piv;
  Eigen::VectorXd rhs;
  sunindextype last_flag = 0;
};

// In-place LU with partial pivoting (right-looking, column-major): for the
// sizes here (tens) plain loops beat a blocked factorization. Returns the
// 1-based column of a zero pivot, 0 if none.
int lu_factor(Eigen::MatrixXd& A, std::vector<int>& piv) {
  const int m = static_cast<int>(A.rows());
  double* a = A.data();
  for (int k = 0; k < m; ++k) {
    double* ck = a + static_cast<std::ptrdiff_t>(k) * m;
    int p = k;
    for (int i = k + 1; i < m; ++i)
      if (std::abs(ck[i]) > std::abs(ck[p])) p = i;
    piv[k] = p;
    if (!(std::abs(ck[p]) > 0.0)) return k + 1;
    if (p != k)
      for (int j = 0; j < m; ++j) std::swap(a[static_cast<std::ptrdiff_t>(j) * m + k], a[static_cast<std::ptrdiff_t>(j) * m + p]);
    const double inv = 1.0 / ck[k];
    for (int i = k + 1; i < m; ++i) ck[i] *= inv;
    for (int j = k + 1; j < m; ++j) {
      double* cj = a + static_cast<std::ptrdiff_t>(j) * m;
      const double f = cj[k];
      if (f == 0.0) continue;
      for (int i = k + 1; i < m; ++i) cj[i] -= f * ck[i];
    }
  }
  return 0;
}

// Solves (P⁻¹ L U) x = b in place.
void lu_solve(const Eigen::MatrixXd& A, const std::vector<int>& piv, double* b) {
  const int m = static_cast<int>(A.rows());
  const double* a = A.data();
  for (int k = 0; k < m; ++k) std::swap(b[k], b[piv[k]]);
  for (int k = 0; k < m; ++k) {  // L y = b, column by column
    const double* ck = a + static_cast<std::ptrdiff_t>(k) * m;
    const double bk = b[k];
    for (int i = k + 1; i < m; ++i) b[i] -= ck[i] * bk;
  }
  for (int k = m - 1; k >= 0; --k) {  // U x = y
    const double* ck = a + static_cast<std::ptrdiff_t>(k) * m;
    b[k] /= ck[k];
    const double bk = b[k];
    for (int i = 0; i < k; ++i) b[i] -= ck[i] * bk;
  }
}

Content& content(SUNLinearSolver S) { return *static_cast<Content*>(S->content); }

SUNLinearSolver_Type get_type(SUNLinearSolver) { return SUNLINEARSOLVER_DIRECT; }
SUNLinearSolver_ID get_id(SUNLinearSolver) { return SUNLINEARSOLVER_CUSTOM; }
sunindextype last_flag(SUNLinearSolver S) { return content(S).last_flag; }
int initialize(SUNLinearSolver S) {
  content(S).last_flag = SUNLS_SUCCESS;
  return SUNLS_SUCCESS;
}

int setup(SUNLinearSolver S, SUNMatrix A) {
  Content& c = content(S);
  const int m = c.m;
  if (SUNMatGetID(A) != SUNMATRIX_DENSE || SM_ROWS_D(A) != 2 * m || SM_COLUMNS_D(A) != 2 * m) {
    c.last_flag = SUNLS_ILL_INPUT;
    return SUNLS_ILL_INPUT;
  }
  const auto N = full(A);
  c.gamma = -N(m, 0);
  c.LU = N.topLeftCorner(m, m);
  c.last_flag = lu_factor(c.LU, c.piv);
  // A zero pivot is recoverable: CVODE retries with a smaller step.
  return c.last_flag == 0 ? SUNLS_SUCCESS : SUNLS_LUFACT_FAIL;
}

int solve(SUNLinearSolver S, SUNMatrix A, N_Vector x, N_Vector b, realtype) {
  Content& c = content(S);
  const int m = c.m;
  const auto N = full(A);
  Eigen::Map<const Eigen::VectorXd> bv(NV_DATA_S(b), m), bp(NV_DATA_S(b) + m, m);
  Eigen::Map<Eigen::VectorXd> xv(NV_DATA_S(x), m), xp(NV_DATA_S(x) + m, m);
  c.rhs = bv;
  c.rhs.noalias() -= N.topRightCorner(m, m) * bp;
  lu_solve(c.LU, c.piv, c.rhs.data());
  xp = bp + c.gamma * c.rhs;  // x may alias b: dp first, it still reads b_p
  xv = c.rhs;
  c.last_flag = SUNLS_SUCCESS;
  return SUNLS_SUCCESS;
}

int space(SUNLinearSolver S, long* lenrw, long* leniw) {
  const int m = content(S).m;
  *lenrw = 1L * m * m + m + 1;
  *leniw = m;
  return SUNLS_SUCCESS;
}

int free_solver(SUNLinearSolver S) {
  if (!S) return SUNLS_SUCCESS;
  delete static_cast<Content*>(S->content);
  S->content = nullptr;
  SUNLinSolFreeEmpty(S);
  return SUNLS_SUCCESS;
}

}  // namespace

void second_order_newton_matrix(const Eigen::Ref<const Eigen::MatrixXd>& Jtop, double gamma, SUNMatrix A) {
  const Eigen::Index m = Jtop.rows();
  auto N = full(A);
  N.topLeftCorner(m, m) = -gamma * Jtop.leftCols(m) - (gamma * gamma) * Jtop.rightCols(m);
  N.topLeftCorner(m, m).diagonal().array() += 1.0;
  N.topRightCorner(m, m) = -gamma * Jtop.rightCols(m);
  N(m, 0) = -gamma;
}

SUNLinearSolver second_order_linear_solver(int m, SUNContext ctx) {
  if (m < 1) return nullptr;
  SUNLinearSolver S = SUNLinSolNewEmpty(ctx);
  if (!S) return nullptr;
  try {
    S->content = new Content(m);
  } catch (const std::bad_alloc&) {
    SUNLinSolFreeEmpty(S);
    return nullptr;
  }
  S->ops->gettype = get_type;
  S->ops->getid = get_id;
  S->ops->initialize = initialize;
  S->ops->setup = setup;
  S->ops->solve = solve;
  S->ops->lastflag = last_flag;
  S->ops->space = space;
  S->ops->free = free_solver;
  return S;
}

}  // namespace flexlab
