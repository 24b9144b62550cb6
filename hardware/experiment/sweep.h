// Parameter sweeps: a manifest (config/sweeps/*.json) names a base experiment, axes over
// any of its fields by JSON pointer, and the report figures to collect; its points are
// the axes' product, expanded deterministically (point i always has the same values and
// the id "p<i>", zero-padded), each run as its own experiment.
//
//   { "name": "fig4_7_length_grid", "title": "…",
//     "base": "experiments/fig4_7_mpc_length.json",
//     "patch": { "variants": null },             // JSON merge patch on the base, optional
//     "run": "nonlinear",                        // whose figures (default: the first run)
//     "axes": [ { "name": "L", "pointer": "/plant_overrides/length_scale",
//                 "values": [0.8, 1.0, 1.2] }                        // a list, or
//               { …, "range": { "from": 0.7, "to": 1.3, "count": 25 } }  // evenly, ends included, or
//               { …, "random": { "count": 20, "seed": 7, "uniform": [0.9, 1.1] } }  // or "integer": [lo, hi]
//             ],
//     "collect": [ "step.overshoot_percent", "step.settling_time_s", … ] }
//
// A figure "<report>.<field>[.<field>…]" is summary[report][run][field]… of the point's
// run (e.g. "step.vibration.u25.late_amplitude"); "runs.real_time_factor" reads the
// run's entry of summary.runs. Missing figures are empty cells. Random draws use
// std::mt19937_64 (specified by the standard: the same numbers everywhere) and a
// 53-bit mantissa, so a manifest means the same points on every machine.
// Every refusal is std::invalid_argument naming the manifest field ("sweep.axes[1].pointer").
#pragma once

#include <nlohmann/json.hpp>
#include <functional>
#include <string>
#include <vector>

namespace flexlab {

struct SweepAxis {
  std::string name;                  // the table's column
  std::string pointer;               // RFC 6901, into the (patched) base experiment
  std::vector<nlohmann::json> values;
};

struct SweepManifest {
  std::string name, title;
  nlohmann::json base;               // the base experiment, patched
  std::string run;                   // "" = the first run
  std::vector<SweepAxis> axes;
  std::vector<std::string> collect;  // figure paths
  nlohmann::json source;             // the manifest as given (resume checks it is unchanged)
};

struct SweepPoint {
  std::string id;                    // "p0000" …
  std::vector<nlohmann::json> values;  // one per axis
  nlohmann::json experiment;         // the base with the values set
};

/// Limits: at most 8 axes, 10 000 points, 64 figures.
inline constexpr std::size_t kMaxSweepAxes = 8, kMaxSweepPoints = 10000, kMaxSweepFigures = 64;

/// Reads a manifest; `base` experiments are found under config_dir ("experiments/<name>.json").
SweepManifest sweep_from_json(const nlohmann::json& manifest, const std::string& config_dir);

/// The points in order (the last axis varies fastest). Each pointer must name a member
/// whose parent object exists in the base (std::invalid_argument "sweep.axes[i].pointer").
std::vector<SweepPoint> sweep_points(const SweepManifest& m);

/// One table row's figures from a point's experiment summary (NaN-free JSON: null when absent).
std::vector<nlohmann::json> sweep_figures(const SweepManifest& m, const nlohmann::json& summary);

/// A table written by sweep_csv_header/sweep_csv_row as JSON: {"columns": […], "rows":
/// [[…], …]}, numbers as numbers, empty cells null, the rest strings.
nlohmann::json sweep_table_json(const std::string& csv);

/// The CSV header and one row (values printed with 17 significant digits).
std::string sweep_csv_header(const SweepManifest& m);
std::string sweep_csv_row(const SweepManifest& m, const SweepPoint& p, const std::vector<nlohmann::json>& figures,
                          const std::string& error);

struct SweepProgress {
  std::size_t done = 0, total = 0, skipped = 0, failed = 0;
  double elapsed_s = 0;
};

struct SweepOptions {
  std::string out_dir;
  std::string config_dir;
  unsigned jobs = 0;                 // 0: every core
  bool resume = false;               // keep points already done (points/<id>.json)
  std::function<void(const SweepProgress&)> progress{};  // after every point, from the workers
  std::function<bool()> stop{};      // asked before each point: true ends the sweep early (points left not run)
  /// A share of the points (their indices: one Slurm array task's, sweep_slurm.h): the
  /// sweep folder must hold this manifest already; no checks first, no table after.
  std::vector<std::size_t> only{};
};

struct SweepResult {
  std::size_t points = 0, ran = 0, skipped = 0, failed = 0;
  double wall_s = 0;                 // the whole sweep, checks and table included
  double points_s = 0;               // Σ over the points run of their run_experiment times
  unsigned workers = 0;
  std::string table;                 // <out_dir>/<name>.csv
};

/// Runs the sweep on a local pool: checks the first and the last point's experiments
/// fully before anything runs (a bad value refused with its field), writes each point's
/// summary and figures to <out_dir>/points/<id>.json as it finishes and the table
/// <out_dir>/<name>.csv at the end (rows in point order). With resume the manifest
/// must equal the one in <out_dir>/manifest.json, and the points done without error are
/// kept (a failed one runs again); without it, a folder holding a sweep is refused. A
/// point that fails is a row with its error (and counted); it does not stop the others.
SweepResult run_sweep(const SweepManifest& m, const SweepOptions& o);

/// Checks that `out_dir` may hold this sweep (a folder holding another manifest's, or
/// this one's without resume, is refused: std::invalid_argument), prepares the first and
/// the last point, and writes <out_dir>/manifest.json: what run_sweep does first.
void start_sweep(const SweepManifest& m, const std::string& out_dir, const std::string& config_dir, bool resume);

/// Whether point p has a record in <out_dir>/points made without error.
bool sweep_point_done(const std::string& out_dir, const SweepPoint& p);

/// The table from the records in <out_dir>/points, rows in point order (a point without
/// a record reads "not run"), written to <out_dir>/<name>.csv; counts the failed and
/// missing points in `failed`. The table run_sweep writes, from whichever executor ran them.
SweepResult collect_sweep(const SweepManifest& m, const std::string& out_dir);

/// collect_sweep's table as text, not written (a sweep still running: its rows so far);
/// the failed or missing points and the points' own run times added to *failed, *points_s.
std::string sweep_table_from_records(const SweepManifest& m, const std::string& out_dir,
                                     std::size_t* failed = nullptr, double* points_s = nullptr);

}  // namespace flexlab
