// LapWatch: the tracking figures of a live cable-robot session, lap after lap. A
// repeating path (hardware/planar_trajectory.h, "repeat": true) starts over every
// `period` seconds; lap k is the periods with t in [k·period, (k+1)·period). Fed every
// control period on the Loop's thread (allocation-free) with the Loop's row; at the
// first period of the next lap the finished lap's figures (hardware/experiment/tracking_report.h,
// the code of `flexlab run`'s summary.tracking) wait for the session thread, which takes
// them (take(), allocates) and lists them (status.laps). A lap that starts part-way (the
// session began or was retuned inside it) is still reported, with its start time.
// Units: SI, t [s].
#pragma once

#include <nlohmann/json.hpp>

#include "hardware/experiment/tracking_report.h"

namespace flexlab {

class LapWatch {
 public:
  /// columns: where the row's values are (tracking_columns of the recorder's names);
  /// period [s] > 0: the path's duration.
  LapWatch(TrackingColumns columns, double period);
  LapWatch(const LapWatch&) = delete;  // (its accumulators point at its columns)
  LapWatch& operator=(const LapWatch&) = delete;

  /// One period: row[0] is t [s].
  void on_sample(const double* row);
  /// A lap is complete and not yet taken.
  bool complete() const { return complete_; }
  /// The complete lap: {"lap" (k, from 0), "t_start_s", "t_end_s", "samples", figures …}.
  nlohmann::json take();
  /// The lap being recorded: its number, or −1 before the first period.
  long recording() const { return lap_; }
  double period() const { return period_; }

 private:
  TrackingColumns columns_;
  double period_;
  TrackingAccumulator cur_, done_;
  long lap_ = -1, done_lap_ = -1;
  double t_first_ = 0, t_last_ = 0, done_first_ = 0, done_last_ = 0;
  bool complete_ = false;
};

}  // namespace flexlab
