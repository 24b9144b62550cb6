#include "control/force_estimator.h"

#include <cmath>
#include <stdexcept>

namespace flexlab {

namespace {

const ForceEstimatorParams& checked(const ForceEstimatorParams& p) {
  if (!std::isfinite(p.J) || !(p.J > 0)) throw std::invalid_argument("J: must be a finite inertia > 0 [kg·m²]");
  if (!std::isfinite(p.L1) || !(p.L1 > 0)) throw std::invalid_argument("L1: must be a finite length > 0 [m]");
  return p;
}

}  // namespace

ForceEstimator::ForceEstimator(const ForceEstimatorParams& p)
    : p_(checked(p)), filter_(p.cutoff, p.damping, p.Ts) {}

double ForceEstimator::update(double q, double qdd, double tau, double tau_g) {
  if (p_.source == AccelerationSource::accelerometer) {
    raw_ = (p_.J * qdd - tau - tau_g) / p_.L1;
  } else {
    if (samples_ >= 2) {
      const double qdd_mean = (q - 2 * q1_ + q2_) / (p_.Ts * p_.Ts);  // over [t_{k−2}, t_k]
      raw_ = (p_.J * qdd_mean - 0.5 * (tau + tau1_) - tau_g1_) / p_.L1;
    } else {
      raw_ = 0;
      ++samples_;
    }
    q2_ = q1_;
    q1_ = q;
    tau1_ = tau;
    tau_g1_ = tau_g;
  }
  return filter_.step(raw_);
}

void ForceEstimator::reset() {
  filter_.reset(0.0);
  q1_ = q2_ = tau1_ = tau_g1_ = raw_ = 0;
  samples_ = 0;
}

}  // namespace flexlab
