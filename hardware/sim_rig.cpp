#include "hardware/sim_rig.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <stdexcept>
#include <utility>

namespace flexlab {

namespace {

[[noreturn]] void config_error(const std::string& path, const std::string& what) {
  throw std::invalid_argument("sim_rig." + path + ": " + what);
}

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

}  // namespace

SimRig::SimRig(std::shared_ptr<Plant> plant) : SimRig(std::move(plant), SimRigConfig{}) {}

SimRig::SimRig(std::shared_ptr<Plant> plant, SimRigConfig config)
    : plant_(std::move(plant)), config_(std::move(config)), rng_(config_.seed) {
  if (!plant_) throw std::invalid_argument("sim_rig.plant: required (null pointer)");
  const int n = plant_->num_states();
  const std::vector<std::string> state_labels = plant_->state_labels();
  if (static_cast<int>(state_labels.size()) != n) {
    throw std::invalid_argument("sim_rig.plant: state_labels() has " +
                                std::to_string(state_labels.size()) + " entries for " +
                                std::to_string(n) + " states");
  }
  if (config_.sensors.empty()) {
    for (int i = 0; i < n; ++i) config_.sensors.push_back(SensorSpec{i, {}, {}});
  }
  std::set<std::string> seen;
  for (std::size_t s = 0; s < config_.sensors.size(); ++s) {
    SensorSpec& spec = config_.sensors[s];
    const std::string path = "sensors[" + std::to_string(s) + "]";
    if (spec.state_index < 0 || spec.state_index >= n) {
      config_error(path + ".state_index", "must be in [0, " + std::to_string(n) + "), got " +
                                              std::to_string(spec.state_index));
    }
    const SensorModel& m = spec.model;
    if (!std::isfinite(m.noise_std) || m.noise_std < 0.0) {
      config_error(path + ".noise_std", "must be finite and >= 0, got " + num(m.noise_std));
    }
    if (!std::isfinite(m.quantum) || m.quantum < 0.0) {
      config_error(path + ".quantum", "must be finite and >= 0 (0 = none), got " + num(m.quantum));
    }
    if (m.delay_samples < 0) {
      config_error(path + ".delay_samples",
                   "must be >= 0, got " + std::to_string(m.delay_samples));
    }
    if (spec.label.empty()) spec.label = (spec.derivative ? "d" : "") + state_labels[spec.state_index];
    if (!seen.insert(spec.label).second) {
      config_error(path + ".label", "duplicate measurement label '" + spec.label +
                                        "' (give the sensor its own label)");
    }
    labels_.push_back(spec.label);
  }
  const int na = plant_->num_actuators();
  if (config_.actuator_delay_samples < 0 || config_.actuator_delay_samples > 1000) {
    config_error("actuator_delay_samples", "must be 0 … 1000, got " + std::to_string(config_.actuator_delay_samples));
  }
  if (config_.torque_limit.size() != 0) {
    if (config_.torque_limit.size() != na) {
      config_error("torque_limit", "has " + std::to_string(config_.torque_limit.size()) +
                                       " entries, the plant has " + std::to_string(na) +
                                       " actuators");
    }
    for (int i = 0; i < na; ++i) {
      const double l = config_.torque_limit[i];
      if (std::isnan(l) || l <= 0.0) {
        config_error("torque_limit[" + std::to_string(i) + "]",
                     "must be > 0 (+inf = none), got " + num(l));
      }
    }
  }
  clear_sensor_state();
}

void SimRig::clear_sensor_state() {
  delay_lines_.assign(config_.sensors.size(), {});
  for (std::size_t s = 0; s < config_.sensors.size(); ++s) {
    const auto keep = static_cast<std::size_t>(config_.sensors[s].model.delay_samples) + 1;
    delay_lines_[s].samples.reserve(std::min<std::size_t>(keep, 1u << 16));
  }
  command_line_full_ = false;
  command_head_ = 0;
  prev_x_.resize(0);
  applied_ = Eigen::VectorXd::Zero(plant_->num_actuators());
}

void SimRig::reset(double t0, const Eigen::VectorXd& x0) {
  plant_->reset(t0, x0);
  rng_.seed(config_.seed);
  clear_sensor_state();
}

const Measurement& SimRig::read() {
  const Eigen::VectorXd& x = plant_->state();
  Measurement& m = sample_;
  m.t = plant_->time();
  m.y.resize(static_cast<Eigen::Index>(config_.sensors.size()));  // a no-op once sized
  for (std::size_t s = 0; s < config_.sensors.size(); ++s) {
    const SensorSpec& spec = config_.sensors[s];
    double v = x[spec.state_index];
    if (spec.derivative) {  // the mean rate over the period that ends now
      v = prev_x_.size() && m.t > prev_t_ ? (x[spec.state_index] - prev_x_[spec.state_index]) / (m.t - prev_t_) : 0.0;
    }
    if (spec.model.noise_std > 0.0) {
      std::normal_distribution<double> noise(0.0, spec.model.noise_std);
      v += noise(rng_);
    }
    if (spec.model.quantum > 0.0) v = spec.model.quantum * std::round(v / spec.model.quantum);
    // Keep d+1 samples: the oldest is the one taken d reads ago (or the first one).
    DelayLine& line = delay_lines_[s];
    const auto keep = static_cast<std::size_t>(spec.model.delay_samples) + 1;
    if (line.samples.size() < keep) {
      line.samples.push_back(v);
    } else {
      line.samples[line.oldest] = v;
      line.oldest = (line.oldest + 1) % keep;
    }
    m.y[static_cast<Eigen::Index>(s)] = line.samples[line.oldest];
  }
  prev_x_ = x;
  prev_t_ = m.t;
  return m;
}

void SimRig::write(const Eigen::VectorXd& actuator_torque, const std::vector<NodalLoad>& loads) {
  tau_ = actuator_torque;  // no allocation once sized
  if (config_.torque_limit.size() != 0 && tau_.size() == config_.torque_limit.size()) {
    // NaN stays NaN, so the plant rejects it rather than a clamp hiding it.
    for (Eigen::Index i = 0; i < tau_.size(); ++i) {
      const double l = config_.torque_limit[i];
      if (tau_[i] > l) tau_[i] = l;
      if (tau_[i] < -l) tau_[i] = -l;
    }
  }
  const int d = config_.actuator_delay_samples;
  if (d > 0 && tau_.size() == plant_->num_actuators()) {
    // The line holds the d commands written before this one; the oldest acts now and
    // its slot takes this one (the first write fills the line).
    if (!command_line_full_) {
      command_line_.resize(tau_.size(), d);
      command_line_.colwise() = tau_;
      command_head_ = 0;
      command_line_full_ = true;
    }
    acting_ = command_line_.col(command_head_);
    command_line_.col(command_head_) = tau_;
    command_head_ = (command_head_ + 1) % d;
    tau_ = acting_;
  }
  plant_->set_input(tau_, loads);
  applied_ = tau_;
}

void SimRig::replace_plant(std::shared_ptr<Plant> plant) {
  if (!plant) throw std::invalid_argument("sim_rig.plant: required (null pointer)");
  if (plant->state_labels() != plant_->state_labels() || plant->num_actuators() != plant_->num_actuators()) {
    throw std::invalid_argument("sim_rig.plant: the new plant has other states or actuators");
  }
  plant->reset(plant_->time(), plant_->state());
  if (applied_.size() == plant->num_actuators()) plant->set_input(applied_, {});
  plant_ = std::move(plant);
}

}  // namespace flexlab
