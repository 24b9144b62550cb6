#include "model/ode_cvode.h"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <limits>
#include <string>
#include <utility>

#include "model/second_order_linear_solver.h"

namespace flexlab {

namespace {

std::string fmt_time(double t) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", t);
  return buf;
}

std::string flag_name(int flag) {
  char* name = CVodeGetReturnFlagName(flag);  // malloc'ed by CVODE
  std::string s = name ? name : "CV_UNKNOWN";
  std::free(name);
  return s;
}

const char* nan_or_inf(double v) { return std::isnan(v) ? "NaN" : "Inf"; }

// Weighted sums of squares with four partial sums: SUNDIALS' serial loop is
// one chain of dependent adds, and CVODE takes several norms per step.
sunrealtype wsqrsum_local(N_Vector xv, N_Vector wv) {
  const sunindextype n = NV_LENGTH_S(xv);
  const double* x = NV_DATA_S(xv);
  const double* w = NV_DATA_S(wv);
  double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
  sunindextype i = 0;
  for (; i + 4 <= n; i += 4) {
    const double a = x[i] * w[i], b = x[i + 1] * w[i + 1], c = x[i + 2] * w[i + 2], d = x[i + 3] * w[i + 3];
    s0 += a * a;
    s1 += b * b;
    s2 += c * c;
    s3 += d * d;
  }
  for (; i < n; ++i) s0 += (x[i] * w[i]) * (x[i] * w[i]);
  return (s0 + s1) + (s2 + s3);
}

sunrealtype wrms_norm(N_Vector x, N_Vector w) {
  return std::sqrt(wsqrsum_local(x, w) / static_cast<double>(NV_LENGTH_S(x)));
}

}  // namespace

struct CvodeIntegrator::Impl {
  int n;
  OdeRhs rhs;
  OdeJacobian jac;
  OdeToleranceMap tol_map;
  OdeJacobianValid jac_valid;
  OdeOptions opt;

  SUNContext ctx = nullptr;
  void* mem = nullptr;
  N_Vector y = nullptr;  // wraps x's storage, no copies
  SUNMatrix A = nullptr;
  SUNLinearSolver LS = nullptr;

  Eigen::VectorXd x;
  double t = 0.0;
  Eigen::VectorXd y_tol;  // tol_map's output

  // Counters: CVODE's restart at CVodeReInit, so completed runs go into base.
  OdeStats base;
  long rhs_count = 0;  // every RHS call, including difference-quotient Jacobians
  bool fresh = true;   // no CVode() call since (re)init

  // Second-order mode: the v' rows of J (m × n), kept between Newton setups.
  Eigen::MatrixXd Jfull, Jtop;
  Eigen::VectorXd x_jac;      // where Jtop was made
  bool have_jac = false;
  long steps_at_jac = 0;      // total steps when Jtop was computed
  long etf_seen = 0;          // error-test failures (total) at the last setup
  bool restarted = false;     // reset() since the last setup

  // Failure report, filled by the C callbacks (fixed buffers: nothing may throw there).
  bool failed = false;
  std::exception_ptr user_error;
  char reason[256] = {};
  char cvode_msg[512] = {};

  Impl(int n_, OdeRhs r, OdeOptions o, OdeJacobian j, OdeToleranceMap m, OdeJacobianValid v)
      : n(n_), rhs(std::move(r)), jac(std::move(j)), tol_map(std::move(m)), jac_valid(std::move(v)),
        opt(std::move(o)), x(Eigen::VectorXd::Zero(n_)), y_tol(n_), x_jac(n_) {}

  ~Impl() {
    if (mem) CVodeFree(&mem);
    if (LS) SUNLinSolFree(LS);
    if (A) SUNMatDestroy(A);
    if (y) N_VDestroy(y);
    if (ctx) SUNContext_Free(&ctx);
  }

  void check_setup(int flag, const char* what) const {
    if (flag < 0)
      throw std::runtime_error(std::string("CVODE setup: ") + what + " failed: " + flag_name(flag) +
                               (cvode_msg[0] ? std::string(": ") + cvode_msg : std::string()));
  }

  // Records the first failure seen inside a callback.
  template <class... Args>
  void fail(const char* format, Args... args) {
    if (failed) return;
    failed = true;
    std::snprintf(reason, sizeof reason, format, args...);
  }

  // CVODE's counters since the last (re)init, also in the middle of a CVode() call.
  OdeStats cvode_counters_now() const {
    OdeStats s;
    CVodeGetNumSteps(mem, &s.steps);
    CVodeGetNumErrTestFails(mem, &s.error_test_fails);
    CVodeGetNumNonlinSolvConvFails(mem, &s.nonlinear_conv_fails);
    return s;
  }

  OdeStats cvode_counters() const {
    OdeStats s;
    if (fresh) return s;
    CVodeGetNumSteps(mem, &s.steps);
    CVodeGetNumJacEvals(mem, &s.jac_evals);
    CVodeGetNumNonlinSolvIters(mem, &s.newton_iters);
    CVodeGetNumErrTestFails(mem, &s.error_test_fails);
    CVodeGetNumNonlinSolvConvFails(mem, &s.nonlinear_conv_fails);
    CVodeGetNumLinSolvSetups(mem, &s.linear_setups);
    return s;
  }

  [[noreturn]] void throw_failure(int flag) {
    const std::string where = "last accepted step at t = " + fmt_time(t);
    std::string cv = flag_name(flag);
    if (cvode_msg[0]) cv += std::string(": ") + cvode_msg;
    if (user_error) {
      std::exception_ptr e = std::exchange(user_error, nullptr);
      const std::string head = std::string("CVODE: ") + reason + ": ";
      const std::string tail = " (" + where + ")";
      try {
        std::rethrow_exception(e);
      } catch (const std::exception& inner) {
        std::throw_with_nested(DivergenceError(head + inner.what() + tail));
      } catch (...) {
        std::throw_with_nested(DivergenceError(head + "unknown exception" + tail));
      }
    }
    if (failed) throw DivergenceError(std::string("CVODE: ") + reason + " (" + where + "; " + cv + ")");
    throw DivergenceError("CVODE failed (" + where + "): " + cv);
  }

  static int rhs_cb(sunrealtype t, N_Vector yv, N_Vector ydot, void* data) {
    auto* s = static_cast<Impl*>(data);
    ++s->rhs_count;
    Eigen::Map<const Eigen::VectorXd> xs(NV_DATA_S(yv), s->n);
    Eigen::Map<Eigen::VectorXd> xd(NV_DATA_S(ydot), s->n);
    for (int i = 0; i < s->n; ++i)
      if (!std::isfinite(xs[i])) {
        s->fail("state passed to the RHS has %s in component %d at t = %.9g", nan_or_inf(xs[i]), i, t);
        return -1;
      }
    try {
      s->rhs(t, xs, xd);
    } catch (...) {
      s->user_error = std::current_exception();
      s->fail("RHS threw at t = %.9g", t);
      return -1;
    }
    for (int i = 0; i < s->n; ++i)
      if (!std::isfinite(xd[i])) {
        s->fail("RHS returned %s in component %d at t = %.9g", nan_or_inf(xd[i]), i, t);
        return -1;
      }
    return 0;
  }

  // Forward difference quotients of the v' rows only (second-order systems), with
  // CVODE's own increments (cvLsDenseDQJac): max(√ε|y_j|, minInc/w_j).
  int dq_upper_rows(sunrealtype t, N_Vector yv, N_Vector fy, Eigen::Ref<Eigen::MatrixXd> Jm, N_Vector ewt,
                    N_Vector ftmp) {
    const int m = n / 2;
    CVodeGetErrWeights(mem, ewt);
    double h = 0.0;
    CVodeGetCurrentStep(mem, &h);
    const double uround = std::numeric_limits<double>::epsilon();
    const double fnorm = N_VWrmsNorm(fy, ewt);
    const double min_inc = fnorm != 0.0 ? 1000.0 * std::abs(h) * uround * n * fnorm : 1.0;
    double* y = NV_DATA_S(yv);
    const double* w = NV_DATA_S(ewt);
    Eigen::Map<const Eigen::VectorXd> f0(NV_DATA_S(fy), n), f1(NV_DATA_S(ftmp), n);
    for (int j = 0; j < n; ++j) {
      const double yj = y[j];
      const double inc = std::max(std::sqrt(uround) * std::abs(yj), min_inc / w[j]);
      y[j] = yj + inc;
      const int flag = rhs_cb(t, yv, ftmp, this);
      y[j] = yj;
      if (flag != 0) return flag;
      Jm.col(j).head(m) = (f1.head(m) - f0.head(m)) / inc;
    }
    return 0;
  }

  // J (n × n, zeroed first) from the user's function or, in second-order
  // mode without one, from difference quotients of the v' rows.
  int evaluate_jacobian(sunrealtype t, N_Vector yv, N_Vector fy, Eigen::Ref<Eigen::MatrixXd> Jm, N_Vector tmp1,
                        N_Vector tmp2) {
    Eigen::Map<const Eigen::VectorXd> xs(NV_DATA_S(yv), n);
    try {
      if (jac) {
        jac(t, xs, Jm);
      } else {
        const int flag = dq_upper_rows(t, yv, fy, Jm, tmp1, tmp2);
        if (flag != 0) return flag;
      }
    } catch (...) {
      user_error = std::current_exception();
      fail("Jacobian threw at t = %.9g", t);
      return -1;
    }
    const Eigen::Index rows = opt.second_order ? n / 2 : n;
    for (Eigen::Index j = 0; j < n; ++j)
      for (Eigen::Index i = 0; i < rows; ++i)
        if (!std::isfinite(Jm(i, j))) {
          fail("Jacobian returned %s at (%d, %d) at t = %.9g", nan_or_inf(Jm(i, j)), static_cast<int>(i),
               static_cast<int>(j), t);
          return -1;
        }
    return 0;
  }

  static int jac_cb(sunrealtype t, N_Vector yv, N_Vector fy, SUNMatrix J, void* data, N_Vector tmp1,
                    N_Vector tmp2, N_Vector) {
    auto* s = static_cast<Impl*>(data);
    Eigen::Map<Eigen::MatrixXd> Jm(SM_DATA_D(J), s->n, s->n);  // column-major, zeroed by CVODE
    return s->evaluate_jacobian(t, yv, fy, Jm, tmp1, tmp2);
  }

  // Second-order mode: CVODE's linear-system function. Keeps the v' rows of J
  // itself (CVODE's own copy of the whole J and its I − γJ would cost more
  // than the half-size factorization) and writes R, Q, γ for the solver.
  // jok: CVODE allows the old J. CVODE also asks for a new J at the first
  // setup after a restart and after every error-test failure, where J (a
  // function of the state, not of h) is still good: it is kept then too if
  // younger than the usual age. Not after a Newton failure: then J is redone.
  static int linsys_cb(sunrealtype t, N_Vector yv, N_Vector fy, SUNMatrix A, booleantype jok, booleantype* jcur,
                       sunrealtype gamma, void* data, N_Vector tmp1, N_Vector tmp2, N_Vector) {
    auto* s = static_cast<Impl*>(data);
    const OdeStats c = s->cvode_counters_now();
    const long steps = s->base.steps + c.steps;
    const long etf = s->base.error_test_fails + c.error_test_fails;
    const long max_age = s->opt.max_steps_between_jacobians > 0 ? s->opt.max_steps_between_jacobians : 51;
    const bool cvode_only = s->restarted || etf != s->etf_seen;  // CVODE's reasons, not the Newton iteration's
    Eigen::Map<const Eigen::VectorXd> xs(NV_DATA_S(yv), s->n);
    const bool reuse = s->have_jac && (jok || (cvode_only && steps - s->steps_at_jac < max_age)) &&
                       (!s->jac_valid || s->jac_valid(s->x_jac, xs));
    s->restarted = false;
    s->etf_seen = etf;
    if (reuse) {
      *jcur = SUNFALSE;
    } else {
      s->Jfull.setZero();
      const int flag = s->evaluate_jacobian(t, yv, fy, s->Jfull, tmp1, tmp2);
      if (flag != 0) return flag;
      s->Jtop = s->Jfull.topRows(s->n / 2);
      s->x_jac = xs;
      s->have_jac = true;
      s->steps_at_jac = steps;
      *jcur = SUNTRUE;
    }
    second_order_newton_matrix(s->Jtop, gamma, A);
    return 0;
  }

  // Error weights 1/(rtol |y_i| + atol_i) with y = tol_map(t, x).
  static int ewt_cb(N_Vector xv, N_Vector wv, void* data) {
    auto* s = static_cast<Impl*>(data);
    double t = 0.0;
    CVodeGetCurrentTime(s->mem, &t);
    Eigen::Map<const Eigen::VectorXd> xs(NV_DATA_S(xv), s->n);
    Eigen::Map<Eigen::VectorXd> w(NV_DATA_S(wv), s->n);
    try {
      s->tol_map(t, xs, s->y_tol);
    } catch (...) {
      s->user_error = std::current_exception();
      s->fail("tolerance map threw at t = %.9g", t);
      return -1;
    }
    for (int i = 0; i < s->n; ++i) {
      const double atol = s->opt.atol_vector.size() ? s->opt.atol_vector[i] : s->opt.atol;
      const double d = s->opt.rtol * std::abs(s->y_tol[i]) + atol;
      if (!(d > 0.0) || !std::isfinite(d)) return -1;
      w[i] = 1.0 / d;
    }
    return 0;
  }

  static void err_cb(int code, const char*, const char* function, char* msg, void* data) {
    if (code == CV_WARNING) return;  // warnings are dropped, errors go into the exception
    auto* s = static_cast<Impl*>(data);
    std::snprintf(s->cvode_msg, sizeof s->cvode_msg, "%s: %s", function ? function : "CVODE",
                  msg ? msg : "");
  }
};

CvodeIntegrator::CvodeIntegrator(int n, OdeRhs rhs, OdeOptions opt, OdeJacobian jac, OdeToleranceMap tol_map,
                                 OdeJacobianValid jac_valid) {
  auto bad = [](const std::string& what) { throw std::invalid_argument("CvodeIntegrator: " + what); };
  if (n < 1) bad("n must be >= 1");
  if (!rhs) bad("rhs is empty");
  if (!(opt.rtol >= 0.0) || !std::isfinite(opt.rtol)) bad("rtol must be finite and >= 0");
  if (opt.atol_vector.size() == 0) {
    if (!(opt.atol > 0.0) || !std::isfinite(opt.atol)) bad("atol must be finite and > 0");
  } else {
    if (opt.atol_vector.size() != n) bad("atol_vector must have size n or be empty");
    if (!opt.atol_vector.allFinite() || !(opt.atol_vector.minCoeff() > 0.0))
      bad("atol_vector entries must be finite and > 0");
  }
  if (!(opt.max_step >= 0.0)) bad("max_step must be >= 0");
  if (opt.max_steps < 1) bad("max_steps must be >= 1");
  if (opt.max_order < 1 || opt.max_order > 5) bad("max_order must be in 1..5");
  if (!(opt.divergence_bound > 0.0)) bad("divergence_bound must be > 0");
  if (opt.second_order && n % 2 != 0) bad("second_order needs an even n");
  if (opt.max_steps_between_jacobians < 0) bad("max_steps_between_jacobians must be >= 0");
  if (opt.max_steps_between_setups < 0) bad("max_steps_between_setups must be >= 0");

  impl_ = std::make_unique<Impl>(n, std::move(rhs), std::move(opt), std::move(jac), std::move(tol_map),
                                 std::move(jac_valid));
  Impl& s = *impl_;
  if (SUNContext_Create(nullptr, &s.ctx) != 0) throw std::runtime_error("CVODE setup: SUNContext_Create failed");
  s.mem = CVodeCreate(CV_BDF, s.ctx);
  if (!s.mem) throw std::runtime_error("CVODE setup: CVodeCreate failed");
  s.check_setup(CVodeSetErrHandlerFn(s.mem, &Impl::err_cb, &s), "CVodeSetErrHandlerFn");
  s.y = N_VMake_Serial(n, s.x.data(), s.ctx);
  if (!s.y) throw std::runtime_error("CVODE setup: N_VMake_Serial failed");
  s.y->ops->nvwrmsnorm = wrms_norm;  // CVODE's vectors are clones of y: they inherit these
  s.y->ops->nvwsqrsumlocal = wsqrsum_local;
  s.check_setup(CVodeInit(s.mem, &Impl::rhs_cb, 0.0, s.y), "CVodeInit");
  s.check_setup(CVodeSetUserData(s.mem, &s), "CVodeSetUserData");
  if (s.tol_map) {
    s.check_setup(CVodeWFtolerances(s.mem, &Impl::ewt_cb), "CVodeWFtolerances");
  } else if (s.opt.atol_vector.size() == 0) {
    s.check_setup(CVodeSStolerances(s.mem, s.opt.rtol, s.opt.atol), "CVodeSStolerances");
  } else {
    N_Vector av = N_VMake_Serial(n, s.opt.atol_vector.data(), s.ctx);  // CVODE copies it
    if (!av) throw std::runtime_error("CVODE setup: N_VMake_Serial failed");
    const int flag = CVodeSVtolerances(s.mem, s.opt.rtol, av);
    N_VDestroy(av);
    s.check_setup(flag, "CVodeSVtolerances");
  }
  s.A = SUNDenseMatrix(n, n, s.ctx);
  if (!s.A) throw std::runtime_error("CVODE setup: SUNDenseMatrix failed");
  s.LS = s.opt.second_order ? second_order_linear_solver(n / 2, s.ctx) : SUNLinSol_Dense(s.y, s.A, s.ctx);
  if (!s.LS) throw std::runtime_error("CVODE setup: creating the linear solver failed");
  s.check_setup(CVodeSetLinearSolver(s.mem, s.LS, s.A), "CVodeSetLinearSolver");
  if (s.opt.second_order) {
    s.Jfull.resize(n, n);
    s.Jtop.resize(n / 2, n);
    s.check_setup(CVodeSetLinSysFn(s.mem, &Impl::linsys_cb), "CVodeSetLinSysFn");
  } else if (s.jac) {
    s.check_setup(CVodeSetJacFn(s.mem, &Impl::jac_cb), "CVodeSetJacFn");
  }
  if (s.opt.max_steps_between_setups > 0)
    s.check_setup(CVodeSetLSetupFrequency(s.mem, s.opt.max_steps_between_setups), "CVodeSetLSetupFrequency");
  if (s.opt.max_steps_between_jacobians > 0)
    s.check_setup(CVodeSetJacEvalFrequency(s.mem, s.opt.max_steps_between_jacobians), "CVodeSetJacEvalFrequency");
  if (s.opt.max_step > 0.0) s.check_setup(CVodeSetMaxStep(s.mem, s.opt.max_step), "CVodeSetMaxStep");
  if (s.opt.max_order != 5) s.check_setup(CVodeSetMaxOrd(s.mem, s.opt.max_order), "CVodeSetMaxOrd");
  if (s.opt.stability_limit_detection) s.check_setup(CVodeSetStabLimDet(s.mem, SUNTRUE), "CVodeSetStabLimDet");
}

CvodeIntegrator::~CvodeIntegrator() = default;
CvodeIntegrator::CvodeIntegrator(CvodeIntegrator&&) noexcept = default;
CvodeIntegrator& CvodeIntegrator::operator=(CvodeIntegrator&&) noexcept = default;

void CvodeIntegrator::reset(double t0, const Eigen::VectorXd& x0, double initial_step) {
  Impl& s = *impl_;
  if (!(initial_step >= 0) || !std::isfinite(initial_step))
    throw std::invalid_argument("CvodeIntegrator::reset: initial_step must be >= 0");
  if (x0.size() != s.n)
    throw std::invalid_argument("CvodeIntegrator::reset: x0 has size " + std::to_string(x0.size()) +
                                ", expected " + std::to_string(s.n));
  if (!x0.allFinite()) throw std::invalid_argument("CvodeIntegrator::reset: x0 is not finite");
  if (!std::isfinite(t0)) throw std::invalid_argument("CvodeIntegrator::reset: t0 is not finite");
  const OdeStats c = s.cvode_counters();
  s.base.steps += c.steps;
  s.base.jac_evals += c.jac_evals;
  s.base.newton_iters += c.newton_iters;
  s.base.error_test_fails += c.error_test_fails;
  s.base.nonlinear_conv_fails += c.nonlinear_conv_fails;
  s.base.linear_setups += c.linear_setups;
  if (x0 != s.x) s.have_jac = false;  // a new state: the old Jacobian means nothing
  s.restarted = true;
  s.x = x0;  // same size: no reallocation, y still wraps x
  s.t = t0;
  s.cvode_msg[0] = '\0';
  s.check_setup(CVodeReInit(s.mem, t0, s.y), "CVodeReInit");
  s.check_setup(CVodeSetInitStep(s.mem, initial_step), "CVodeSetInitStep");
  s.fresh = true;
}

void CvodeIntegrator::advance_to(double t_out) {
  Impl& s = *impl_;
  if (!(t_out >= s.t))
    throw std::invalid_argument("CvodeIntegrator::advance_to: t_out = " + fmt_time(t_out) +
                                " is before time() = " + fmt_time(s.t));
  // Nothing to do closer than CVODE's round-off distance (it would refuse to start).
  const double uround = std::numeric_limits<double>::epsilon();
  if (t_out - s.t <= 2.0 * uround * std::max(std::abs(s.t), std::abs(t_out))) return;

  s.failed = false;
  s.user_error = nullptr;
  s.cvode_msg[0] = '\0';
  int flag = CVodeSetStopTime(s.mem, t_out);
  if (flag < 0) s.throw_failure(flag);

  // One internal step per call so every accepted step is checked against the bound;
  // the stop time keeps the last step from passing t_out.
  const double bound = s.opt.divergence_bound;
  for (long taken = 0;;) {
    sunrealtype tret = s.t;
    flag = CVode(s.mem, t_out, s.y, &tret, CV_ONE_STEP);
    s.fresh = false;
    s.t = tret;
    if (flag < 0) s.throw_failure(flag);
    for (int i = 0; i < s.n; ++i) {
      const double a = std::abs(s.x[i]);
      if (!(a <= bound)) {
        char buf[200];
        if (std::isfinite(a))
          std::snprintf(buf, sizeof buf, "CVODE: |x_%d| = %.6g exceeds divergence_bound = %.6g at t = %.9g", i, a,
                        bound, s.t);
        else
          std::snprintf(buf, sizeof buf, "CVODE: state has %s in component %d at t = %.9g", nan_or_inf(s.x[i]), i,
                        s.t);
        throw DivergenceError(buf);
      }
    }
    if (flag == CV_TSTOP_RETURN) break;
    if (++taken >= s.opt.max_steps)
      throw DivergenceError("CVODE: max_steps = " + std::to_string(s.opt.max_steps) + " taken before t_out = " +
                            fmt_time(t_out) + " (reached t = " + fmt_time(s.t) + ")");
  }
  s.t = t_out;  // CVODE returns exactly the stop time
}

int CvodeIntegrator::size() const { return impl_->n; }
double CvodeIntegrator::time() const { return impl_->t; }
const Eigen::VectorXd& CvodeIntegrator::state() const { return impl_->x; }

double CvodeIntegrator::last_step() const {
  double h = 0.0;
  if (impl_->mem) CVodeGetLastStep(impl_->mem, &h);
  return h;
}

OdeStats CvodeIntegrator::stats() const {
  const Impl& s = *impl_;
  const OdeStats c = s.cvode_counters();
  OdeStats r = s.base;
  r.steps += c.steps;
  r.rhs_evals = s.rhs_count;
  r.jac_evals += c.jac_evals;
  r.newton_iters += c.newton_iters;
  r.error_test_fails += c.error_test_fails;
  r.nonlinear_conv_fails += c.nonlinear_conv_fails;
  r.linear_setups += c.linear_setups;
  return r;
}

}  // namespace flexlab
