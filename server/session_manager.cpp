#include "server/session_manager.h"

#include <filesystem>
#include <regex>

#include "model/config_files.h"
#include "model/json_fields.h"
#include "server/access.h"

namespace flexlab {

using nlohmann::json;

SessionManager::SessionManager(SessionManagerOptions options) : o_(std::move(options)) {
  if (o_.max_sessions < 1) throw std::invalid_argument("sessions.max_sessions: must be >= 1");
  reaper_ = std::thread([this] {
    std::unique_lock<std::mutex> lock(mu_);
    while (!stopping_) {
      cv_.wait_for(lock, std::chrono::seconds(1));
      if (stopping_) break;
      lock.unlock();
      reap();
      lock.lock();
    }
  });
}

SessionManager::~SessionManager() { stop_all(); }

void SessionManager::stop_all() {
  std::map<std::string, std::shared_ptr<LiveSession>> all;
  {
    std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
    all.swap(sessions_);
  }
  cv_.notify_all();
  if (reaper_.joinable() && reaper_.get_id() != std::this_thread::get_id()) reaper_.join();
  for (auto& [id, s] : all) s->request_stop();  // all at once, then each joined
  for (auto& [id, s] : all) s->stop();
  std::lock_guard<std::mutex> lock(mu_);
  owner_.clear();
}

// One session at a time drives the rig (call with mu_ held).
void SessionManager::require_rig_free() const {
  if (rig_reserved_) json_error("body.hardware", "another hardware session is being created");
  for (const auto& [id, s] : sessions_) {
    if (s->hardware()) json_error("body.hardware", "the rig is in use by session " + id + " (delete it first)");
  }
}

namespace {
int owned_by(const std::map<std::string, std::string>& owner, const std::string& client) {
  int n = 0;
  for (const auto& [id, c] : owner) n += c == client;
  return n;
}
}  // namespace

std::shared_ptr<LiveSession> SessionManager::create(const json& req, const std::function<void()>& check,
                                                    const std::string& client) {
  const std::string P = "body";
  if (!req.is_object()) json_error(P, "expected an object");
  for (auto it = req.begin(); it != req.end(); ++it) {
    static const char* known[] = {"preset", "experiment", "run", "speed", "hardware"};
    if (std::find(std::begin(known), std::end(known), it.key()) == std::end(known)) {
      json_error("body." + it.key(), "unknown field (expected preset, experiment, run, speed, hardware)");
    }
  }
  if (req.contains("preset") && req.contains("experiment")) json_error("body.experiment", "give a preset or an experiment, not both");
  const bool hardware = json_bool(req, "hardware", P, false);
  if (hardware && o_.rig_url.empty()) {
    json_error("body.hardware", "this server has no rig (start it with flexlab serve --rig udp://HOST:PORT)");
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (static_cast<int>(sessions_.size()) >= o_.max_sessions) {
      throw std::length_error("at most " + std::to_string(o_.max_sessions) + " live sessions");
    }
    if (owned_by(owner_, client) >= o_.max_sessions_per_client) {
      throw std::length_error("at most " + std::to_string(o_.max_sessions_per_client) +
                              " live sessions per client address (delete one first)");
    }
    if (hardware) {
      require_rig_free();
      rig_reserved_ = true;  // until this session is in the map or has failed
    }
  }
  struct Release {
    SessionManager* m;
    bool on;
    ~Release() {
      if (!on) return;
      std::lock_guard<std::mutex> lock(m->mu_);
      m->rig_reserved_ = false;
    }
  } release{this, hardware};
  SessionSource src;
  if (req.contains("experiment")) {
    if (!req["experiment"].is_object()) json_error("body.experiment", "expected an experiment object");
    src.experiment = req["experiment"];
  } else {
    src.preset = json_string(req, "preset", P, o_.default_preset);
    src.experiment = load_config(config_file(o_.config_dir, "experiments", src.preset, "body.preset"),
                                 "experiments/" + src.preset + ".json", "body.preset");
  }
  static const std::regex run_ok("[A-Za-z0-9_+.-]{1,64}");  // labels such as E+30_nonlinear
  src.run = json_string(req, "run", P, "");
  if (!src.run.empty() && !std::regex_match(src.run, run_ok)) json_error("body.run", "expected a run label such as nonlinear");
  LiveSessionOptions lo;
  lo.config_dir = o_.config_dir;
  lo.speed = json_number(req, "speed", P, 1.0, kMinSpeed, kMaxSpeed);
  lo.telemetry_seconds = o_.telemetry_seconds;
  if (hardware) {
    if (lo.speed != 1.0) json_error("body.speed", "a hardware session runs at 1x");
    lo.rig_url = o_.rig_url;
    lo.realtime = o_.realtime;
    lo.stale_periods = o_.stale_periods;
    lo.rig_watchdog_periods = o_.rig_watchdog_periods;
    lo.rig_key = o_.rig_key;
    lo.rig_insecure_no_key = o_.rig_insecure_no_key;
  }
  std::string id;
  {
    std::lock_guard<std::mutex> lock(mu_);
    do {
      id = (o_.instance.empty() ? std::string() : o_.instance + "-") + "s" + random_hex(5);
    } while (sessions_.count(id));
  }
  std::shared_ptr<LiveSession> s;
  try {
    s = std::make_shared<LiveSession>(id, std::move(src), lo, check);
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    if (msg.rfind("experiment", 0) == 0) throw std::invalid_argument("body." + msg);  // names its field
    throw std::invalid_argument("body.experiment: " + msg);
  }
  std::lock_guard<std::mutex> lock(mu_);
  if (stopping_) throw std::length_error("the server is stopping");
  if (static_cast<int>(sessions_.size()) >= o_.max_sessions) {
    throw std::length_error("at most " + std::to_string(o_.max_sessions) + " live sessions");
  }
  if (owned_by(owner_, client) >= o_.max_sessions_per_client) {
    throw std::length_error("at most " + std::to_string(o_.max_sessions_per_client) +
                            " live sessions per client address (delete one first)");
  }
  sessions_[id] = s;
  owner_[id] = client;
  return s;
}

json SessionManager::rig() const {
  std::lock_guard<std::mutex> lock(mu_);
  json out = {{"url", o_.rig_url.empty() ? json(nullptr) : json(o_.rig_url)}, {"session", nullptr}};
  for (const auto& [id, s] : sessions_) {
    if (s->hardware()) out["session"] = id;
  }
  return out;
}

std::shared_ptr<LiveSession> SessionManager::find(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mu_);
  const auto it = sessions_.find(id);
  return it == sessions_.end() ? nullptr : it->second;
}

json SessionManager::list() const {
  std::vector<std::shared_ptr<LiveSession>> all;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (const auto& [id, s] : sessions_) all.push_back(s);
  }
  json out = json::array();
  for (const auto& s : all) out.push_back(s->status());
  return out;
}

bool SessionManager::remove(const std::string& id) {
  std::shared_ptr<LiveSession> s;
  {
    std::lock_guard<std::mutex> lock(mu_);
    const auto it = sessions_.find(id);
    if (it == sessions_.end()) return false;
    s = it->second;
    sessions_.erase(it);
    owner_.erase(id);
  }
  s->stop();
  return true;
}

int SessionManager::reap() {
  std::vector<std::shared_ptr<LiveSession>> idle;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (auto it = sessions_.begin(); it != sessions_.end();) {
      if (it->second->clients() == 0 && it->second->idle_for() > o_.idle_timeout) {
        idle.push_back(it->second);
        owner_.erase(it->first);
        it = sessions_.erase(it);
      } else {
        ++it;
      }
    }
  }
  for (auto& s : idle) s->stop();
  return static_cast<int>(idle.size());
}

std::size_t SessionManager::size() const {
  std::lock_guard<std::mutex> lock(mu_);
  return sessions_.size();
}

}  // namespace flexlab
