// TelemetryRing: the last `capacity` control-period rows of a live session, each
// numbered by a sequence number that only grows, plus the latest true state —
// what every WebSocket client reads from at its own pace. The Loop's thread
// writes (SampleSink: one row copy under a short mutex); clients read from their
// own cursor, at most kTelemetryChunkRows rows per read, so the Loop's thread waits
// at most one such copy (about 30 µs for the L-shape's 110 columns) for the lock. A client whose cursor has fallen
// more than `capacity` rows behind has lost the rows in between and is told so.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <mutex>
#include <vector>

#include "hardware/sample_sink.h"

namespace flexlab {

/// Rows a reader copies under the ring's lock at once.
inline constexpr std::size_t kTelemetryChunkRows = 1024;

class TelemetryRing : public SampleSink {
 public:
  /// cols: values per row; capacity ≥ 1 rows; first_seq: the number of the first row.
  TelemetryRing(std::size_t cols, std::size_t capacity, std::uint64_t first_seq = 0);

  void on_sample(const double* row, std::size_t n, const Eigen::VectorXd& true_state) override;

  struct ReadResult {
    std::uint64_t first_seq = 0;  // number of the first row copied
    std::uint32_t rows = 0;       // rows copied
    std::uint64_t lost = 0;       // rows between `from` and first_seq no longer kept
    double t = 0;                 // time of the latest row [s] (0 before the first)
  };
  /// Copies rows from seq `from` on (at most max_rows) into `rows` (resized) and
  /// the latest true state into `state`.
  ReadResult read(std::uint64_t from, std::size_t max_rows, std::vector<double>& rows,
                  Eigen::VectorXd& state) const;
  /// The number the next row will get.
  std::uint64_t next_seq() const;
  /// The number of the oldest row kept (next_seq() if none).
  std::uint64_t first_seq() const;
  /// Sets the latest state and its time without a row (a run not yet started).
  void set_state(const Eigen::VectorXd& true_state, double t);
  /// Renumbers an empty ring so its first row gets `seq` (a new run continuing
  /// the numbers of the one before). Throws std::logic_error if it has rows.
  void start_at(std::uint64_t seq);
  std::size_t cols() const { return cols_; }
  std::size_t capacity() const { return capacity_; }

 private:
  std::size_t cols_, capacity_;
  mutable std::mutex mu_;
  std::vector<double> data_;  // capacity × cols, row (seq % capacity)
  std::uint64_t first_kept_, next_;
  Eigen::VectorXd state_;
  double t_ = 0;
};

}  // namespace flexlab
