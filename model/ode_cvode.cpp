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

}  // namespace

struct CvodeIntegrator::Impl {
  int n;
  OdeRhs rhs;
  OdeJacobian jac;
  OdeOptions opt;

  SUNContext ctx = nullptr;
  void* mem = nullptr;
  N_Vector y = nullptr;  // wraps x's storage, no copies
  SUNMatrix A = nullptr;
  SUNLinearSolver LS = nullptr;

  Eigen::VectorXd x;
  double t = 0.0;

  // Counters: CVODE's restart at CVodeReInit, so completed runs go into base.
  OdeStats base;
  long rhs_count = 0;  // every RHS call, including difference-quotient Jacobians
  bool fresh = true;   // no CVode() call since (re)init
  double short_step = 0.0;  // > 0: the next internal step ends at t + short_step

  // Failure report, filled by the C callbacks (fixed buffers: nothing may throw there).
  bool failed = false;
  std::exception_ptr user_error;
  char reason[256] = {};
  char cvode_msg[512] = {};

  Impl(int n_, OdeRhs r, OdeOptions o, OdeJacobian j)
      : n(n_), rhs(std::move(r)), jac(std::move(j)), opt(std::move(o)), x(Eigen::VectorXd::Zero(n_)) {}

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
  int dq_upper_rows(sunrealtype t, N_Vector yv, N_Vector fy, Eigen::Map<Eigen::MatrixXd>& Jm, N_Vector ewt,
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

  static int jac_cb(sunrealtype t, N_Vector yv, N_Vector fy, SUNMatrix J, void* data, N_Vector tmp1,
                    N_Vector tmp2, N_Vector) {
    auto* s = static_cast<Impl*>(data);
    Eigen::Map<const Eigen::VectorXd> xs(NV_DATA_S(yv), s->n);
    Eigen::Map<Eigen::MatrixXd> Jm(SM_DATA_D(J), s->n, s->n);  // column-major, zeroed by CVODE
    try {
      if (s->jac) {
        s->jac(t, xs, Jm);
      } else {
        const int flag = s->dq_upper_rows(t, yv, fy, Jm, tmp1, tmp2);
        if (flag != 0) return flag;
      }
    } catch (...) {
      s->user_error = std::current_exception();
      s->fail("Jacobian threw at t = %.9g", t);
      return -1;
    }
    if (s->opt.second_order) {
      const int m = s->n / 2;
      Jm.bottomRows(m).setZero();
      Jm.bottomLeftCorner(m, m).setIdentity();
    }
    for (Eigen::Index k = 0; k < Jm.size(); ++k)
      if (!std::isfinite(Jm.data()[k])) {
        s->fail("Jacobian returned %s at (%d, %d) at t = %.9g", nan_or_inf(Jm.data()[k]),
                static_cast<int>(k % s->n), static_cast<int>(k / s->n), t);
        return -1;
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

CvodeIntegrator::CvodeIntegrator(int n, OdeRhs rhs, OdeOptions opt, OdeJacobian jac) {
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

  impl_ = std::make_unique<Impl>(n, std::move(rhs), std::move(opt), std::move(jac));
  Impl& s = *impl_;
  if (SUNContext_Create(nullptr, &s.ctx) != 0) throw std::runtime_error("CVODE setup: SUNContext_Create failed");
  s.mem = CVodeCreate(CV_BDF, s.ctx);
  if (!s.mem) throw std::runtime_error("CVODE setup: CVodeCreate failed");
  s.check_setup(CVodeSetErrHandlerFn(s.mem, &Impl::err_cb, &s), "CVodeSetErrHandlerFn");
  s.y = N_VMake_Serial(n, s.x.data(), s.ctx);
  if (!s.y) throw std::runtime_error("CVODE setup: N_VMake_Serial failed");
  s.check_setup(CVodeInit(s.mem, &Impl::rhs_cb, 0.0, s.y), "CVodeInit");
  s.check_setup(CVodeSetUserData(s.mem, &s), "CVodeSetUserData");
  if (s.opt.atol_vector.size() == 0) {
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
  if (s.jac || s.opt.second_order) s.check_setup(CVodeSetJacFn(s.mem, &Impl::jac_cb), "CVodeSetJacFn");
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
  double t_stop = t_out;
  if (s.short_step > 0.0 && !s.fresh && s.t + s.short_step < t_out) t_stop = s.t + s.short_step;
  s.short_step = 0.0;
  int flag = CVodeSetStopTime(s.mem, t_stop);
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
    if (flag == CV_TSTOP_RETURN) {
      if (t_stop == t_out) break;
      t_stop = t_out;
      flag = CVodeSetStopTime(s.mem, t_stop);
      if (flag < 0) s.throw_failure(flag);
    }
    if (++taken >= s.opt.max_steps)
      throw DivergenceError("CVODE: max_steps = " + std::to_string(s.opt.max_steps) + " taken before t_out = " +
                            fmt_time(t_out) + " (reached t = " + fmt_time(s.t) + ")");
  }
  s.t = t_out;  // CVODE returns exactly the stop time
}

void CvodeIntegrator::shorten_next_step(double h) {
  if (!(h > 0.0) || !std::isfinite(h))
    throw std::invalid_argument("CvodeIntegrator::shorten_next_step: h must be finite and > 0");
  impl_->short_step = h;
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
