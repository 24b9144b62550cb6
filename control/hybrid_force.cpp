#include "control/hybrid_force.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace flexlab {

namespace {

ForceEstimator make_estimator(const HybridForceParams& p) {
  try {
    return ForceEstimator(p.estimator);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("estimator.") + e.what());
  }
}

}  // namespace

HybridForceController::HybridForceController(std::shared_ptr<Controller> inner, const HybridForceParams& p)
    : inner_(std::move(inner)), p_(p), est_(make_estimator(p)) {
  if (!inner_) throw std::invalid_argument("inner: a position controller is required");
  if (!std::isfinite(p.theta) || p.theta < 0) throw std::invalid_argument("theta: must be a finite number ≥ 0");
  if (!std::isfinite(p.band) || p.band < 0) throw std::invalid_argument("band: must be a finite number ≥ 0");
  if (!std::isfinite(p.rate_limit) || !(p.rate_limit > 0)) throw std::invalid_argument("rate_limit: must be > 0");
  if (!std::isfinite(p.gravity_cos) || !std::isfinite(p.gravity_sin)) {
    throw std::invalid_argument("gravity: the gravity torque coefficients must be finite");
  }
  if (p.q_index < 0) throw std::invalid_argument("q_index: must be ≥ 0");
  if (p.estimator.source == AccelerationSource::accelerometer && p.acc_index < 0) {
    throw std::invalid_argument("acc_index: the accelerometer source needs an accelerometer among the measurements");
  }
  if (p.reference_index < 0) throw std::invalid_argument("reference_index: must be ≥ 0");
}

void HybridForceController::reset(double t0) {
  inner_->reset(t0);
  est_.reset();
  delta_ = 0;
  tau_prev_ = 0;
}

void HybridForceController::take_over(double t, const Eigen::VectorXd& u_prev, const Eigen::VectorXd& x_hat_prev) {
  inner_->take_over(t, u_prev, x_hat_prev);
  est_.reset();
  delta_ = 0;
  tau_prev_ = u_prev.size() ? u_prev[0] : 0.0;
}

const Eigen::VectorXd& HybridForceController::update(double t, const Eigen::VectorXd& y,
                                                     const Eigen::VectorXd& reference) {
  if (p_.q_index >= y.size() || p_.acc_index >= y.size()) {
    throw std::invalid_argument("y: the measurements have no entry " + std::to_string(std::max(p_.q_index, p_.acc_index)));
  }
  if (p_.reference_index >= reference.size()) throw std::invalid_argument("reference: too short");
  const double q = y[p_.q_index];
  const double qdd = p_.acc_index >= 0 ? y[p_.acc_index] : 0.0;
  const double tau_g = p_.gravity_cos * std::cos(q) + p_.gravity_sin * std::sin(q);
  const double f = est_.update(q, qdd, tau_prev_, tau_g);
  const double fd = std::abs(f) <= p_.band ? 0.0 : f - std::copysign(p_.band, f);
  const double rate = std::clamp(p_.theta * fd, -p_.rate_limit, p_.rate_limit);
  delta_ += rate * p_.estimator.Ts;
  ref_ = reference;
  ref_[p_.reference_index] += delta_;
  const Eigen::VectorXd& u = inner_->update(t, y, ref_);
  tau_prev_ = u.size() ? u[0] : 0.0;
  return u;
}

std::vector<std::string> HybridForceController::own_signal_names() { return {"force.raw", "force.estimate", "hybrid.delta"}; }

std::vector<std::string> HybridForceController::signal_labels() const {
  std::vector<std::string> out = own_signal_names();
  for (const auto& s : inner_->signal_labels()) out.push_back(s);
  return out;
}

const Eigen::VectorXd& HybridForceController::signals() const {
  const Eigen::VectorXd& inner = inner_->signals();
  signals_.resize(3 + inner.size());  // a no-op once sized
  signals_ << est_.raw(), est_.estimate(), delta_, inner;
  return signals_;
}

}  // namespace flexlab
