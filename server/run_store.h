// RunStore: scripted runs for the REST API (POST /api/runs). An experiment JSON is
// prepared at once (hardware/experiment/experiment.h: validated, controllers designed — what
// is refused is refused then, with the field named) and queued; a bounded pool of
// worker threads (niced like the compute pool) runs the queue faster than real
// time; each finished run is written under <results_dir>/<id>/ (status.json,
// summary.json, one CSV per run) so results survive a server restart.
//
// Ids are "run-<n>" with n increasing across restarts. States: queued → running →
// done | failed (a run that diverges is done with ok = false in its summary; failed
// means the runner itself stopped, with the error: the server stopped, the run's
// deadline passed). A run the server did not finish is failed on restart, and its
// status.json says so.
//
// Budgets (checked at submit, std::length_error with the figure → 413):
//   max_samples        control periods over all runs of one experiment
//   max_bytes          its CSV bytes at most (kCsvBytesPerValue per recorded value, a
//                      bound; in memory 8 bytes per value while it runs)
//   results_max_bytes  the whole results folder: the oldest finished runs are deleted
//                      first to make room (said on stderr); when that is not enough the
//                      run is refused (std::range_error → 507)
//   run_deadline       wall time of one experiment's runs; past it the run fails
// and at most max_queued runs wait (std::overflow_error → 429).
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <vector>

namespace flexlab {

struct PreparedExperiment;

/// The most CSV text one recorded value takes: the longest shortest-form double is 24
/// characters ("-2.2250738585072014e-308"), and a comma.
inline constexpr double kCsvBytesPerValue = 25.0;

struct RunStoreOptions {
  std::string results_dir;
  std::string config_dir;
  int workers = 1;
  int max_queued = 16;
  double max_samples = 2e6;          // periods over all runs of one experiment
  double max_bytes = 1e9;            // estimated CSV bytes of one experiment
  double results_max_bytes = 1e10;   // the results folder
  std::chrono::seconds run_deadline{1800};
  int nice = 10;                     // the workers' CPU priority
  std::string instance{};            // ids "<instance>-run-<n>"; only those runs of the folder are its own
};

class RunStore {
 public:
  /// Creates results_dir if needed and reads the runs already there.
  explicit RunStore(RunStoreOptions options);
  /// Cancels the runs in progress, drops the queue (queued runs are marked failed), joins.
  ~RunStore();

  /// Prepares and queues; returns the id. Throws std::invalid_argument naming the
  /// field for a bad experiment, std::length_error over a budget, std::range_error
  /// when the results quota cannot make room, std::overflow_error when the queue is
  /// full. `check` is called while preparing (it may throw to stop: the request's deadline).
  std::string submit(const nlohmann::json& experiment, const std::function<void()>& check = {});
  /// {"id", "state", "name", "submitted", "error"?, "summary"?} or nothing if unknown.
  std::optional<nlohmann::json> status(const std::string& id) const;
  /// Every run's status without its summary, oldest first.
  nlohmann::json list() const;
  /// Path of a finished run's CSV for run label `run` (empty if none).
  std::string csv_path(const std::string& id, const std::string& run) const;
  /// Asks the running runs to stop (they fail at their next check) and drops the queue.
  void cancel_all();
  /// Waits at most `grace` until no run is running; true if none is.
  bool wait_idle(std::chrono::milliseconds grace);
  /// Marks every run not finished as failed with `why`, in its status.json too (the
  /// process is about to end without waiting for them).
  void fail_unfinished(const std::string& why);
  /// Bytes the finished runs' folders take (what the quota counts).
  double used_bytes() const;

 private:
  struct Entry {
    std::string id, state, name, error;
    nlohmann::json summary;
    std::vector<std::string> run_labels;
    std::shared_ptr<PreparedExperiment> prepared;
    double bytes = 0;     // on disk once finished; the estimate while queued or running
  };
  void work();
  std::string runs_id(long n) const;
  void persist(const Entry& e) const;
  nlohmann::json status_json(const Entry& e, bool with_summary) const;
  void make_room(double bytes);  // with mu_ held

  RunStoreOptions o_;
  std::regex id_pattern_;  // this server's run ids
  mutable std::mutex mu_;
  std::condition_variable cv_, idle_cv_;
  std::map<long, Entry> runs_;  // by number
  std::deque<long> queue_;
  long next_ = 1;
  int running_ = 0;
  bool stopping_ = false;
  std::atomic<bool> cancel_{false};
  std::vector<std::thread> workers_;
};

}  // namespace flexlab
