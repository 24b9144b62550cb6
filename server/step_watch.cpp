#include "server/step_watch.h"

#include <algorithm>
#include <cmath>

namespace flexlab {

namespace {

void reserve(std::vector<double>& v, std::size_t n) { v.assign(n, 0.0); }

}  // namespace

StepWatch::StepWatch(StepWatchConfig c) : c_(std::move(c)) {
  if (std::isfinite(c_.initial_reference)) {
    have_ref_ = true;
    ref_ = c_.initial_reference;
  }
  capacity_ = static_cast<std::size_t>(std::clamp(std::ceil(c_.window / c_.Ts), 2.0, 200000.0));
  for (Record* r : {&cur_, &done_}) {
    reserve(r->t, capacity_);
    reserve(r->y, capacity_);
    reserve(r->tau, capacity_);
    reserve(r->vib, capacity_ * c_.vibration.size());
  }
}

void StepWatch::start(double t, double y0, double y1) {
  cur_.n = 0;
  cur_.t_step = t;
  cur_.y0 = y0;
  cur_.y1 = y1;
  last_change_ = t;
  recording_ = true;
}

void StepWatch::finish() {
  std::swap(cur_, done_);  // O(1): the vectors' buffers change hands
  complete_ = true;
  recording_ = false;
}

void StepWatch::on_sample(const double* row, const double* x) {
  const double t = row[0], ref = row[c_.ref_column];
  if (!have_ref_) {
    have_ref_ = true;
    ref_ = ref;
  }
  if (ref != ref_) {
    if (recording_ && t - last_change_ <= 1.5 * c_.Ts) {  // a ramp goes on
      cur_.y1 = ref;
      last_change_ = t;
    } else {
      if (recording_) finish();
      start(t, ref_, ref);
    }
    ref_ = ref;
  }
  if (!recording_) return;
  const std::size_t i = cur_.n++;
  cur_.t[i] = t;
  cur_.y[i] = x[c_.joint_state];
  cur_.tau[i] = row[c_.tau_column];
  const std::size_t k = c_.vibration.size();
  for (std::size_t j = 0; j < k; ++j) cur_.vib[i * k + j] = x[c_.vibration[j].second];
  if (cur_.n == capacity_) finish();
}

StepSeries StepWatch::take() {
  complete_ = false;
  const Record& r = done_;
  const auto n = static_cast<Eigen::Index>(r.n);
  StepSeries s;
  s.t = Eigen::Map<const Eigen::VectorXd>(r.t.data(), n);
  s.y = Eigen::Map<const Eigen::VectorXd>(r.y.data(), n);
  s.tau = Eigen::Map<const Eigen::VectorXd>(r.tau.data(), n);
  s.t_step = r.t_step;
  s.y0 = r.y0;
  s.y1 = r.y1;
  s.torque_eq = c_.torque_eq;
  const auto k = static_cast<Eigen::Index>(c_.vibration.size());
  for (Eigen::Index j = 0; j < k; ++j) {
    Eigen::VectorXd v(n);
    for (Eigen::Index i = 0; i < n; ++i) v[i] = r.vib[static_cast<std::size_t>(i * k + j)];
    s.vibration.emplace_back(c_.vibration[static_cast<std::size_t>(j)].first, std::move(v));
  }
  return s;
}

}  // namespace flexlab
