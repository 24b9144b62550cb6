#include "server/compute_pool.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>

namespace flexlab {

void CancelToken::check() const {
  if (flag_.load(std::memory_order_relaxed)) throw Cancelled("cancelled: the server is stopping");
  if (clock::now() > deadline_) throw Cancelled("cancelled: past its deadline");
}

bool lower_thread_priority(int nice) {
  if (nice == 0) return true;
  const auto tid = static_cast<id_t>(::syscall(SYS_gettid));
  return ::setpriority(PRIO_PROCESS, tid, nice) == 0;
}

ComputePool::ComputePool(ComputeOptions options) : o_(options) {
  if (o_.threads < 1 || o_.threads > 64) throw std::invalid_argument("compute.threads: expected 1 … 64");
  if (o_.share < 1) throw std::invalid_argument("compute.share: must be ≥ 1");
  if (o_.per_client < o_.share) throw std::invalid_argument("compute.per_client: must be ≥ share");
  if (o_.max_queued < 1) throw std::invalid_argument("compute.max_queued: must be ≥ 1");
  if (o_.deadline <= std::chrono::milliseconds::zero()) throw std::invalid_argument("compute.deadline: must be > 0");
  if (o_.nice < 0 || o_.nice > 19) throw std::invalid_argument("compute.nice: expected 0 … 19");
  for (int i = 0; i < o_.threads; ++i) workers_.emplace_back([this] { work(); });
}

ComputePool::~ComputePool() {
  stop(std::chrono::milliseconds::zero());
  for (auto& t : workers_) t.join();
}

ComputePool::Admit ComputePool::submit(const std::string& client, Job job, std::shared_ptr<CancelToken>* token_out,
                                       std::chrono::milliseconds deadline) {
  const auto d = deadline > std::chrono::milliseconds::zero() ? deadline : o_.deadline;
  auto token = std::make_shared<CancelToken>(CancelToken::clock::now() + d);
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stopping_) return Admit::stopping;
    if (queued_ >= o_.max_queued) return Admit::full;
    Client& c = clients_[client];  // (an entry is erased when its last job ends)
    if (static_cast<int>(c.queued.size()) + c.running >= o_.per_client) return Admit::client_busy;
    if (c.queued.empty()) turn_.push_back(client);
    c.queued.push_back(Entry{client, std::move(job), token});
    ++queued_;
  }
  if (token_out) *token_out = token;
  cv_.notify_one();
  return Admit::ok;
}

bool ComputePool::take(Entry& out) {
  for (std::size_t k = 0; k < turn_.size(); ++k) {
    const std::string name = turn_.front();
    turn_.pop_front();
    Client& c = clients_[name];
    if (c.running >= o_.share) {
      turn_.push_back(name);  // at its share: its turn passes
      continue;
    }
    out = std::move(c.queued.front());
    c.queued.pop_front();
    if (!c.queued.empty()) turn_.push_back(name);
    ++c.running;
    --queued_;
    return true;
  }
  return false;
}

void ComputePool::work() {
  lower_thread_priority(o_.nice);
  std::unique_lock<std::mutex> lock(mu_);
  for (;;) {
    Entry e;
    cv_.wait(lock, [&] { return stopping_ || take(e); });
    if (stopping_ && !e.job) break;
    ++running_;
    running_tokens_.push_back(e.token);
    lock.unlock();
    try {
      e.job(*e.token);
    } catch (...) {  // a job answers for itself; nothing may end a worker
    }
    e.job = nullptr;  // what it captured goes now, not with the next job
    lock.lock();
    --running_;
    running_tokens_.erase(std::find(running_tokens_.begin(), running_tokens_.end(), e.token));
    auto it = clients_.find(e.client);
    if (--it->second.running == 0 && it->second.queued.empty()) clients_.erase(it);
    idle_cv_.notify_all();
    cv_.notify_all();  // the client's next job may run now
  }
}

bool ComputePool::stop(std::chrono::milliseconds grace) {
  std::vector<Entry> dropped;  // destroyed outside the lock: they may hold connections
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (!stopping_) {
      stopping_ = true;
      for (auto& [name, c] : clients_) {
        for (auto& e : c.queued) {
          e.token->cancel();
          dropped.push_back(std::move(e));
        }
        c.queued.clear();
      }
      queued_ = 0;
      turn_.clear();
      for (auto& t : running_tokens_) t->cancel();
    }
  }
  cv_.notify_all();
  dropped.clear();
  std::unique_lock<std::mutex> lock(mu_);
  return idle_cv_.wait_for(lock, grace, [&] { return running_ == 0; });
}

int ComputePool::jobs_of(const std::string& client) const {
  std::lock_guard<std::mutex> lock(mu_);
  const auto it = clients_.find(client);
  return it == clients_.end() ? 0 : static_cast<int>(it->second.queued.size()) + it->second.running;
}

int ComputePool::running() const {
  std::lock_guard<std::mutex> lock(mu_);
  return running_;
}

}  // namespace flexlab
