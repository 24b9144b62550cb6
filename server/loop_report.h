// The loop analysis of a live mechanism session (GET /api/sessions/{id}/loop): the
// session's controller, designed from its current spec on the run's design context,
// on the design mechanism linearised at the present joint angles (zero-order hold at
// the session's Ts; the measurement as the rig's sensors give it) — closed-loop poles
// and the loop gain at the plant input with its margins (control/loop_analysis.h).
// Limits, saturation and the plant's live overrides (E, ρ ×) are left out: it is the
// linear design loop at this angle.
//   {"controller", "q_deg", "Ts", "poles": [{re, im, abs, omega_rad_s, zeta}],
//    "unstable", "gain_margin_db", "phase_crossover_rad_s", "phase_margin_deg",
//    "gain_crossover_rad_s" (null where |L| or arg L never crosses), "loop": {omega_rad_s,
//    magnitude_db, phase_deg}, "model"}
// A law that is not linear (MPC, hybrid; open loop and delayed state feedback are not
// provided yet) or a cable-robot session:
// std::invalid_argument "controller.type: …" / "system: …" (the route answers
// {"analysed": false, field, detail}).
#pragma once

#include <Eigen/Dense>
#include <functional>

#include <nlohmann/json.hpp>

#include "hardware/experiment/prepared_run.h"

namespace flexlab {

/// run: the session's run (its design context, designer and Ts); x_now: the state drawn ([u̇, q̇, u, q]); check: called between the steps (it may throw).
nlohmann::json loop_report(const PreparedRun& run, const nlohmann::json& controller_spec, const Eigen::VectorXd& x_now,
                           const std::function<void()>& check = {});

}  // namespace flexlab
