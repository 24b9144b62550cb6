#include "control/pid.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>

#include "control/interconnect.h"
#include "control/matrix_checks.h"

namespace flexlab {

namespace {

[[noreturn]] void field_fail(const char* field, const std::string& what) {
  throw std::invalid_argument(std::string("pid.") + field + ": " + what);
}

void require_finite_field(const char* field, double v) {
  if (!std::isfinite(v)) field_fail(field, "must be finite, is " + num(v));
}

void require_nonnegative(const char* field, double v) {
  require_finite_field(field, v);
  if (v < 0) field_fail(field, "must be >= 0, is " + num(v));
}

[[noreturn]] void update_fail(const std::string& what) {
  throw std::invalid_argument("PidController::update: " + what);
}

}  // namespace

void PidParams::validate() const {
  require_nonnegative("kp", kp);
  require_nonnegative("ki", ki);
  require_nonnegative("kd", kd);
  require_finite_field("n", n);
  if (!(n > 0)) field_fail("n", "must be > 0, is " + num(n));
  require_nonnegative("tf", tf);
  require_nonnegative("tt", tt);
  require_finite_field("u_bias", u_bias);
  require_finite_field("u_min", u_min);
  require_finite_field("u_max", u_max);
  if (!(u_min < u_max))
    field_fail("u_min", "must be < u_max (" + num(u_min, 6) + " >= " + num(u_max, 6) + ")");
  if (derivative_on != PidDerivativeOn::measurement && derivative_on != PidDerivativeOn::error)
    field_fail("derivative_on", "must be measurement or error");
  if (discretization != PidDiscretization::backward_euler &&
      discretization != PidDiscretization::tustin)
    field_fail("discretization", "must be backward_euler or tustin");
  if (anti_windup != PidAntiWindup::back_calculation &&
      anti_windup != PidAntiWindup::conditional_integration)
    field_fail("anti_windup", "must be back_calculation or conditional_integration");
  if (measurement_index < 0)
    field_fail("measurement_index", "must be >= 0, is " + std::to_string(measurement_index));
  if (reference_index < 0)
    field_fail("reference_index", "must be >= 0, is " + std::to_string(reference_index));
  if (kd > 0 && kp == 0 && tf == 0)
    field_fail("tf", "must be > 0 when kd > 0 and kp = 0 (Td = kd/kp is undefined, so Tf = Td/N "
                     "has no default)");
  if (kd > 0 && !(filter_time() > 0))
    field_fail("tf", "the derivative filter time Tf = kd/(kp*n) underflows to 0; give tf > 0");
  if (filters.size() > static_cast<std::size_t>(kMaxFilters))
    field_fail("filters", "at most " + std::to_string(kMaxFilters) + " sections, are " + std::to_string(filters.size()));
  if (!filters.empty() && (!std::isfinite(Ts) || !(Ts > 0)))
    field_fail("Ts", "the filters need the control period Ts > 0 [s], is " + num(Ts));
  for (std::size_t i = 0; i < filters.size(); ++i) {
    const PidFilter& f = filters[i];
    const std::string at = "filters[" + std::to_string(i) + "]";
    if (f.kind != PidFilter::Kind::low_pass && f.kind != PidFilter::Kind::notch)
      field_fail((at + ".type").c_str(), "must be low_pass or notch");
    if (!std::isfinite(f.omega) || !(f.omega > 0) || !(f.omega < std::numbers::pi / Ts))
      field_fail((at + ".omega").c_str(), "must be > 0 and below the Nyquist frequency pi/Ts = " +
                                              num(std::numbers::pi / Ts, 6) + " rad/s, is " + num(f.omega));
    if (!std::isfinite(f.zeta) || !(f.zeta > 0) || f.zeta > 10)
      field_fail((at + ".zeta").c_str(), "must be > 0 and <= 10, is " + num(f.zeta));
    if (f.kind == PidFilter::Kind::notch && (!std::isfinite(f.depth) || f.depth < 0 || f.depth > 1))
      field_fail((at + ".depth").c_str(), "must be in [0, 1] (the notch's gain at omega), is " + num(f.depth));
  }
  if (ki > 0 && kp == 0 && tt == 0 && anti_windup == PidAntiWindup::back_calculation)
    field_fail("tt", "must be > 0 when ki > 0, kp = 0 and anti_windup = back_calculation "
                     "(Ti = kp/ki = 0, so Tt has no default)");
}

double PidParams::filter_time() const {
  if (kd == 0) return 0;
  if (tf > 0) return tf;
  return kp > 0 ? kd / (kp * n) : 0;
}

double PidParams::tracking_time() const {
  if (tt > 0) return tt;
  if (ki == 0 || kp == 0) return 0;
  const double Ti = kp / ki, Td = kd / kp;
  return Td > 0 ? std::sqrt(Ti * Td) : Ti;
}

PidController::PidController(const PidParams& params) {
  params.validate();
  p_ = params;
  tf_ = p_.filter_time();
  tt_ = p_.tracking_time();
  build_filters(0.0);
  reset(0.0);
}

void PidController::build_filters(double y_start) {
  sections_.clear();
  for (const PidFilter& f : p_.filters) {
    sections_.push_back(f.kind == PidFilter::Kind::notch ? SecondOrderSection::notch(f.omega, f.zeta, f.depth, p_.Ts)
                                                         : SecondOrderSection::low_pass(f.omega, f.zeta, p_.Ts));
    sections_.back().reset(y_start);  // unit DC gain: every section starts at y_start
  }
}

double PidController::filter(double y_m) {
  double y = y_m;
  for (SecondOrderSection& s : sections_) y = s.step(y);
  return y;
}

void PidController::reset(double t0) {
  if (!std::isfinite(t0))
    throw std::invalid_argument("PidController::reset: t0 must be finite, is " + num(t0));
  first_ = true;
  seed_ = std::numeric_limits<double>::quiet_NaN();
  t_prev_ = t0;
  y_prev_ = 0;
  e_ = kp_e_ = i_ = d_ = 0;
  v_ = u_ = 0;
}

void PidController::take_over(double t, const Eigen::VectorXd& u_prev, const Eigen::VectorXd& x_hat_prev) {
  (void)x_hat_prev;
  reset(t);
  if (u_prev.size() >= 1 && std::isfinite(u_prev[0])) seed_ = u_prev[0];
}

// The filtered derivative's D_k = a·D_{k−1} + b·(x_k − x_{k−1}) over a period h (Tf > 0).
std::pair<double, double> PidController::derivative_step(double h) const {
  if (p_.discretization == PidDiscretization::tustin) return {(2 * tf_ - h) / (2 * tf_ + h), 2 * p_.kd / (2 * tf_ + h)};
  return {tf_ / (tf_ + h), p_.kd / (tf_ + h)};
}

double PidController::step(double t, double y_m, double r) {
  if (!std::isfinite(t)) update_fail("t must be finite, is " + num(t));
  if (!std::isfinite(y_m)) update_fail("the measurement y_m is not finite (" + num(y_m) + ")");
  if (!std::isfinite(r)) update_fail("the reference r is not finite (" + num(r) + ")");
  if (t < t_prev_)
    update_fail("t = " + num(t, 9) + " s is before the " +
                (first_ ? std::string("reset time t0 = ") : std::string("previous update at ")) +
                num(t_prev_, 9) + " s");
  if (first_)
    for (SecondOrderSection& s : sections_) s.reset(y_m);
  const double y_f = sections_.empty() ? y_m : filter(y_m);
  const double e = r - y_f;
  const bool on_measurement = p_.derivative_on == PidDerivativeOn::measurement;
  const double x = on_measurement ? -y_f : e;
  if (first_) {
    d_ = 0;
  } else {
    const double h = t - t_prev_;
    // Integral over the elapsed period, the previous error held.
    bool integrate = true;
    if (p_.anti_windup == PidAntiWindup::conditional_integration)
      integrate = !((v_ > p_.u_max && e_ > 0) || (v_ < p_.u_min && e_ < 0));
    if (integrate) i_ += p_.ki * h * e_;
    if (p_.anti_windup == PidAntiWindup::back_calculation && tt_ > 0 && v_ != u_)
      i_ += -std::expm1(-h / tt_) * (u_ - v_);
    // Filtered derivative (h = 0 is fine: the filter's response to a jump in x).
    if (tf_ > 0) {
      const double x_prev = on_measurement ? -y_prev_ : e_;
      const auto [a, b] = derivative_step(h);
      d_ = a * d_ + b * (x - x_prev);
    } else {
      d_ = 0;
    }
  }
  first_ = false;
  t_prev_ = t;
  y_prev_ = y_f;
  e_ = e;
  kp_e_ = p_.kp * e;
  if (std::isfinite(seed_)) {  // taking over: continue the loop's command
    i_ = std::clamp(seed_, p_.u_min, p_.u_max) - p_.u_bias - kp_e_ - d_;
    seed_ = std::numeric_limits<double>::quiet_NaN();
  }
  v_ = p_.u_bias + kp_e_ + i_ + d_;
  u_ = std::clamp(v_, p_.u_min, p_.u_max);
  return u_;
}

const Eigen::VectorXd& PidController::update(double t, const Eigen::VectorXd& y,
                                             const Eigen::VectorXd& reference) {
  if (y.size() <= p_.measurement_index)
    update_fail("y has " + std::to_string(y.size()) + " entries, pid.measurement_index = " +
                std::to_string(p_.measurement_index) + " needs at least " +
                std::to_string(p_.measurement_index + 1));
  double r = 0;
  if (reference.size() != 0) {
    if (reference.size() <= p_.reference_index)
      update_fail("reference has " + std::to_string(reference.size()) +
                  " entries, pid.reference_index = " + std::to_string(p_.reference_index) +
                  " needs at least " + std::to_string(p_.reference_index + 1) +
                  " (or an empty reference for r = 0)");
    r = reference(p_.reference_index);
  }
  command_[0] = step(t, y(p_.measurement_index), r);
  return command_;
}

std::vector<std::string> PidController::signal_labels() const {
  return {"e", "p_term", "i_term", "d_term", "u_unsat", "saturated"};
}

const Eigen::VectorXd& PidController::signals() const {
  signals_ << e_, kp_e_, i_, d_, v_, saturated() ? 1.0 : 0.0;
  return signals_;
}

void PidController::set_params(const PidParams& params) {
  params.validate();  // throws before anything changes
  const double tf = params.filter_time(), tt = params.tracking_time();
  if (!first_) {
    // Bumpless: keep v = u_bias + P + I + D at the last sample.
    const double d_new = p_.kd > 0 ? d_ * (params.kd / p_.kd) : 0.0;
    const double p_new = params.kp * e_;
    i_ += (kp_e_ - p_new) + (d_ - d_new) + (p_.u_bias - params.u_bias);
    d_ = d_new;
    kp_e_ = p_new;
    u_ = std::clamp(v_, params.u_min, params.u_max);
  }
  const bool new_filters = params.filters != p_.filters || params.Ts != p_.Ts;
  p_ = params;
  tf_ = tf;
  tt_ = tt;
  if (new_filters) build_filters(first_ ? 0.0 : y_prev_);  // continue from the last filtered value
}

// With r held (a deviation of 0), e = x = −y_f, and at constant h = Ts
//   I⁺ = I + ki·h·p,   D⁺ = a·D + b·(−y_f − p),   p⁺ = −y_f,
//   u = I⁺ + D⁺ + kp·(−y_f) = I + a·D + (ki·h − b)·p − (kp + b)·y_f
// (a, b of the discretization as in update(); no derivative when Tf = 0: a = b = 0),
// y_f = y_m through the filter sections in series (their states first).
std::optional<StateSpace> PidController::linear_law(double Ts, int num_measurements) const {
  if (!(Ts > 0) || p_.measurement_index >= num_measurements) return std::nullopt;
  if (!sections_.empty()) {
    if (std::abs(Ts - p_.Ts) > 1e-12 * p_.Ts) return std::nullopt;  // the filters run at their own period
    StateSpace pick = static_gain(Eigen::MatrixXd::Zero(1, num_measurements), Ts);
    pick.D(0, p_.measurement_index) = 1;
    StateSpace path = pick;
    for (const SecondOrderSection& s : sections_) path = series(path, s.state_space(Ts));
    PidParams unfiltered = p_;
    unfiltered.filters.clear();
    unfiltered.measurement_index = 0;
    return series(path, *PidController(unfiltered).linear_law(Ts, 1));
  }
  const double h = Ts;
  const auto [a, b] = tf_ > 0 ? derivative_step(h) : std::pair<double, double>{0.0, 0.0};
  StateSpace k;
  k.Ts = Ts;
  k.A = Eigen::MatrixXd::Zero(3, 3);
  k.A(0, 0) = 1;
  k.A(0, 2) = p_.ki * h;
  k.A(1, 1) = a;
  k.A(1, 2) = -b;
  k.B = Eigen::MatrixXd::Zero(3, num_measurements);
  k.B(1, p_.measurement_index) = -b;
  k.B(2, p_.measurement_index) = -1;
  k.C = Eigen::MatrixXd(1, 3);
  k.C << 1, a, p_.ki * h - b;
  k.D = Eigen::MatrixXd::Zero(1, num_measurements);
  k.D(0, p_.measurement_index) = -(p_.kp + b);
  return k;
}

}  // namespace flexlab
