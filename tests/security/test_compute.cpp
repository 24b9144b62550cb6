// Hardening item 4: heavy work ran on the two HTTP threads and starved live sessions
// (three looping Bode requests dropped a watcher to 1.65 fps with 3.2 s gaps; two
// μ-synthesis runs posted at once froze it 6.5 s), and SIGTERM could not stop a
// server busy in a long design. Every request whose cost grows with its parameters now
// runs on the compute pool (niced, a share per client address, a deadline), and
// SIGTERM stops the server within 2 s.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "../server/test_client.h"
#include "server_process.h"

using namespace flexlab::test;
using nlohmann::json;
using steady = std::chrono::steady_clock;

namespace {

// The most expensive requests the caps allow, one kind per client address.
struct Heavy {
  const char* from;
  const char* method;
  std::string target, body;
};

std::vector<Heavy> heaviest() {
  std::ifstream in(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/fig5_19_mu_step.json");
  json mu = json::parse(in, nullptr, true, true);
  mu["scenario"]["duration"] = 2.0;  // the μ design is the cost of the POST; the run is the run worker's
  return {
      {"127.0.0.2", "GET", "/api/bode?mechanism=lshape&q=90&outputs=q,u25,u7,u8&points=5000", ""},
      {"127.0.0.3", "GET", "/api/family?mechanism=lshape&q=90&outputs=q&E=0.8,0.9,1,1.1,1.2&rho=0.8,0.9,1,1.1,1.2&points=1600", ""},
      {"127.0.0.4", "GET", "/api/robust?experiment=fig5_19_mu_step&points=1000", ""},
      {"127.0.0.5", "POST", "/api/runs", mu.dump()},
  };
}

}  // namespace

TEST(SecurityCompute, FourClientsAtTheCapsStallNeitherAWatcherNorTheHealthCheck) {
  namespace fs = std::filesystem;
  const fs::path results = fs::temp_directory_path() / ("flexlab_load_" + std::to_string(::getpid()));
  ServerProcess srv({"--results", results.string()});
  const unsigned short port = srv.port();
  const json s = json::parse(http_raw(port, "POST", "/api/sessions", "{}").body);
  const std::string watch = s["watch"];

  std::atomic<bool> stop{false};
  std::atomic<long> answered{0}, refused{0};
  std::vector<std::thread> load;
  for (const Heavy& h : heaviest()) {
    load.emplace_back([&, h] {
      while (!stop) {
        const RawReply r = http_raw(port, h.method, h.target, h.body, "", std::chrono::milliseconds(120000), h.from);
        (r.status == 200 || r.status == 202 ? answered : refused)++;
        if (r.status == 429 || r.status == 503) std::this_thread::sleep_for(std::chrono::milliseconds(200));
      }
    });
  }
  std::this_thread::sleep_for(std::chrono::seconds(2));  // the pool is busy now

  // The watcher: frames at its display rate (30 Hz), timed over 12 s.
  long frames = 0;
  double max_gap = 0, worst_health = 0;
  std::thread health([&] {
    while (!stop) {
      const auto t0 = steady::now();
      const RawReply r = http_raw(port, "GET", "/api/health", "", "", std::chrono::milliseconds(5000), "127.0.0.6");
      const double dt = std::chrono::duration<double>(steady::now() - t0).count();
      if (r.status != 200) worst_health = 1e9;
      worst_health = std::max(worst_health, dt);
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  });
  {
    WsClient ws(port, watch);
    auto last = steady::now();
    const auto t0 = last, end = t0 + std::chrono::seconds(12);
    while (steady::now() < end) {
      const auto m = ws.read_for(std::chrono::milliseconds(1000));
      if (!m) break;
      if (ws.text()) continue;
      const auto now = steady::now();
      if (frames > 0) max_gap = std::max(max_gap, std::chrono::duration<double>(now - last).count());
      last = now;
      ++frames;
    }
    const double seconds = std::chrono::duration<double>(steady::now() - t0).count();
    const double fps = frames / seconds;
    stop = true;
    std::printf("watcher: %.1f frames/s, largest gap %.0f ms; /api/health at worst %.1f ms; %ld heavy answers, "
                "%ld refused (429/503) while it watched; server RSS %ld MB\n",
                fps, 1e3 * max_gap, 1e3 * worst_health, answered.load(), refused.load(), srv.rss_kb() / 1024);
    EXPECT_GE(fps, 25.0);
    EXPECT_LE(max_gap, 0.250);
  }
  health.join();
  for (auto& t : load) t.join();
  EXPECT_LE(worst_health, 0.100);
  EXPECT_GT(answered.load(), 4);  // the heavy requests were served too, not just refused
  EXPECT_TRUE(srv.alive());
  fs::remove_all(results);
}

TEST(SecurityCompute, SigtermStopsAServerBusyDesigningWithinTwoSeconds) {
  namespace fs = std::filesystem;
  const fs::path results = fs::temp_directory_path() / ("flexlab_term_" + std::to_string(::getpid()));
  ServerProcess srv({"--results", results.string()});
  const unsigned short port = srv.port();
  std::vector<std::thread> busy;
  for (const Heavy& h : heaviest()) {
    busy.emplace_back([&, h] { http_raw(port, h.method, h.target, h.body, "", std::chrono::milliseconds(60000), h.from); });
  }
  http_raw(port, "POST", "/api/sessions", "{}");
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // μ designs and Bode sweeps under way
  const double took = srv.terminate(std::chrono::milliseconds(5000));
  std::printf("SIGTERM → exit in %.2f s\n", took);
  EXPECT_GT(took, 0.0) << "still running 5 s after SIGTERM";
  EXPECT_LE(took, 2.0);
  for (auto& t : busy) t.join();
  fs::remove_all(results);
}

TEST(SecurityCompute, OneClientCannotHoldMoreThanItsShare) {
  ServerProcess srv({});
  const unsigned short port = srv.port();
  // 12 robust designs at once from one address: 8 are taken (one runs, seven wait),
  // the rest are refused with 429 at once; another address is served meanwhile.
  std::atomic<int> ok{0}, busy{0};
  std::vector<std::thread> t;
  for (int i = 0; i < 12; ++i) {
    t.emplace_back([&] {
      const RawReply r = http_raw(port, "GET", "/api/robust?experiment=fig5_14_robust_step&points=50", "", "",
                                  std::chrono::milliseconds(60000), "127.0.0.7");
      (r.status == 200 ? ok : busy)++;
    });
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const auto t0 = steady::now();
  const RawReply other = http_raw(port, "GET", "/api/modes?mechanism=lshape&q=0&count=3", "", "",
                                  std::chrono::milliseconds(10000), "127.0.0.8");
  const double waited = std::chrono::duration<double>(steady::now() - t0).count();
  for (auto& th : t) th.join();
  EXPECT_EQ(other.status, 200);
  EXPECT_LT(waited, 1.0) << "another client waited behind this one's queue";
  EXPECT_EQ(ok.load(), 8);
  EXPECT_EQ(busy.load(), 4);
}

TEST(SecurityCompute, ARequestPastItsDeadlineIsAnswered504AndCancelled) {
  ServerProcess srv({"--compute-deadline", "1"});
  const unsigned short port = srv.port();
  const auto t0 = steady::now();
  const RawReply r = http_raw(port, "GET", "/api/robust?experiment=fig5_19_mu_step&points=200");
  const double took = std::chrono::duration<double>(steady::now() - t0).count();
  EXPECT_EQ(r.status, 504) << r.body;
  EXPECT_LT(took, 1.5);
  // The μ design stopped at its next D-K iteration: the pool is free again soon.
  std::this_thread::sleep_for(std::chrono::seconds(3));
  const RawReply after = http_raw(port, "GET", "/api/modes?mechanism=lshape&q=0&count=3");
  EXPECT_EQ(after.status, 200);
}
