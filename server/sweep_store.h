// SweepStore: parameter sweeps posted to the server (POST /api/sweeps), run one at a
// time on a worker thread at low CPU priority into <results>/<id>/ (the folder
// `flexlab sweep --out` writes: manifest.json, points/, <name>.csv), and their status
// (GET /api/sweeps/{id}) and table (?format=csv|json). Ids are "sweep-<n>", or
// "<instance>-sweep-<n>" with --instance (like the runs of run_store.h).
//
// Budgets: the manifest's own (hardware/experiment/sweep.h: 8 axes, 10 000 points);
// each point within the runs' per-experiment periods (--run-max-samples); all points
// together at most max_periods control periods; max_queued sweeps waiting.
#pragma once

#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <vector>

namespace flexlab {

struct SweepStoreOptions {
  std::string results_dir;
  std::string config_dir;
  std::string instance{};
  double max_point_periods = 2e6;  // one point's control periods (as a scripted run's)
  double max_periods = 4e7;        // all points' together
  std::size_t max_points = 2000;   // points of one posted sweep (the CLI's cap is 10 000)
  int max_queued = 4;
  int nice = 10;
};

class SweepStore {
 public:
  explicit SweepStore(SweepStoreOptions o);
  /// Stops the running sweep before its next point (its other points read "not run") and joins.
  ~SweepStore();
  /// Checks the manifest (std::invalid_argument naming "sweep.…"), its cost
  /// (std::length_error over a budget), queues it; std::overflow_error when the queue is full.
  std::string submit(const nlohmann::json& manifest);
  /// {"id", "name", "state": queued|running|done|failed, "points", "done", "failed", "error", "href"…}.
  std::optional<nlohmann::json> status(const std::string& id) const;
  /// The table (CSV text) of a sweep: finished points' rows, "not run" for the others.
  std::optional<std::string> table(const std::string& id) const;
  nlohmann::json list() const;

 private:
  struct Entry {
    std::string id, name, state = "queued", error;
    nlohmann::json manifest;
    std::size_t points = 0, done = 0, failed = 0;
    std::vector<std::string> axes, collect;  // the table's column names
  };
  void work();
  nlohmann::json status_json(const Entry& e) const;

  SweepStoreOptions o_;
  std::regex id_pattern_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::map<long, Entry> sweeps_;
  std::deque<long> queue_;
  long next_ = 1;
  bool stopping_ = false;
  std::thread worker_;
};

}  // namespace flexlab
