#include "hardware/experiment/step_report.h"

#include <numbers>

#include "hardware/experiment/step_metrics.h"

namespace flexlab {

nlohmann::json step_report_figures(const StepSeries& s, const StepReportOptions& o) {
  constexpr double kDeg = 180.0 / std::numbers::pi;
  nlohmann::json out = nlohmann::json::object();
  const StepMetrics sm = step_metrics(s.t, s.y, s.t_step, s.y0, s.y1, o.tolerance);
  out["signal"] = o.signal;
  out["step_deg"] = (s.y1 - s.y0) * kDeg;
  out["rise_time_s"] = sm.rise_time;
  out["settling_time_s"] = sm.settling_time;
  out["settling_tolerance"] = o.tolerance;
  out["overshoot_percent"] = sm.overshoot_percent;
  out["final_error_deg"] = sm.final_error * kDeg;
  if (s.tau.size() > 0) {
    out["torque_min"] = s.tau.minCoeff();
    out["torque_max"] = s.tau.maxCoeff();
    out["peak_abs_torque"] = s.tau.cwiseAbs().maxCoeff();
    out["peak_torque_deviation"] = (s.tau.array() - s.torque_eq).abs().maxCoeff();
  }
  for (const auto& [label, v] : s.vibration) {
    const DecayMetrics dm = decay_metrics(s.t, v, s.t_step, o.decay_fraction);
    out["vibration"][label] = {{"peak_m_or_rad", dm.peak}, {"decay_time_s", dm.decay_time},
                               {"late_amplitude", dm.late_amplitude}};
  }
  return out;
}

}  // namespace flexlab
