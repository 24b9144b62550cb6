#include "control/time_response.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "control/discretize.h"
#include "control/matrix_checks.h"

namespace flexlab {

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

void require_entries(const char* where, const char* arg, double entries) {
  if (entries > kMaxResponseEntries)
    fail_argument(where, std::string(arg) + ": the response would store " + num(entries) +
                    " values, more than the limit of " + num(kMaxResponseEntries) +
                    " (increase dt, shorten t_end, or use fewer outputs/inputs)");
}

/// The sample grid and the discrete model to step: sys itself if discrete, else the
/// ZOH model at dt (whose Ad = e^{A dt} also serves the impulse response).
struct Grid {
  VectorXd t;
  StateSpace d;
};

Grid make_grid(const char* where, const StateSpace& sys, double t_end, double dt) {
  validate(sys, where);
  if (!(std::isfinite(t_end) && t_end >= 0))
    fail_argument(where, "t_end must be finite and >= 0 s, is " + num(t_end));
  if (!std::isfinite(dt) || dt < 0) fail_argument(where, "dt must be finite and > 0 s, is " + num(dt));
  if (is_discrete(sys)) {
    if (dt == 0) dt = sys.Ts;
    if (std::abs(dt - sys.Ts) > 1e-9 * sys.Ts)
      fail_argument(where, "dt = " + num(dt, 6) + " s must be the sample period sys.Ts = " +
                      num(sys.Ts, 6) + " s of the discrete system (or 0)");
  } else if (!(dt > 0)) {
    fail_argument(where, "dt must be finite and > 0 s for a continuous system, is " + num(dt));
  }
  const double steps = std::floor(t_end / dt * (1 + 1e-12));
  if (!(steps + 1 <= kMaxResponseSamples))
    fail_argument(where, "dt: t_end/dt = " + num(t_end / dt) + " gives more than the limit of " +
                    num(kMaxResponseSamples) + " samples (increase dt or shorten t_end)");
  const Index N = static_cast<Index>(steps) + 1;
  require_entries(where, "dt",
                  static_cast<double>(N) * double(num_outputs(sys)) * double(num_inputs(sys)));
  Grid g;
  g.t.resize(N);
  const double h = is_discrete(sys) ? sys.Ts : dt;
  for (Index i = 0; i < N; ++i) g.t(i) = static_cast<double>(i) * h;
  g.d = is_discrete(sys) ? sys : c2d_zoh(sys, dt);
  return g;
}

}  // namespace

TimeResponse step_response(const StateSpace& sys, double t_end, double dt) {
  Grid g = make_grid("step_response", sys, t_end, dt);
  const Index N = g.t.size(), n = num_states(sys), m = num_inputs(sys), p = num_outputs(sys);
  TimeResponse r;
  r.t = std::move(g.t);
  r.y.assign(static_cast<std::size_t>(m), MatrixXd(p, N));
  // Column k of X is the state under a unit step on input k.
  MatrixXd X = MatrixXd::Zero(n, m), Xn(n, m), Y(p, m);
  for (Index i = 0; i < N; ++i) {
    Y.noalias() = g.d.C * X;
    Y += g.d.D;
    for (Index k = 0; k < m; ++k) r.y[static_cast<std::size_t>(k)].col(i) = Y.col(k);
    if (n > 0 && i + 1 < N) {
      Xn.noalias() = g.d.A * X;
      Xn += g.d.B;
      X.swap(Xn);
    }
  }
  return r;
}

TimeResponse impulse_response(const StateSpace& sys, double t_end, double dt) {
  Grid g = make_grid("impulse_response", sys, t_end, dt);
  const Index N = g.t.size(), n = num_states(sys), m = num_inputs(sys), p = num_outputs(sys);
  TimeResponse r;
  r.t = std::move(g.t);
  r.y.assign(static_cast<std::size_t>(m), MatrixXd(p, N));
  MatrixXd X(n, m), Xn(n, m), Y(p, m);
  Index i0 = 0;
  if (is_discrete(sys)) {
    // u[0] = 1/Ts: y[0] = D/Ts, x[1] = B/Ts, then free response.
    const double w = 1.0 / sys.Ts;
    for (Index k = 0; k < m; ++k) r.y[static_cast<std::size_t>(k)].col(0) = w * sys.D.col(k);
    X = w * sys.B;
    i0 = 1;
  } else {
    X = sys.B;  // x(0⁺) = B: y(t) = C e^{At} B, with Ad = e^{A dt}
  }
  for (Index i = i0; i < N; ++i) {
    Y.noalias() = g.d.C * X;
    for (Index k = 0; k < m; ++k) r.y[static_cast<std::size_t>(k)].col(i) = Y.col(k);
    if (n > 0 && i + 1 < N) {
      Xn.noalias() = g.d.A * X;
      X.swap(Xn);
    }
  }
  return r;
}

MatrixXd simulate(const StateSpace& sys, const MatrixXd& u, const VectorXd& x0) {
  const char* where = "simulate";
  validate(sys, where, "discrete_sys");
  if (!is_discrete(sys))
    fail_argument(where, "discrete_sys is continuous (Ts = 0); discretise it first (c2d_zoh)");
  const Index n = num_states(sys), m = num_inputs(sys), p = num_outputs(sys);
  if (u.rows() != m)
    fail_argument(where, "u has " + std::to_string(u.rows()) + " rows, expected " + std::to_string(m) +
                    " (inputs of discrete_sys; u is inputs x samples)");
  const Index N = u.cols();
  if (static_cast<double>(N) > kMaxResponseSamples)
    fail_argument(where, "u has " + std::to_string(N) + " samples, more than the limit of " +
                    num(kMaxResponseSamples));
  require_entries(where, "u", static_cast<double>(N) * static_cast<double>(p));
  require_finite(where, "u", u);
  VectorXd x = VectorXd::Zero(n);
  if (x0.size() != 0) {
    require_size(where, "x0", x0, n, "states of discrete_sys, or empty for zeros");
    require_finite(where, "x0", x0);
    x = x0;
  }
  MatrixXd Y(p, N);
  VectorXd xn(n);
  for (Index k = 0; k < N; ++k) {
    Y.col(k).noalias() = sys.C * x;
    Y.col(k).noalias() += sys.D * u.col(k);
    if (n > 0) {
      xn.noalias() = sys.A * x;
      xn.noalias() += sys.B * u.col(k);
      x = xn;
    }
  }
  return Y;
}

}  // namespace flexlab
