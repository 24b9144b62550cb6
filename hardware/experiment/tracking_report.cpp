#include "hardware/experiment/tracking_report.h"

#include <algorithm>
#include <cmath>

namespace flexlab {

namespace {

int index_of(const std::vector<std::string>& names, const std::string& name) {
  const auto it = std::find(names.begin(), names.end(), name);
  return it == names.end() ? -1 : static_cast<int>(it - names.begin());
}

constexpr const char* kAxes[3] = {"x", "y", "theta"};

}  // namespace

TrackingColumns tracking_columns(const std::vector<std::string>& names) {
  TrackingColumns c;
  c.truth = index_of(names, "true.x") >= 0;
  for (int a = 0; a < 3; ++a) {
    c.pose[a] = index_of(names, (c.truth ? std::string("true.") : std::string("ctrl.p_hat.")) + kAxes[a]);
    c.ref[a] = index_of(names, "ref." + std::to_string(a));
  }
  for (std::size_t i = 1; i <= TrackingAccumulator::kMaxCables; ++i) {
    const int t = index_of(names, "ctrl.T" + std::to_string(i));
    if (t < 0) break;
    c.tension.push_back(t);
    c.torque.push_back(index_of(names, "tau." + std::to_string(i - 1)));
  }
  c.feasible = index_of(names, "ctrl.feasible");
  return c;
}

void TrackingAccumulator::add(const double* row) {
  const TrackingColumns& c = *c_;
  for (int a = 0; a < 3; ++a) {
    if (c.pose[a] < 0 || c.ref[a] < 0) continue;
    const double e = row[c.pose[a]] - row[c.ref[a]];
    sum_sq_[a] += e * e;
    max_abs_[a] = std::max(max_abs_[a], std::abs(e));
  }
  for (std::size_t i = 0; i < c.tension.size(); ++i) {
    const double T = row[c.tension[i]];
    t_lo_ = std::min(t_lo_, T);
    t_hi_ = std::max(t_hi_, T);
    if (c.torque[i] >= 0) tau_peak_ = std::max(tau_peak_, std::abs(row[c.torque[i]]));
  }
  if (c.feasible >= 0 && row[c.feasible] < 0.5) ++infeasible_;
  ++n_;
}

void TrackingAccumulator::clear() { *this = TrackingAccumulator(*c_); }

nlohmann::json TrackingAccumulator::report() const {
  const TrackingColumns& c = *c_;
  nlohmann::json out;
  out["pose_source"] = c.truth ? "true" : "estimate";
  if (n_ == 0) return out;
  for (int a = 0; a < 3; ++a) {
    if (c.pose[a] < 0 || c.ref[a] < 0) continue;
    out[kAxes[a]] = {{"rms_error", std::sqrt(sum_sq_[a] / static_cast<double>(n_))}, {"max_error", max_abs_[a]}};
  }
  if (std::isfinite(t_lo_)) {
    out["tension_min"] = t_lo_;
    out["tension_max"] = t_hi_;
    out["peak_torque"] = tau_peak_;
  }
  if (c.feasible >= 0) out["infeasible_periods"] = infeasible_;
  return out;
}

}  // namespace flexlab
