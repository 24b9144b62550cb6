// The unit of every recorder column (hardware/recorder.h), for the layout message and
// the exports' units row: SI as the recorder stores it ("m", "rad", "m/s", "rad/s",
// "N", "N·m", "s"), "µs" for a solve time, "1" for a flag, count or index, "" where
// the column's unit is not known (an estimator's augmented states).
//   t                     s
//   true.X, y.X, est.X    the unit of state X (state_units, parallel to state_labels:
//                         Mechanism::state_units(), cable_state_units())
//   ref.i                 reference_units[i] (a joint angle, a pose coordinate)
//   cmd.i, dist.i, tau.i  N·m
//   live.node             1;  live.fx, live.fy, live.fz: N
//   ctrl.S                signal_unit(S): the signals of the shipped controllers, by name
#pragma once

#include <string>
#include <vector>


namespace flexlab {

/// The unit of a controller signal (the part after "ctrl."), "" for a name not known:
/// lqr.saturated / saturated 1; e, p_term, i_term, d_term, u_unsat (PID on q) rad and
/// N·m; mpc.status/iterations/active 1, mpc.solve_us µs, mpc.d_u N·m, mpc.slack the
/// softened output's unit (""); force.raw/estimate N, hybrid.delta rad; the cable
/// robot's p_hat.x/y m, p_hat.theta rad, v_hat.* m/s and rad/s, F.x/y N, F.M N·m,
/// T<i> N, lambda N, margin N, feasible 1, fk_residual m, slack_cable 1;
/// e.<state> (an LTI law's error) the state's unit from `state_unit`.
std::string signal_unit(const std::string& signal, const std::vector<std::string>& state_labels,
                        const std::vector<std::string>& state_units);

/// The unit of each of `columns` (the rules above).
std::vector<std::string> column_units(const std::vector<std::string>& columns,
                                      const std::vector<std::string>& state_labels,
                                      const std::vector<std::string>& state_units,
                                      const std::vector<std::string>& reference_units);

}  // namespace flexlab
