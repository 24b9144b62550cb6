#include "server/lap_watch.h"

#include <cmath>
#include <stdexcept>
#include <utility>

namespace flexlab {

LapWatch::LapWatch(TrackingColumns columns, double period)
    : columns_(std::move(columns)), period_(period), cur_(columns_), done_(columns_) {
  if (!std::isfinite(period) || !(period > 0)) throw std::invalid_argument("LapWatch: the period must be > 0");
}

void LapWatch::on_sample(const double* row) {
  const double t = row[0];
  // (1e-9: a lap's first period at exactly k·period, whatever t's rounding)
  const long lap = static_cast<long>(std::floor(t / period_ + 1e-9));
  if (lap != lap_) {
    if (lap_ >= 0 && cur_.samples() > 0) {  // the previous lap is done (a lap not taken yet is replaced)
      std::swap(done_, cur_);
      done_lap_ = lap_;
      done_first_ = t_first_;
      done_last_ = t_last_;
      complete_ = true;
    }
    cur_.clear();
    lap_ = lap;
    t_first_ = t;
  }
  cur_.add(row);
  t_last_ = t;
}

nlohmann::json LapWatch::take() {
  nlohmann::json r = done_.report();
  r["lap"] = done_lap_;
  r["t_start_s"] = done_first_;
  r["t_end_s"] = done_last_;
  r["samples"] = done_.samples();
  complete_ = false;
  return r;
}

}  // namespace flexlab
