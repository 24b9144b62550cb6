// Tracking figures of a planar end-effector (the cable robot, thesis ch. 7), accumulated
// one control period at a time, so the batch report of a run (`flexlab run`'s
// summary.tracking, hardware/experiment/cable/cable_experiment.h) and a live session's laps
// (server/lap_watch.h) are one implementation:
//   per axis x, y [m] and θ [rad]: rms_error = √(mean (p − r)²), max_error = max |p − r|,
//   p the true pose where the rig knows it ("pose_source": "true"), else the
//   controller's estimate ("estimate"), r the reference;
//   tension_min / tension_max [N] over the commanded tensions ctrl.T1 …,
//   peak_torque [N·m] = max |tau.i|; infeasible_periods: periods with ctrl.feasible < 0.5.
// A row is the Loop's (hardware/recorder.h): TrackingColumns says where each value is.
// add() allocates nothing.
#pragma once

#include <array>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace flexlab {

struct TrackingColumns {
  bool truth = false;                   // the pose is the true one (else the estimate)
  std::array<int, 3> pose{-1, -1, -1};  // true.x / ctrl.p_hat.x …; −1: absent
  std::array<int, 3> ref{-1, -1, -1};   // ref.0 … ref.2
  std::vector<int> tension, torque;     // ctrl.T<i>, tau.<i−1>, as many as there are tensions
  int feasible = -1;                    // ctrl.feasible
};

/// Finds the columns in a row's names (the recorder's column_names()).
TrackingColumns tracking_columns(const std::vector<std::string>& names);

class TrackingAccumulator {
 public:
  static constexpr std::size_t kMaxCables = 16;
  explicit TrackingAccumulator(const TrackingColumns& c) : c_(&c) {}
  /// One period's row.
  void add(const double* row);
  void clear();
  std::size_t samples() const { return n_; }
  /// The figures (above) over the rows added; axes without columns are left out.
  nlohmann::json report() const;

 private:
  const TrackingColumns* c_;
  std::size_t n_ = 0;
  std::array<double, 3> sum_sq_{}, max_abs_{};
  double t_lo_ = std::numeric_limits<double>::infinity(), t_hi_ = -std::numeric_limits<double>::infinity();
  double tau_peak_ = 0;
  long infeasible_ = 0;
};

}  // namespace flexlab
