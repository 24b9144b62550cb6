// Hardening item 5: unbounded disk and memory. The accepted 2e7 samples were ~46 GB of
// CSV and > 17 GB of memory; "plants" ×1000 or "variants" ×10000 were accepted (4.5 GB
// RSS); a CSV download read the whole file into memory; a session at Ts = 1e-6 built
// 307 MB of telemetry JSON. Now: a per-run sample and byte budget at POST (413 with the
// figure), a results quota with retention, streamed downloads, a lower bound on Ts,
// bounded telemetry.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "server/live_session.h"
#include "server_process.h"

using namespace flexlab;
using namespace flexlab::test;
using nlohmann::json;
namespace fs = std::filesystem;

namespace test_budgets {

json fig3_2(double duration, bool linear_only = true) {
  std::ifstream in(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/fig3_2_lqr_step.json");
  json e = json::parse(in, nullptr, true, true);
  e["scenario"]["duration"] = duration;
  if (linear_only) e["plants"] = {"linear"};
  return e;
}

fs::path scratch(const char* what) {
  const fs::path p = fs::temp_directory_path() / (std::string("flexlab_") + what + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p;
}

json wait_done(unsigned short port, const std::string& id) {
  json st;
  for (int i = 0; i < 600; ++i) {
    st = json::parse(http_raw(port, "GET", "/api/runs/" + id).body);
    if (st["state"] == "done" || st["state"] == "failed") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return st;
}

TEST(SecurityBudgets, ARunOverItsBudgetIsRefusedAtPostWithTheFigure) {
  const fs::path dir = scratch("budget");
  ServerProcess srv({"--results", dir.string(), "--run-max-bytes", "50M"});
  const unsigned short port = srv.port();
  // The reproduction: 2e7 periods were accepted (46 GB of CSV).
  const RawReply samples = http_raw(port, "POST", "/api/runs", fig3_2(2e4).dump());
  EXPECT_EQ(samples.status, 413) << samples.body;
  EXPECT_EQ(json::parse(samples.body)["field"], "experiment.scenario.duration");
  EXPECT_NE(samples.body.find("20000000 control periods"), std::string::npos) << samples.body;
  // Within the samples, over the bytes: 100 s at 1 kHz is ~0.2 GB of CSV.
  const RawReply bytes = http_raw(port, "POST", "/api/runs", fig3_2(100).dump());
  EXPECT_EQ(bytes.status, 413) << bytes.body;
  EXPECT_NE(bytes.body.find("MB of results"), std::string::npos) << bytes.body;
  EXPECT_NE(bytes.body.find("50 MB"), std::string::npos) << bytes.body;
  // Thousands of plants or variants: refused while parsing, before anything is built.
  json many = fig3_2(1);
  many["variants"] = json::array();
  for (int i = 0; i < 10000; ++i) many["variants"].push_back({{"label", "v" + std::to_string(i)}});
  EXPECT_EQ(http_raw(port, "POST", "/api/runs", many.dump()).status, 400);
  EXPECT_LT(srv.rss_kb(), 300 * 1024) << "RSS after the refusals";
  EXPECT_EQ(json::parse(http_raw(port, "GET", "/api/runs").body).size(), 0u);  // nothing was queued
  fs::remove_all(dir);
}

TEST(SecurityBudgets, ADownloadIsStreamedInConstantMemory) {
  const fs::path dir = scratch("stream");
  ServerProcess srv({"--results", dir.string()});
  const unsigned short port = srv.port();
  const RawReply r = http_raw(port, "POST", "/api/runs", fig3_2(60).dump());  // ~130 MB of CSV
  ASSERT_EQ(r.status, 202) << r.body;
  const std::string id = json::parse(r.body)["id"];
  ASSERT_EQ(wait_done(port, id)["state"], "done");
  const auto size = fs::file_size(dir / id / "fig3_2_lqr_step_linear.csv");
  ASSERT_GT(size, 50'000'000u);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const long before = srv.rss_kb();
  // A slow reader: the server must not hold the file in memory while it waits.
  const int fd = tcp_connect(port);
  const std::string req = "GET /api/runs/" + id + "?format=csv&run=linear HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
  ::send(fd, req.data(), req.size(), 0);
  long peak = before;
  std::size_t got = 0;
  char buf[1 << 16];
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (got < size && std::chrono::steady_clock::now() < until) {
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) break;
    got += static_cast<std::size_t>(n);
    if ((got >> 16) % 64 == 0) {
      peak = std::max(peak, srv.rss_kb());
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  ::close(fd);
  std::printf("download of %.0f MB: server RSS %ld → peak %ld MB\n", size / 1e6, before / 1024, peak / 1024);
  EXPECT_GE(got, size);
  EXPECT_LT(peak - before, 32 * 1024) << "the download grew the server by " << (peak - before) / 1024 << " MB";
  fs::remove_all(dir);
}

TEST(SecurityBudgets, TheResultsQuotaDeletesTheOldestFinishedRunFirst) {
  const fs::path dir = scratch("quota");
  ServerProcess srv({"--results", dir.string(), "--results-max-bytes", "70M", "--run-max-bytes", "40M"});
  const unsigned short port = srv.port();
  const auto run = [&] {
    const RawReply r = http_raw(port, "POST", "/api/runs", fig3_2(12).dump());  // ~28 MB of CSV, 36 MB the bound
    EXPECT_EQ(r.status, 202) << r.body;
    const std::string id = json::parse(r.body)["id"];
    EXPECT_EQ(wait_done(port, id)["state"], "done");
    return id;
  };
  const std::string a = run(), b = run();
  EXPECT_TRUE(fs::exists(dir / a));
  const std::string c = run();  // a + b + c would be over 70 MB: a goes
  EXPECT_FALSE(fs::exists(dir / a));
  EXPECT_EQ(http_raw(port, "GET", "/api/runs/" + a).status, 404);
  EXPECT_EQ(http_raw(port, "GET", "/api/runs/" + b).status, 200);
  EXPECT_EQ(http_raw(port, "GET", "/api/runs/" + c + "?format=csv&run=linear").status, 200);
  double total = 0;
  for (const auto& f : fs::recursive_directory_iterator(dir)) {
    if (f.is_regular_file()) total += static_cast<double>(f.file_size());
  }
  EXPECT_LE(total, 70e6);
  fs::remove_all(dir);
}

TEST(SecurityBudgets, SessionsHaveALowerBoundOnTsAndBoundedTelemetry) {
  ServerProcess srv({});
  const unsigned short port = srv.port();
  std::ifstream in(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/live_lshape.json");
  json e = json::parse(in, nullptr, true, true);
  // The reproduction: Ts = 1e-6 ran at 0.09× and its telemetry built 307 MB of JSON.
  e["scenario"]["Ts"] = 1e-6;
  RawReply r = http_raw(port, "POST", "/api/sessions", json{{"experiment", e}}.dump());
  EXPECT_EQ(r.status, 400) << r.body;
  EXPECT_EQ(json::parse(r.body)["field"], "body.experiment.scenario.Ts");
  e["scenario"]["Ts"] = 5e-5;  // a batch run may; a live one may not
  r = http_raw(port, "POST", "/api/sessions", json{{"experiment", e}}.dump());
  EXPECT_EQ(r.status, 400) << r.body;
  EXPECT_EQ(json::parse(r.body)["field"], "body.experiment.scenario.Ts");
  // The fastest a session may run: its telemetry window is bounded in bytes.
  e["scenario"]["Ts"] = kMinLiveTs;
  r = http_raw(port, "POST", "/api/sessions", json{{"experiment", e}}.dump());
  ASSERT_EQ(r.status, 201) << r.body;
  const std::string id = json::parse(r.body)["id"];
  const json st = json::parse(http_raw(port, "GET", "/api/sessions/" + id).body);
  const double ring_bytes = st["layout"]["telemetry_capacity"].get<double>() * st["layout"]["columns"].size() * 8;
  EXPECT_LE(ring_bytes, kMaxRingBytes);
  std::this_thread::sleep_for(std::chrono::seconds(3));  // the ring fills
  const RawReply t = http_raw(port, "GET", "/api/sessions/" + id + "/telemetry");
  ASSERT_EQ(t.status, 200);
  std::printf("telemetry at Ts = %g s: ring %.1f MB, JSON export %.1f MB, server RSS %ld MB\n", kMinLiveTs,
              ring_bytes / 1e6, t.body.size() / 1e6, srv.rss_kb() / 1024);
  EXPECT_LT(t.body.size(), 3 * kMaxRingBytes);
  EXPECT_LT(srv.rss_kb(), 400 * 1024);
}

}  // namespace test_budgets
