// The report of one reference step of a joint: the figures `flexlab run` writes under
// summary.step.<plant> and a live session pushes after every step (status.steps) — one
// implementation, so the page and the batch report agree.
//
//   step_deg, rise_time_s (10–90 %), settling_time_s (within settling_tolerance·|Δ|, from
//   the step), overshoot_percent, final_error_deg (at the series' end): step_metrics on y;
//   torque_min/max, peak_abs_torque, peak_torque_deviation (from the equilibrium torque)
//   [N·m]; vibration.<label>: decay_metrics of each listed elastic DOF (peak_m_or_rad is
//   the largest |v − v_end| after the step, e.g. the tip's deflection [m]).
// Units: t [s], y and the reference [rad], tau [N·m], the elastic DOFs [m] or [rad].
#pragma once

#include <Eigen/Dense>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace flexlab {

struct StepSeries {
  Eigen::VectorXd t, y, tau;          // time [s], the stepped joint's angle [rad], its torque [N·m]
  double t_step = 0, y0 = 0, y1 = 0;  // the step: when [s], the reference before and after [rad]
  double torque_eq = 0;               // the torque that holds the equilibrium [N·m]
  std::vector<std::pair<std::string, Eigen::VectorXd>> vibration;  // label, values
};

struct StepReportOptions {
  std::string signal = "q";     // the stepped state's label (reported as is)
  double tolerance = 0.02;      // settling band, a fraction of |Δ|
  double decay_fraction = 0.05; // decay_time: last time above this fraction of the peak
};

nlohmann::json step_report_figures(const StepSeries& s, const StepReportOptions& o = {});

}  // namespace flexlab
