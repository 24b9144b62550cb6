#include "hardware/loop.h"

#include <cmath>
#include <algorithm>
#include <cstdio>
#include <limits>
#include <exception>
#include <stdexcept>
#include <utility>

#include "control/estimator.h"
#include "control/matrix_checks.h"

namespace flexlab {

Loop::Loop(LoopSetup setup)
    : rig_(std::move(setup.rig)),
      controller_(std::move(setup.controller)),
      estimator_(std::move(setup.estimator)),
      clock_(std::move(setup.clock)),
      sink_(std::move(setup.sink)),
      live_(std::move(setup.live)),
      keep_samples_(setup.keep_samples),
      unbounded_(setup.unbounded),
      scenario_(std::move(setup.scenario)),
      x0_hat_(std::move(setup.x0_hat)),
      extra_signals_(std::move(setup.extra_signals)) {
  bumpless_.T = setup.bumpless_time_constant;
  if (!(bumpless_.T >= 0) || !std::isfinite(bumpless_.T)) {
    throw std::invalid_argument("loop.bumpless_time_constant: must be a finite number >= 0");
  }
  if (!rig_) throw std::invalid_argument("loop.rig: required");
  if (!controller_) throw std::invalid_argument("loop.controller: required");
  if (!clock_) clock_ = std::make_shared<BatchClock>();

  num_actuators_ = rig_->num_actuators();
  if (controller_->num_actuators() != num_actuators_) {
    throw std::invalid_argument("loop: controller '" + controller_->name() + "' has " +
                                std::to_string(controller_->num_actuators()) +
                                " actuators but the rig has " + std::to_string(num_actuators_));
  }
  validate(scenario_);
  for (std::size_t i = 0; i < scenario_.torque_pulses.size(); ++i) {
    const auto size = scenario_.torque_pulses[i].torque.size();
    if (size != num_actuators_) {
      throw std::invalid_argument("scenario.torque_pulses[" + std::to_string(i) +
                                  "].torque: has " + std::to_string(size) +
                                  " entries but the rig has " + std::to_string(num_actuators_) +
                                  " actuators");
    }
  }

  measurement_pulse_index_ = measurement_pulse_indices(scenario_, rig_->measurement_labels());

  if (estimator_) {
    // An estimator may only know its size after reset(); check what it can tell now.
    const auto n = static_cast<Eigen::Index>(estimator_->labels().size());
    if (x0_hat_.size() == 0) x0_hat_ = Eigen::VectorXd::Zero(n);
    if (n != 0 && x0_hat_.size() != n) {
      throw std::invalid_argument("loop.x0_hat: has " + std::to_string(x0_hat_.size()) +
                                  " entries but estimator '" + estimator_->name() + "' has " +
                                  std::to_string(n) + " labels");
    }
  } else if (x0_hat_.size() != 0) {
    throw std::invalid_argument("loop.x0_hat: given without an estimator");
  }
  n_ = unbounded_ ? std::numeric_limits<long>::max() : sample_count(scenario_);
  recorder_ = Recorder(make_layout(), 0);  // columns now, room at start()
  has_true_state_ = !recorder_.layout().true_state.empty();
  t0_ = rig_->time();
  result_.t_end = t0_;
}

RecorderLayout Loop::make_layout() const {
  RecorderLayout layout;
  layout.true_state = rig_->true_state_labels();
  layout.measurements = rig_->measurement_labels();
  layout.reference_size = reference_size(scenario_);
  layout.num_actuators = num_actuators_;
  layout.live_load = live_ != nullptr;
  layout.controller_signals = controller_->signal_labels();
  for (const std::string& s : extra_signals_)
    if (std::find(layout.controller_signals.begin(), layout.controller_signals.end(), s) == layout.controller_signals.end())
      layout.controller_signals.push_back(s);
  if (estimator_) layout.estimate = estimator_->labels();
  return layout;
}

double Loop::next_time() const { return t0_ + static_cast<double>(k_) * scenario_.Ts; }

void Loop::start() {
  t0_ = rig_->time();
  controller_->reset(t0_);
  if (estimator_) estimator_->reset(t0_, x0_hat_);
  // Labels may depend on the reset (e.g. an estimator sized by x0_hat).
  recorder_ = Recorder(make_layout(), keep_samples_ ? n_ : 0);
  has_true_state_ = !recorder_.layout().true_state.empty();
  row_.assign(recorder_.column_names().size(), 0.0);
  signal_map_.clear();
  for (std::size_t i = 0; i < controller_->signal_labels().size(); ++i) signal_map_.push_back(static_cast<int>(i));
  signals_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(recorder_.layout().controller_signals.size()));
  // Room for every load at once (scenario pulses, live pulses and the spring), so a
  // pulse starting mid-run does not allocate.
  loads_.reserve(scenario_.load_pulses.size() + (live_ ? kMaxLivePulses + 1 : 0));
  clock_->start(t0_);
  started_ = true;
}

void Loop::replace_controller(std::shared_ptr<Controller> next) {
  if (!next) throw std::invalid_argument("loop.replace_controller: no controller given");
  if (next->num_actuators() != num_actuators_) {
    throw std::invalid_argument("loop.replace_controller: controller '" + next->name() + "' has " +
                                std::to_string(next->num_actuators()) + " actuators but the rig has " +
                                std::to_string(num_actuators_));
  }
  std::lock_guard<std::mutex> lock(pending_mutex_);
  pending_ = std::move(next);
}

void Loop::take_pending_controller(double t) {
  std::shared_ptr<Controller> next;
  {
    std::lock_guard<std::mutex> lock(pending_mutex_);
    next.swap(pending_);
  }
  if (!next) return;
  try {
    x_hat_prev_ = controller_->state_estimate();  // a copy: the new one may share its estimator
    next->take_over(t, last_command_, x_hat_prev_);
  } catch (const std::exception& e) {
    last_switch_error_ = std::string("controller '") + next->name() + "' refused the take-over: " + e.what();
    return;  // the old controller keeps running
  }
  controller_ = std::move(next);
  ++switches_;
  last_switch_error_.clear();
  blend_next_ = last_command_.size() == num_actuators_;
  const auto& cols = recorder_.layout().controller_signals;
  signal_map_.clear();
  for (const std::string& l : controller_->signal_labels()) {
    const auto it = std::find(cols.begin(), cols.end(), l);
    signal_map_.push_back(it == cols.end() ? -1 : static_cast<int>(it - cols.begin()));
  }
}

bool Loop::step() {
  if (finished()) return false;
  const char* phase = "start";
  const double tau = static_cast<double>(k_) * scenario_.Ts;
  double t = t0_ + tau;
  try {
    if (!started_) {
      start();
      t = t0_ + tau;
    }
    phase = "controller switch";
    if (started_ && k_ > 0) take_pending_controller(t);

    // No heap allocation from here on once the run is going (tests/alloc): the rig and
    // the controller return references to their own vectors, the rest is in members.
    phase = "rig.read";
    const Measurement& m = rig_->read();  // valid until the next read()
    const Eigen::VectorXd& x = has_true_state_ ? rig_->true_state() : no_state_;
    const Eigen::VectorXd* y_seen = &m.y;  // what the controller sees: m.y + sensor pulses
    if (!measurement_pulse_index_.empty()) {
      y_pulsed_ = m.y;
      add_measurement_pulses(scenario_, tau, measurement_pulse_index_, y_pulsed_);
      y_seen = &y_pulsed_;
    }
    const Eigen::VectorXd& y = *y_seen;

    phase = "reference";
    reference_at(scenario_, tau, r_scenario_);
    if (live_) live_->reference(t, r_scenario_, r_live_);
    const Eigen::VectorXd& r = live_ ? r_live_ : r_scenario_;

    phase = "controller.update";
    u_ = controller_->update(t, y, r);
    if (u_.size() != num_actuators_) {
      throw std::runtime_error("controller '" + controller_->name() + "' returned " +
                               std::to_string(u_.size()) + " values for " +
                               std::to_string(num_actuators_) + " actuators");
    }
    if (!u_.allFinite()) {
      throw std::runtime_error("controller '" + controller_->name() +
                               "' returned a non-finite command");
    }
    if (blend_next_) {
      bumpless_.start(t, last_command_, u_);
      blend_next_ = false;
    } else {
      bumpless_.apply(t, u_);
    }
    last_command_ = u_;

    phase = "rig.write";
    disturbance_torque_at(scenario_, tau, num_actuators_, d_);
    u_cmd_ = u_ + d_;
    loads_at(scenario_, tau, loads_);
    if (live_) live_->add_loads(t, x, loads_, live_record_);
    rig_->write(u_cmd_, loads_);
    const Eigen::VectorXd& applied = rig_->applied_torque();
    const Eigen::VectorXd& u_applied = applied.size() == 0 ? u_cmd_ : applied;

    // The estimator is predictive: estimate() is x̂(t_k) until update() makes it x̂(t_{k+1}).
    if (estimator_) x_hat_ = estimator_->estimate();
    phase = "estimator.update";
    if (estimator_) estimator_->update(t, y, u_applied);

    phase = "record";
    const Eigen::VectorXd& own = controller_->signals();
    if (switches_ == 0 && own.size() == signals_.size()) {
      signals_ = own;
    } else {
      signals_.setConstant(std::numeric_limits<double>::quiet_NaN());
      for (std::size_t i = 0; i < signal_map_.size() && i < static_cast<std::size_t>(own.size()); ++i) {
        if (signal_map_[i] >= 0) signals_[signal_map_[i]] = own[static_cast<Eigen::Index>(i)];
      }
    }
    RecordedSample s;
    s.t = t;
    s.true_state = has_true_state_ ? &x : nullptr;
    s.measurements = &y;
    s.reference = &r;
    s.command = &u_;
    s.disturbance = &d_;
    s.applied = &u_applied;
    s.live_load = live_ ? &live_record_ : nullptr;
    s.controller_signals = &signals_;
    s.estimate = estimator_ ? &x_hat_ : nullptr;
    recorder_.pack(s, row_.data());
    if (keep_samples_) recorder_.record_row(row_.data());
    if (sink_) {
      // The state a view draws: the true one, or where the rig cannot know it (a real
      // rig) the controller's estimate (empty if it has none).
      if (has_true_state_) sink_->on_sample(row_.data(), row_.size(), x);
      else sink_->on_sample(row_.data(), row_.size(), controller_->state_estimate());
    }
    ++k_;
    result_.samples = k_;

    const double t_next = next_time();
    phase = "rig.advance_to";
    t = t_next;
    rig_->advance_to(t_next);
    phase = "clock.wait_until";
    clock_->wait_until(t_next);
  } catch (const std::exception& e) {
    failed_ = true;
    result_.ok = false;
    result_.error = std::string(phase) + "(" + num(t, 10) + "): " + e.what();
  }
  try {
    result_.t_end = rig_->time();
  } catch (const std::exception&) {
    // Keep the last known time; the error (if any) is already recorded.
  }
  result_.overruns = clock_->overruns();
  return !failed_;
}

LoopResult Loop::run_batch(const std::function<std::string()>& stop) {
  while (step()) {
    if (stop && k_ % 256 == 0) {
      if (std::string why = stop(); !why.empty()) {
        failed_ = true;
        result_.ok = false;
        result_.error = "stopped at t = " + num(next_time(), 10) + " s: " + why;
        break;
      }
    }
  }
  return result_;
}

}  // namespace flexlab
