// Recorder: one row per control period of a Loop run, stored by column.
//
// Columns, in this order (i = 0-based actuator / reference index, SI units):
//   t                   time t_k [s] at the start of the period
//   true.<label>        the rig's true state (only if the rig knows it)
//   y.<label>           the measurements, as the controller saw them
//   ref.<i>             the reference r(τ_k)
//   cmd.<i>             the controller's command u [N·m]
//   dist.<i>            the scenario's disturbance torque [N·m]
//   tau.<i>             the torque applied by the rig: cmd + dist, after its saturation [N·m]
//   live.node, live.fx, live.fy, live.fz   the live load (hardware/live_inputs.h): its node
//                       (1-based, 0 = none) and total force [N] (only with live inputs)
//   ctrl.<label>        the controller's signals
//   est.<label>         the estimator's estimate x̂(t_k) (only with an estimator)
// Column names are exact: column("y.q"), column("tau.0").
#pragma once

#include <Eigen/Dense>
#include <iosfwd>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace flexlab {

/// The labels of each group of columns.
struct RecorderLayout {
  std::vector<std::string> true_state{};  // empty if the rig has no true state
  std::vector<std::string> measurements{};
  int reference_size = 0;
  int num_actuators = 0;
  std::vector<std::string> controller_signals{};
  std::vector<std::string> estimate{};  // empty without an estimator
  bool live_load = false;               // the live.* columns
};

/// One period's values; sizes must match the layout.
struct RecordedSample {
  double t = 0.0;
  const Eigen::VectorXd* true_state = nullptr;  // may be null iff layout.true_state is empty
  const Eigen::VectorXd* measurements = nullptr;
  const Eigen::VectorXd* reference = nullptr;
  const Eigen::VectorXd* command = nullptr;
  const Eigen::VectorXd* disturbance = nullptr;
  const Eigen::VectorXd* applied = nullptr;
  const Eigen::VectorXd* controller_signals = nullptr;
  const Eigen::VectorXd* estimate = nullptr;  // may be null iff layout.estimate is empty
  const Eigen::VectorXd* live_load = nullptr;  // [node, fx, fy, fz]; null iff !layout.live_load
};

class Recorder {
 public:
  Recorder() = default;
  /// Reserves room for expected_samples rows (at most 2^24 values up front; more grow).
  Recorder(const RecorderLayout& layout, long expected_samples);

  /// Appends one row. Throws std::invalid_argument naming the group on a size mismatch.
  void record(const RecordedSample& s);
  /// Writes the sample as one row of column_names().size() values, in column order
  /// (what record() stores; the live server streams it). Same checks as record().
  void pack(const RecordedSample& s, double* row) const;
  /// Appends a row made by pack().
  void record_row(const double* row);

  long samples() const { return rows_; }
  const RecorderLayout& layout() const { return layout_; }
  const std::vector<std::string>& column_names() const { return names_; }
  bool has_column(std::string_view name) const;
  /// A whole column; throws std::out_of_range naming the column if it does not exist.
  Eigen::VectorXd column(std::string_view name) const;
  /// One value: row (0-based sample) and column name.
  double value(long row, std::string_view name) const;
  /// Row `row` (0 … samples() − 1) into out[0 … column_names().size() − 1], as pack() wrote it.
  void copy_row(long row, double* out) const;

  /// CSV: a header line of column names, then one line per sample, each number
  /// in its shortest exact (round-trip) decimal form. Throws std::runtime_error
  /// naming the file if it cannot be written.
  void write_csv(const std::string& path) const;
  void write_csv(std::ostream& out) const;

 private:
  std::size_t index_of(std::string_view name) const;
  void add_group(const std::string& prefix, const std::vector<std::string>& labels);
  void add_indexed(const std::string& prefix, int n);

  RecorderLayout layout_;
  std::vector<std::string> names_;
  std::unordered_map<std::string, std::size_t> index_;
  std::vector<std::vector<double>> columns_;
  long rows_ = 0;
  std::vector<double> scratch_;
};

/// Appends one CSV line to `out`: the n values comma-separated, each in its
/// shortest exact (round-trip) decimal form, then '\n' (Recorder::write_csv's rows).
void append_csv_row(std::string& out, const double* row, std::size_t n);

}  // namespace flexlab
