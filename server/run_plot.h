// RunPlot: a finished run's charts as SVG files, for papers (`flexlab plot <run-dir>
// --out DIR`): the plots its experiment names (summary "plots", hardware/experiment/
// plot_layout.h) or, when it names none, the joint angle and torque of a mechanism
// (the pose of a cable robot). A run directory is what `flexlab run --out` writes or a
// results folder of `POST /api/runs` holds: a *summary.json and one <name>_<label>.csv
// per run. Each curve is read through read_run_series (server/run_series.h) at two
// points per pixel column: every row when they fit, else the min/max envelope, so a
// long run draws in constant memory and no peak is lost.
//
// The SVG: 800 × 420 px, a title, axes with ticks in the layout's unit, one <polyline
// class="curve" data-run="<label>" data-column="<column>"> per run and column, a legend.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace flexlab {

/// One curve of a chart: its points in data units (t [s], value after scale and offset).
struct PlotCurve {
  std::string run, column;
  std::vector<double> t, y;
};

/// The SVG text of one chart. NaN values break a curve.
std::string svg_chart(const std::string& title, const std::string& unit, const std::vector<PlotCurve>& curves);

/// Draws every plot of the run in `run_dir` into `out_dir` (created) as
/// <name>_plot<k>.svg; returns the files written. Throws std::runtime_error naming what
/// is missing (no summary, a CSV, a column the CSV lacks).
std::vector<std::string> plot_run_dir(const std::string& run_dir, const std::string& out_dir);

}  // namespace flexlab
