#include "hardware/live_inputs.h"

#include <algorithm>
#include <stdexcept>

namespace flexlab {

LiveInputs::LiveInputs(NodeMotionFn node_motion, double max_spring_force)
    : node_motion_(std::move(node_motion)), max_spring_force_(max_spring_force) {
  if (!(max_spring_force_ > 0)) throw std::invalid_argument("live_inputs.max_spring_force: must be > 0");
  pulses_.reserve(kMaxLivePulses);
}

void LiveInputs::set_reference(Eigen::VectorXd value, double ramp) {
  if (!(ramp >= 0)) throw std::invalid_argument("ramp: must be >= 0");
  std::lock_guard<std::mutex> lock(mu_);
  if (value.size() == 0) {
    override_.reset();
    return;
  }
  Ramp r;
  r.to = std::move(value);
  r.T = ramp;
  override_ = std::move(r);
}

void LiveInputs::apply_force(NodalLoad load, double duration) {
  if (!(duration > 0)) throw std::invalid_argument("duration: must be > 0");
  std::lock_guard<std::mutex> lock(mu_);
  if (pulses_.size() >= kMaxLivePulses) {
    throw std::length_error("at most " + std::to_string(kMaxLivePulses) + " force pulses at once");
  }
  pulses_.push_back({load, duration, 0.0, false});
}

void LiveInputs::spring_pull(int node, const Eigen::Vector3d& target, double stiffness, double damping) {
  if (!node_motion_) throw std::logic_error("this rig cannot pull a node (no true state)");
  std::lock_guard<std::mutex> lock(mu_);
  spring_ = Spring{node, target, stiffness, damping};
}

void LiveInputs::release() {
  std::lock_guard<std::mutex> lock(mu_);
  spring_.reset();
}

void LiveInputs::clear() {
  std::lock_guard<std::mutex> lock(mu_);
  override_.reset();
  pulses_.clear();
  spring_.reset();
}

Eigen::VectorXd LiveInputs::reference(double t, const Eigen::VectorXd& scenario_reference) {
  Eigen::VectorXd out;
  reference(t, scenario_reference, out);
  return out;
}

void LiveInputs::reference(double t, const Eigen::VectorXd& scenario_reference, Eigen::VectorXd& out) {
  std::lock_guard<std::mutex> lock(mu_);
  if (!override_ || override_->to.size() != scenario_reference.size()) {
    last_reference_ = scenario_reference;
    out = scenario_reference;
    return;
  }
  Ramp& r = *override_;
  if (!r.started) {
    r.from = last_reference_.size() == r.to.size() ? last_reference_ : scenario_reference;
    r.t0 = t;
    r.started = true;
  }
  const double s = r.T > 0 ? std::clamp((t - r.t0) / r.T, 0.0, 1.0) : 1.0;
  last_reference_ = r.from + s * (r.to - r.from);
  out = last_reference_;
}

void LiveInputs::add_loads(double t, const Eigen::VectorXd& x, std::vector<NodalLoad>& loads,
                           Eigen::VectorXd& record) {
  record.setZero(4);
  std::lock_guard<std::mutex> lock(mu_);
  Eigen::Vector3d total = Eigen::Vector3d::Zero();
  int node = 0;
  for (Pulse& p : pulses_) {
    if (!p.started) {
      p.t_end = t + p.duration;
      p.started = true;
    }
  }
  // Half-open [t_start, t_end) with a small tolerance for t landing a rounding error short.
  pulses_.erase(std::remove_if(pulses_.begin(), pulses_.end(),
                               [t](const Pulse& p) { return t >= p.t_end - 1e-9 * std::max(1.0, std::abs(t)); }),
                pulses_.end());
  for (const Pulse& p : pulses_) {
    loads.push_back(p.load);
    total += p.load.force;
    node = p.load.node;
  }
  if (spring_ && x.size() > 0) {
    const NodeMotion nm = node_motion_(spring_->node, x);
    Eigen::Vector3d f = spring_->k * (spring_->target - nm.position) - spring_->c * nm.velocity;
    const double mag = f.norm();
    if (mag > max_spring_force_) f *= max_spring_force_ / mag;
    NodalLoad l;
    l.node = spring_->node;
    l.force = f;
    loads.push_back(l);
    total += f;
    node = spring_->node;
  }
  record << node, total.x(), total.y(), total.z();
}

}  // namespace flexlab
