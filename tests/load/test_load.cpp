// The load test of the live server (bounded, loopback only): 20 live sessions
// with one streaming client each, a classroom of 30 watchers on the first session
// (protocol 3, permessage-deflate, subscribed to the dashboard's columns as float32,
// as the page does), plus 5 clients that connect and then never read. Over 30 s
// every session must keep its pace (real-time factor ≥ 0.95, judged from the
// simulated time its frames carry against the wall) and every client must receive
// every telemetry row (consecutive sequence numbers, no lag); the stalled clients
// must not slow anyone. Runs alone (RUN_SERIAL).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <iostream>
#include <thread>

#include "../server/test_client.h"
#include "server/protocol.h"

using namespace flexlab;
using namespace flexlab::test;
using nlohmann::json;

namespace test_load {

constexpr int kSessions = 20;
constexpr int kStalled = 5;
constexpr int kWatchers = 30;
// What the dashboard's L-shape page subscribes to (web/js/mechanism_page.js columns(); the
// browser test prints the page's list): "t" first, as this test reads it there.
const std::vector<std::string> kPageColumns = {"t", "true.q", "ref.0", "cmd.0", "dist.0", "tau.0", "live.node", "live.fx",
                                               "live.fy", "live.fz", "true.u25", "ctrl.hybrid.delta", "ctrl.force.estimate",
                                               "ctrl.mpc.solve_us"};
constexpr double kSeconds = 30.0;

struct ClientStats {
  long rows = 0, frames = 0, gaps = 0, lost = 0, errors = 0;
  double t_first = -1, t_last = -1, wall = 0;
  std::string failure;
};

// columns: empty, a protocol 2 client of every column; else protocol 3 with deflate, subscribed.
void stream(unsigned short port, const std::string& target, ClientStats& st,
            const std::vector<std::string>& columns = {}) {
  try {
    const bool v3 = !columns.empty();
    WsClient ws(port, v3 ? target + (target.find('?') == std::string::npos ? "?" : "&") + "protocol=3" : target, {}, v3);
    const json layout = ws.read_json("layout");
    if (v3) {
      json names = json::array();
      for (const std::string& c : columns) {
        if (std::find(layout["columns"].begin(), layout["columns"].end(), c) != layout["columns"].end()) names.push_back(c);
      }
      ws.send(json{{"cmd", "subscribe"}, {"columns", names}}.dump());
    }
    bool subscribed = !v3;
    std::uint64_t next = 0;
    bool first = true;
    const auto t0 = std::chrono::steady_clock::now();
    std::chrono::steady_clock::time_point w_first{};
    while (true) {
      const std::string m = ws.read();
      if (ws.text()) {
        const json j = json::parse(m);
        if (j["type"] == "lag" || j["type"] == "error") ++st.errors;
        continue;
      }
      const DecodedFrame f = decode_frame(m);
      if (!subscribed) {  // a watcher counts from its subscription's first frame on
        if (f.header.subscription == 0) continue;
        subscribed = true;
      }
      ++st.frames;
      st.lost += static_cast<long>(f.header.lost);
      if (!first && f.header.first_seq != next) ++st.gaps;
      if (first && f.header.rows > 0) {
        first = false;
        st.t_first = f.telemetry[0];
        w_first = std::chrono::steady_clock::now();
      }
      if (f.header.rows == 0) continue;
      next = f.header.first_seq + f.header.rows;
      st.rows += f.header.rows;
      st.t_last = f.telemetry[(f.header.rows - 1) * f.header.cols];
      const auto now = std::chrono::steady_clock::now();
      st.wall = std::chrono::duration<double>(now - w_first).count();
      if (std::chrono::duration<double>(now - t0).count() > kSeconds) break;
    }
    ws.close();
  } catch (const std::exception& e) {
    st.failure = e.what();
  }
}

TEST(Load, TwentyLiveSessionsAndThirtyWatchersKeepPaceAndGetEverySampleDespiteStalledClients) {
  ServerOptions o;
  o.threads = 2;
  o.max_sessions_per_client = kSessions;  // every client of this test comes from 127.0.0.1
  TestServer s(o);
  std::vector<json> sessions;
  for (int i = 0; i < kSessions; ++i) {
    const Reply r = request(s.port, http::verb::post, "/api/sessions", "{}");
    ASSERT_EQ(r.status, 201u) << r.body;
    sessions.push_back(r.json());
  }
  // Stalled clients: upgrade, shrink the receive buffer so the server's writes back
  // up quickly, and never read again.
  std::vector<std::unique_ptr<WsClient>> stalled;
  for (int i = 0; i < kStalled; ++i) {
    stalled.push_back(std::make_unique<WsClient>(s.port, sessions[i]["watch"].get<std::string>()));
    stalled.back()->socket().set_option(boost::asio::socket_base::receive_buffer_size(4096));
  }
  std::vector<ClientStats> stats(kSessions + kWatchers);
  std::vector<std::thread> clients;
  for (int i = 0; i < kSessions; ++i) {
    clients.emplace_back(stream, s.port, sessions[i]["ws"].get<std::string>(), std::ref(stats[i]),
                         std::vector<std::string>{});
  }
  for (int i = 0; i < kWatchers; ++i) {
    clients.emplace_back(stream, s.port, sessions[0]["watch"].get<std::string>(), std::ref(stats[kSessions + i]),
                         kPageColumns);
  }
  for (auto& t : clients) t.join();

  double rtf_min = 1e9, rtf_sum = 0;
  long rows_min = 1L << 60;
  for (int i = 0; i < kSessions + kWatchers; ++i) {
    const ClientStats& st = stats[i];
    ASSERT_TRUE(st.failure.empty()) << "client " << i << ": " << st.failure;
    EXPECT_EQ(st.gaps, 0) << "client " << i;
    EXPECT_EQ(st.lost, 0) << "client " << i;
    EXPECT_EQ(st.errors, 0) << "client " << i;
    // Every row between the first and the last seen arrived.
    EXPECT_EQ(st.rows, std::lround((st.t_last - st.t_first) / 1e-3) + 1) << "client " << i;
    const double rtf = (st.t_last - st.t_first) / st.wall;
    rtf_min = std::min(rtf_min, rtf);
    rtf_sum += rtf;
    rows_min = std::min(rows_min, st.rows);
    EXPECT_GE(rtf, 0.95) << "client " << i;
  }
  std::cout << "load: " << kSessions << " sessions, " << kWatchers << " watchers of one, " << kStalled
            << " stalled clients, " << kSeconds << " s: real-time factor min " << rtf_min << ", mean "
            << rtf_sum / (kSessions + kWatchers) << "; rows per client min " << rows_min << ", frames per client "
            << stats[0].frames << ", per watcher " << stats[kSessions].frames << std::endl;
  RecordProperty("rtf_min", std::to_string(rtf_min));
  // The server still answers, and the stalled clients' sessions still run.
  EXPECT_EQ(request(s.port, http::verb::get, "/api/health").status, 200u);
  const json st = request(s.port, http::verb::get, "/api/sessions/" + sessions[0]["id"].get<std::string>()).json();
  EXPECT_EQ(st["state"], "running");
  // The stalled clients really stalled: what they can still read (frames buffered
  // in the kernel, then a lag notice, the server's close after its idle timeout,
  // or silence) is far less than the live clients received.
  long buffered = 0;
  bool lag = false, closed = false;
  try {
    while (!lag && buffered < 100000) {
      const std::optional<std::string> m = stalled[0]->read_for(std::chrono::seconds(3));
      if (!m) break;  // silent: the server sends it nothing more
      if (!stalled[0]->text()) {
        ++buffered;
      } else {
        lag = json::parse(*m)["type"] == "lag";
      }
    }
  } catch (const std::exception&) {
    closed = true;
  }
  EXPECT_LT(buffered, stats[0].frames * 3 / 4);
  std::cout << "load: a stalled client could read " << buffered << " frames afterwards, then "
            << (lag ? "a lag notice" : closed ? "the server's close" : "3 s of silence") << std::endl;
}

}  // namespace test_load
