#include "control/state_feedback.h"

#include <cmath>
#include <stdexcept>

#include "control/matrix_checks.h"

namespace flexlab {

StateFeedbackController::StateFeedbackController(StateFeedbackParams p) : p_(std::move(p)) {
  const char* w = "state_feedback";
  const Eigen::Index m = p_.K.rows(), n = p_.K.cols(), nr = p_.r_e.size();
  if (m < 1 || n < 1) throw std::invalid_argument("state_feedback.K: empty");
  require_finite(w, "K", p_.K);
  require_size(w, "x_e", p_.x_e, n, "one per state (columns of K)");
  require_size(w, "u_e", p_.u_e, m, "one per input (rows of K)");
  require_shape(w, "Nx", p_.Nx, n, nr, "states × references");
  require_shape(w, "Nu", p_.Nu, m, nr, "inputs × references");
  for (const auto* v : {&p_.x_e, &p_.u_e, &p_.r_e}) require_finite(w, "operating point", *v);
  require_finite(w, "Nx", p_.Nx);
  require_finite(w, "Nu", p_.Nu);
  if (p_.u_min.size() == 0) p_.u_min = Eigen::VectorXd::Constant(m, -1e300);
  if (p_.u_max.size() == 0) p_.u_max = Eigen::VectorXd::Constant(m, 1e300);
  require_size(w, "u_min", p_.u_min, m, "one per input");
  require_size(w, "u_max", p_.u_max, m, "one per input");
  for (Eigen::Index i = 0; i < m; ++i) {
    if (!(p_.u_min[i] < p_.u_max[i])) {
      throw std::invalid_argument("state_feedback.u_min[" + std::to_string(i) +
                                  "]: must be < u_max (" + num(p_.u_min[i]) + " vs " +
                                  num(p_.u_max[i]) + ")");
    }
  }
  if (p_.input_delay < 0 || p_.input_delay > 100) {
    throw std::invalid_argument("state_feedback.input_delay: must be 0 … 100, got " + std::to_string(p_.input_delay));
  }
  if (p_.input_delay > 0) {
    require_shape(w, "A_d", p_.A_d, n, n, "states × states");
    require_shape(w, "B_d", p_.B_d, n, m, "states × inputs");
    require_finite(w, "A_d", p_.A_d);
    require_finite(w, "B_d", p_.B_d);
    pending_.resize(m, p_.input_delay);
  }
  dx_.resize(n);
  u_.resize(m);
  step_.resize(n);
  du_.resize(m);
  rt_.resize(nr);
  ref_u_.resize(m);
  fb_u_.resize(m);
  raw_.resize(m);
  fill_pending(p_.u_e);
}

void StateFeedbackController::fill_pending(const Eigen::VectorXd& u) {
  for (Eigen::Index j = 0; j < pending_.cols(); ++j) pending_.col(j) = u;
  head_ = 0;
  acting_ = u;
}

void StateFeedbackController::reset(double t0) {
  if (p_.estimator) p_.estimator->reset(t0, p_.x_e);
  saturated_ = 0;
  fill_pending(p_.u_e);
}

void StateFeedbackController::take_over(double t, const Eigen::VectorXd& u_prev, const Eigen::VectorXd& x_hat_prev) {
  reset(t);
  if (u_prev.size() == p_.u_e.size() && u_prev.allFinite()) fill_pending(u_prev);
  const Eigen::Index n = p_.K.cols();
  if (p_.estimator && x_hat_prev.size() >= n && x_hat_prev.head(n).allFinite()) {
    p_.estimator->reset(t, x_hat_prev.head(n));
  }
}

const Eigen::VectorXd& StateFeedbackController::state_estimate() const {
  return p_.estimator ? p_.estimator->estimate() : empty();
}

const Eigen::VectorXd& StateFeedbackController::update(double t, const Eigen::VectorXd& y,
                                                       const Eigen::VectorXd& reference) {
  const Eigen::Index n = p_.K.cols(), nr = p_.r_e.size();
  if (reference.size() != nr) {
    throw std::invalid_argument(p_.name + ": reference has " + std::to_string(reference.size()) +
                                " entries, expected " + std::to_string(nr));
  }
  if (p_.estimator) {
    dx_ = p_.estimator->filtered(t, y);
    if (dx_.size() != n) throw std::invalid_argument(p_.name + ": estimator size mismatch");
  } else {
    if (y.size() != n) {
      throw std::invalid_argument(p_.name + ": full-state feedback needs all " +
                                  std::to_string(n) + " states measured, the rig gives " +
                                  std::to_string(y.size()));
    }
    dx_ = y;
  }
  const int d = p_.input_delay;
  if (d > 0) {
    // Predict to t_{k+d} through the commands already on their way (oldest first).
    dx_ -= p_.x_e;
    for (int j = 0; j < d; ++j) {
      du_ = pending_.col((head_ + j) % d) - p_.u_e;
      step_.noalias() = p_.A_d * dx_;
      step_.noalias() += p_.B_d * du_;
      dx_ = step_;
    }
    dx_ += p_.x_e;
    acting_ = pending_.col(head_);
  }
  // Products into work vectors, then the same sums as u = u_e + Nu r̃ − K Δx.
  rt_ = reference - p_.r_e;
  step_.noalias() = p_.Nx * rt_;
  dx_ -= p_.x_e + step_;
  ref_u_.noalias() = p_.Nu * rt_;
  fb_u_.noalias() = p_.K * dx_;
  u_ = p_.u_e + ref_u_ - fb_u_;
  raw_ = u_;
  u_ = u_.cwiseMax(p_.u_min).cwiseMin(p_.u_max);
  saturated_ = (raw_ - u_).cwiseAbs().maxCoeff() > 0 ? 1.0 : 0.0;
  if (d > 0) {
    pending_.col(head_) = u_;  // the oldest has begun to act: its slot takes the newest
    head_ = (head_ + 1) % d;
  }
  if (p_.estimator) p_.estimator->update(t, y, d > 0 ? acting_ : u_);
  return u_;
}

// With a linear filter (filtered = x̂ + M(y − Cx̂), x̂⁺ = A·filtered + B u, u = −K·filtered):
//   x̂⁺ = (A − BK)(I − MC) x̂ + (A − BK) M y,   u = −K(I − MC) x̂ − K M y.
std::optional<StateSpace> StateFeedbackController::linear_law(double Ts, int num_measurements) const {
  if (p_.input_delay > 0) return std::nullopt;
  if (p_.estimator) {
    const std::optional<Estimator::LinearFilter> f = p_.estimator->linear_filter();
    if (!f || std::abs(f->Ts - Ts) > 1e-9 * Ts || f->C.rows() != num_measurements || f->A.rows() != p_.K.cols())
      return std::nullopt;
    const Eigen::Index n = f->A.rows();
    const Eigen::MatrixXd ImMC = Eigen::MatrixXd::Identity(n, n) - f->M * f->C;
    const Eigen::MatrixXd AmBK = f->A - f->B * p_.K;
    StateSpace k;
    k.Ts = Ts;
    k.A = AmBK * ImMC;
    k.B = AmBK * f->M;
    k.C = -p_.K * ImMC;
    k.D = -p_.K * f->M;
    return k;
  }
  if (num_measurements != p_.K.cols()) return std::nullopt;
  StateSpace k;
  k.Ts = Ts;
  k.A = Eigen::MatrixXd::Zero(0, 0);
  k.B = Eigen::MatrixXd::Zero(0, num_measurements);
  k.C = Eigen::MatrixXd::Zero(p_.K.rows(), 0);
  k.D = -p_.K;
  return k;
}

}  // namespace flexlab
