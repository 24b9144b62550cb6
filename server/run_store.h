// RunStore: scripted runs for the REST API (POST /api/runs). An experiment JSON is
// prepared at once (hardware/experiment.h: validated, controllers designed — what
// is refused is refused then, with the field named) and queued; a bounded pool of
// worker threads runs the queue faster than real time; each finished run is written
// under <results_dir>/<id>/ (status.json, summary.json, one CSV per run) so results
// survive a server restart.
//
// Ids are "run-<n>" with n increasing across restarts. States: queued → running →
// done | failed (a run that diverges is done with ok = false in its summary; failed
// means the runner itself stopped, with the error). Limits: at most max_queued runs
// waiting (submit refuses more), and experiments ask for at most max_samples periods
// in all.
#pragma once

#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace flexlab {

struct PreparedExperiment;

struct RunStoreOptions {
  std::string results_dir;
  std::string config_dir;
  int workers = 1;
  int max_queued = 16;
  double max_samples = 2e7;  // periods over all runs of one experiment
};

class RunStore {
 public:
  /// Creates results_dir if needed and reads the runs already there.
  explicit RunStore(RunStoreOptions options);
  /// Waits for the runs in progress, drops the queue (queued runs are marked failed).
  ~RunStore();

  /// Prepares and queues; returns the id. Throws std::invalid_argument naming the
  /// field for a bad experiment, std::length_error when the queue is full.
  std::string submit(const nlohmann::json& experiment);
  /// {"id", "state", "name", "submitted", "error"?, "summary"?} or nothing if unknown.
  std::optional<nlohmann::json> status(const std::string& id) const;
  /// Every run's status without its summary, oldest first.
  nlohmann::json list() const;
  /// Path of a finished run's CSV for run label `run` (empty if none).
  std::string csv_path(const std::string& id, const std::string& run) const;

 private:
  struct Entry {
    std::string id, state, name, error;
    nlohmann::json summary;
    std::vector<std::string> run_labels;
    std::shared_ptr<PreparedExperiment> prepared;
  };
  void work();
  static std::string runs_id(long n);
  void persist(const Entry& e) const;
  nlohmann::json status_json(const Entry& e, bool with_summary) const;

  RunStoreOptions o_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::map<long, Entry> runs_;  // by number
  std::deque<long> queue_;
  long next_ = 1;
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace flexlab
