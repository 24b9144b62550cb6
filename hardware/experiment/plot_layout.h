// PlotLayout: the plots that reproduce an experiment's thesis figure, named in its config
// ("plots": [...]) and copied into its summary, so the run viewer (web/runs.html) and
// `flexlab plot <run-dir>` (server/run_plot.h) draw the same charts. One plot = one chart:
//
//   {"title": "Fig. 4.3: joint angle", "columns": ["true.q", "ref.0"], "scale": 57.29577951308232,
//    "unit": "deg", "minus_equilibrium_torque": false, "runs": ["1kHz_nonlinear"]}
//
//   columns   1 … 8 CSV column names (docs/protocol.md §3.2), each drawn for every run shown
//   minus     a column subtracted from each before scaling: a tracking error is
//             {"columns": ["true.x"], "minus": "ref.0"}; default none ("")
//   scale     multiplies every value (rad → deg: 180/π); default 1
//   unit      the y axis's unit after scaling ("deg", "N·m", "mm"); default ""
//   minus_equilibrium_torque  subtract the experiment's τ_e (summary.equilibrium_torque[0]) after
//             scaling: the thesis plots τ − τ_e; default false
//   runs      which run labels ("1kHz_nonlinear"); default every run of the experiment
// At most 8 plots. Errors name the field ("experiment.plots[1].columns[0]").
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace flexlab {

inline constexpr std::size_t kMaxPlots = 8, kMaxPlotColumns = 8;

/// The config's "plots" (absent: []) checked and with every default filled in; `path` is
/// the config's own ("experiment"). Throws FieldError.
nlohmann::json plot_layouts(const nlohmann::json& config, const std::string& path);

}  // namespace flexlab
