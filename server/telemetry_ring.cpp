#include "server/telemetry_ring.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace flexlab {

TelemetryRing::TelemetryRing(std::size_t cols, std::size_t capacity, std::uint64_t first_seq)
    : cols_(cols), capacity_(capacity), data_(cols * capacity), first_kept_(first_seq), next_(first_seq) {
  if (cols == 0) throw std::invalid_argument("telemetry_ring.cols: must be >= 1");
  if (capacity == 0) throw std::invalid_argument("telemetry_ring.capacity: must be >= 1");
}

void TelemetryRing::on_sample(const double* row, std::size_t n, const Eigen::VectorXd& true_state) {
  std::lock_guard<std::mutex> lock(mu_);
  std::memcpy(&data_[(next_ % capacity_) * cols_], row, sizeof(double) * std::min(n, cols_));
  ++next_;
  if (next_ - first_kept_ > capacity_) first_kept_ = next_ - capacity_;
  if (state_.size() != true_state.size()) state_.resize(true_state.size());
  state_ = true_state;
  t_ = row[0];
}

TelemetryRing::ReadResult TelemetryRing::read(std::uint64_t from, std::size_t max_rows, std::vector<double>& rows,
                                              Eigen::VectorXd& state) const {
  std::lock_guard<std::mutex> lock(mu_);
  ReadResult r;
  const std::uint64_t start = std::clamp(from, first_kept_, next_);
  r.lost = start > from ? start - from : 0;
  r.first_seq = start;
  r.rows = static_cast<std::uint32_t>(std::min<std::uint64_t>(next_ - start, max_rows));
  rows.resize(std::size_t{r.rows} * cols_);
  for (std::uint32_t i = 0; i < r.rows; ++i) {
    std::memcpy(&rows[i * cols_], &data_[((start + i) % capacity_) * cols_], sizeof(double) * cols_);
  }
  if (state.size() != state_.size()) state.resize(state_.size());
  state = state_;
  r.t = t_;
  return r;
}

std::uint64_t TelemetryRing::next_seq() const {
  std::lock_guard<std::mutex> lock(mu_);
  return next_;
}

std::uint64_t TelemetryRing::first_seq() const {
  std::lock_guard<std::mutex> lock(mu_);
  return first_kept_;
}

void TelemetryRing::set_state(const Eigen::VectorXd& true_state, double t) {
  std::lock_guard<std::mutex> lock(mu_);
  state_ = true_state;
  t_ = t;
}

void TelemetryRing::start_at(std::uint64_t seq) {
  std::lock_guard<std::mutex> lock(mu_);
  if (next_ != first_kept_) throw std::logic_error("telemetry_ring.start_at: the ring has rows");
  first_kept_ = next_ = seq;
}

}  // namespace flexlab
