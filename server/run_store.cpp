#include "server/run_store.h"

#include <filesystem>
#include <fstream>
#include <regex>
#include <stdexcept>

#include "hardware/experiment.h"
#include "model/json_fields.h"

namespace flexlab {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {
const std::regex& id_pattern() {
  static const std::regex re("run-([0-9]{1,12})");
  return re;
}
}  // namespace

RunStore::RunStore(RunStoreOptions options) : o_(std::move(options)) {
  if (o_.workers < 1 || o_.workers > 16) throw std::invalid_argument("runs.workers: expected 1 … 16");
  if (o_.max_queued < 1) throw std::invalid_argument("runs.max_queued: must be ≥ 1");
  fs::create_directories(o_.results_dir);
  // Runs of earlier servers: their status.json (a run interrupted then is failed).
  for (const auto& d : fs::directory_iterator(o_.results_dir)) {
    std::smatch mt;
    const std::string name = d.path().filename().string();
    if (!d.is_directory() || !std::regex_match(name, mt, id_pattern())) continue;
    const long n = std::stol(mt[1]);
    next_ = std::max(next_, n + 1);
    Entry e;
    e.id = name;
    try {
      const json st = json_load_file((d.path() / "status.json").string());
      e.state = st.value("state", "failed");
      e.name = st.value("name", "");
      e.error = st.value("error", "");
      e.run_labels = st.value("runs", std::vector<std::string>{});
      if (e.state != "done") {
        e.state = "failed";
        if (e.error.empty()) e.error = "the server stopped before the run finished";
      }
      if (fs::exists(d.path() / "summary.json")) e.summary = json_load_file((d.path() / "summary.json").string());
    } catch (const std::exception& ex) {
      e.state = "failed";
      e.error = std::string("unreadable status: ") + ex.what();
    }
    runs_[n] = std::move(e);
  }
  for (int i = 0; i < o_.workers; ++i) workers_.emplace_back([this] { work(); });
}

RunStore::~RunStore() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
    for (long n : queue_) {
      runs_[n].state = "failed";
      runs_[n].error = "the server stopped before the run started";
      runs_[n].prepared.reset();
      persist(runs_[n]);
    }
    queue_.clear();
  }
  cv_.notify_all();
  for (auto& t : workers_) t.join();
}

std::string RunStore::submit(const json& experiment) {
  // Names become file names and mechanism (robot) paths are read: plain names only.
  static const std::regex name_re("[A-Za-z0-9_-]{1,64}"), mech_re("mechanisms/[A-Za-z0-9_-]{1,64}\\.json");
  if (!experiment.is_object()) throw std::invalid_argument("experiment: expected an object");
  if (!std::regex_match(json_string(experiment, "name", "experiment"), name_re)) {
    throw std::invalid_argument("experiment.name: letters, digits, '_' and '-' only (it names files)");
  }
  static const std::regex robot_re("robots/[A-Za-z0-9_-]{1,64}\\.json");
  if (experiment.contains("robot")) {  // a cable-robot experiment (hardware/cable_experiment.h)
    if (!std::regex_match(json_string(experiment, "robot", "experiment"), robot_re)) {
      throw std::invalid_argument("experiment.robot: expected \"robots/<name>.json\"");
    }
  } else if (!std::regex_match(json_string(experiment, "mechanism", "experiment"), mech_re)) {
    throw std::invalid_argument("experiment.mechanism: expected \"mechanisms/<name>.json\"");
  }
  // Preparing designs the controllers: done here, outside the lock.
  std::shared_ptr<PreparedExperiment> pe = prepare_experiment(experiment, o_.config_dir);
  if (static_cast<double>(prepared_samples(*pe)) > o_.max_samples) {
    throw std::invalid_argument("experiment.scenario.duration: " + std::to_string(prepared_samples(*pe)) +
                                " control periods in all, at most " + std::to_string(static_cast<long>(o_.max_samples)));
  }
  std::lock_guard<std::mutex> lock(mu_);
  if (static_cast<int>(queue_.size()) >= o_.max_queued) {
    throw std::length_error("runs: " + std::to_string(queue_.size()) + " runs are already waiting");
  }
  const long n = next_++;
  Entry& e = runs_[n];
  e.id = runs_id(n);
  e.state = "queued";
  e.name = experiment.value("name", "");
  e.prepared = std::move(pe);
  fs::create_directories(fs::path(o_.results_dir) / e.id);
  std::ofstream(fs::path(o_.results_dir) / e.id / "experiment.json") << experiment.dump(1) << "\n";
  persist(e);
  queue_.push_back(n);
  cv_.notify_one();
  return e.id;
}

void RunStore::work() {
  for (;;) {
    long n = 0;
    std::shared_ptr<PreparedExperiment> pe;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      n = queue_.front();
      queue_.pop_front();
      Entry& e = runs_[n];
      e.state = "running";
      pe = std::move(e.prepared);
      persist(e);
    }
    std::string error;
    ExperimentResult res;
    try {
      res = run_prepared(*pe);
      const fs::path dir = fs::path(o_.results_dir) / runs_id(n);
      write_experiment_outputs(res, dir.string());
      std::ofstream(dir / "summary.json") << res.summary.dump(1) << "\n";
    } catch (const std::exception& ex) {
      error = ex.what();
    }
    std::lock_guard<std::mutex> lock(mu_);
    Entry& e = runs_[n];
    e.state = error.empty() ? "done" : "failed";
    e.error = error;
    e.summary = res.summary;
    for (const auto& r : res.runs) e.run_labels.push_back(r.plant);
    persist(e);
  }
}

std::string RunStore::runs_id(long n) { return "run-" + std::to_string(n); }

void RunStore::persist(const Entry& e) const {
  const fs::path dir = fs::path(o_.results_dir) / e.id;
  fs::create_directories(dir);
  const json st = {{"id", e.id}, {"state", e.state}, {"name", e.name}, {"error", e.error}, {"runs", e.run_labels}};
  const fs::path tmp = dir / "status.json.tmp";
  std::ofstream(tmp) << st.dump(1) << "\n";
  fs::rename(tmp, dir / "status.json");
}

json RunStore::status_json(const Entry& e, bool with_summary) const {
  json j = {{"id", e.id}, {"state", e.state}, {"name", e.name}, {"runs", e.run_labels}};
  if (!e.error.empty()) j["error"] = e.error;
  if (with_summary && !e.summary.is_null()) j["summary"] = e.summary;
  return j;
}

std::optional<json> RunStore::status(const std::string& id) const {
  std::smatch mt;
  if (!std::regex_match(id, mt, id_pattern())) return std::nullopt;
  std::lock_guard<std::mutex> lock(mu_);
  const auto it = runs_.find(std::stol(mt[1]));
  if (it == runs_.end()) return std::nullopt;
  return status_json(it->second, true);
}

json RunStore::list() const {
  std::lock_guard<std::mutex> lock(mu_);
  json out = json::array();
  for (const auto& [n, e] : runs_) out.push_back(status_json(e, false));
  return out;
}

std::string RunStore::csv_path(const std::string& id, const std::string& run) const {
  const std::optional<json> st = status(id);
  if (!st || (*st)["state"] != "done") return {};
  for (const auto& l : (*st)["runs"]) {
    if (l == run) {
      const fs::path p = fs::path(o_.results_dir) / id / ((*st)["name"].get<std::string>() + "_" + run + ".csv");
      return fs::exists(p) ? p.string() : std::string();
    }
  }
  return {};
}

}  // namespace flexlab
