#include "model/second_order_linear_solver.h"

#include <nvector/nvector_serial.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <Eigen/Dense>
#include <cmath>
#include <new>

namespace flexlab {

namespace {

struct Content {
  explicit Content(int m_) : m(m_), R(m_, m_), rhs(m_), dv(m_), lu(m_) {}
  int m;
  double gamma = 0.0;
  Eigen::MatrixXd R;  // P + γQ
  Eigen::VectorXd rhs, dv;
  Eigen::PartialPivLU<Eigen::MatrixXd> lu;
  sunindextype last_flag = 0;
};

Content& content(SUNLinearSolver S) { return *static_cast<Content*>(S->content); }

SUNLinearSolver_Type get_type(SUNLinearSolver) { return SUNLINEARSOLVER_DIRECT; }
SUNLinearSolver_ID get_id(SUNLinearSolver) { return SUNLINEARSOLVER_CUSTOM; }
sunindextype last_flag(SUNLinearSolver S) { return content(S).last_flag; }
int initialize(SUNLinearSolver S) {
  content(S).last_flag = 0;
  return SUNLS_SUCCESS;
}

// The full matrix, column-major with leading dimension 2m.
Eigen::Map<const Eigen::MatrixXd> full(SUNMatrix A, int m) { return {SM_DATA_D(A), 2 * m, 2 * m}; }

int setup(SUNLinearSolver S, SUNMatrix A) {
  Content& c = content(S);
  const int m = c.m;
  if (SUNMatGetID(A) != SUNMATRIX_DENSE || SM_ROWS_D(A) != 2 * m || SM_COLUMNS_D(A) != 2 * m) {
    c.last_flag = SUNLS_ILL_INPUT;
    return SUNLS_ILL_INPUT;
  }
  const auto N = full(A, m);
  c.gamma = -N(m, 0);
  c.R = N.topLeftCorner(m, m) + c.gamma * N.topRightCorner(m, m);
  c.lu.compute(c.R);
  // A zero pivot: CVODE may retry with a smaller step.
  const auto& LU = c.lu.matrixLU();
  for (int i = 0; i < m; ++i) {
    if (!(std::abs(LU(i, i)) > 0.0)) {
      c.last_flag = i + 1;
      return SUNLS_LUFACT_FAIL;
    }
  }
  c.last_flag = SUNLS_SUCCESS;
  return SUNLS_SUCCESS;
}

int solve(SUNLinearSolver S, SUNMatrix A, N_Vector x, N_Vector b, realtype) {
  Content& c = content(S);
  const int m = c.m;
  const auto N = full(A, m);
  Eigen::Map<const Eigen::VectorXd> bv(NV_DATA_S(b), m), bp(NV_DATA_S(b) + m, m);
  Eigen::Map<Eigen::VectorXd> xv(NV_DATA_S(x), m), xp(NV_DATA_S(x) + m, m);
  c.rhs = bv;
  c.rhs.noalias() -= N.topRightCorner(m, m) * bp;
  c.dv = c.lu.solve(c.rhs);
  xp = bp + c.gamma * c.dv;  // x may alias b: write dp before dv
  xv = c.dv;
  c.last_flag = SUNLS_SUCCESS;
  return SUNLS_SUCCESS;
}

int space(SUNLinearSolver S, long* lenrw, long* leniw) {
  const int m = content(S).m;
  *lenrw = 3L * m * m + 3L * m;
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
