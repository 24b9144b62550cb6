// RunSeries: some columns of a scripted run's CSV (server/run_store.h), read for a plot
// without loading the file whole (GET /api/runs/{id}/series, the run viewer
// web/runs.html). One streaming pass over the file; memory O(points × columns).
//
//   rows of [from, to] ≤ points   every row, as written (t and each column)
//   more                          the min/max envelope in points/2 equal time buckets of
//                                 [from, to]: two points per bucket, at the time of its
//                                 first and last row, each column's smaller and larger
//                                 value in the order they occur (NaNs skipped; a bucket of
//                                 NaNs gives NaN twice) — what web/js/charts.js decimate()
//                                 draws for the live charts, so a peak is never lost
//
// The CSV is the run's own: a header of column names, "t" first [s], one row per
// control period; empty or non-numeric fields read as NaN. Units as the header's names
// say (docs/protocol.md §3.2).
#pragma once

#include <cstddef>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace flexlab {

/// Caps of one request (docs/security.md).
inline constexpr std::size_t kMaxSeriesColumns = 32;
inline constexpr std::size_t kMinSeriesPoints = 2, kMaxSeriesPoints = 20000;

struct RunSeriesRequest {
  std::vector<std::string> columns;  // names of the CSV's header (not "t": it always comes)
  std::string minus;                 // a column subtracted from each, row by row, before any
                                     // bucketing (a tracking error: true.x − ref.0); "" none
  double from = -std::numeric_limits<double>::infinity();  // [s]
  double to = std::numeric_limits<double>::infinity();     // [s]
  std::size_t points = 2000;  // at most this many points per column come back
};

struct RunSeries {
  std::vector<std::string> columns;         // as asked
  std::vector<double> t;                    // [s]
  std::vector<std::vector<double>> values;  // per column, as long as t
  std::size_t rows = 0;                     // rows of the CSV in [from, to]
  bool decimated = false;                   // the min/max envelope, not every row
};

/// The CSV's column names (its header). Throws std::runtime_error when it cannot be read.
std::vector<std::string> run_csv_columns(const std::string& csv_path);

/// Reads the request's columns of [from, to]. Throws FieldError naming "columns[i]"
/// (or "minus") for a name the header lacks; std::runtime_error when the file cannot be read.
/// `check` runs every 4096 lines (the request's deadline: it may throw to stop).
RunSeries read_run_series(const std::string& csv_path, const RunSeriesRequest& request,
                          const std::function<void()>& check = {});

}  // namespace flexlab
