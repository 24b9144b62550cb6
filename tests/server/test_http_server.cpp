// The HTTP server over loopback with a Boost.Beast client: REST round trips equal the
// handlers' answers, the dashboard's files are served, a request beyond the body
// limit gets 413 and the server keeps serving, off-loopback binding is refused.
#include <gtest/gtest.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include "server/http_server.h"
#include "server/rest_api.h"
#include "test_client.h"

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

using namespace flexlab;
namespace beast = boost::beast;
namespace http = beast::http;
using tcp = boost::asio::ip::tcp;

using flexlab::test::Reply;
using flexlab::test::request;

namespace test_http_server {

struct Server {
  HttpServer server;
  unsigned short port;
  explicit Server(std::size_t body_limit = 1 << 20, std::string results_dir = "", int threads = 2)
      : server([&] {
          ServerOptions o;
          o.port = 0;
          o.threads = threads;
          o.web_root = FLEXLAB_WEB_DIR;
          o.config_dir = FLEXLAB_CONFIG_DIR;
          o.body_limit = body_limit;
          o.results_dir = results_dir;
          return o;
        }()),
        port(server.start()) {}
};

TEST(HttpServer, RestRoundTripsEqualTheHandlers) {
  Server s;
  const Reply r = request(s.port, http::verb::get, "/api/linearize?mechanism=lshape&q=90&outputs=q");
  EXPECT_EQ(r.status, 200u);
  EXPECT_EQ(r.body, handle_api("GET", "/api/linearize?mechanism=lshape&q=90&outputs=q", "",
                               ApiContext{FLEXLAB_CONFIG_DIR}).body);
  const Reply bad = request(s.port, http::verb::get, "/api/modes?mechanism=lshape&q=x");
  EXPECT_EQ(bad.status, 400u);
  EXPECT_EQ(nlohmann::json::parse(bad.body)["field"], "q");
  EXPECT_EQ(request(s.port, http::verb::get, "/api/health").status, 200u);  // still up
}

TEST(HttpServer, ARobustDesignRunsBesideTheOtherRequests) {
  // /api/robust of the μ experiment designs for seconds on the command pool; with ONE
  // server thread, a health check on another connection meanwhile is still answered at
  // once.
  Server s(1 << 20, "", 1);
  Reply mu;
  std::thread slow([&] { mu = request(s.port, http::verb::get, "/api/robust?experiment=fig5_19_mu_step&points=10"); });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(request(s.port, http::verb::get, "/api/health").status, 200u);
  const double answered = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  slow.join();
  EXPECT_LT(answered, 0.5);
  ASSERT_EQ(mu.status, 200u) << mu.body;
  EXPECT_EQ(nlohmann::json::parse(mu.body)["type"], "mu_synthesis");
}

TEST(HttpServer, ServesTheDashboardFilesAndRefusesTraversal) {
  Server s;
  const Reply index = request(s.port, http::verb::get, "/");
  EXPECT_EQ(index.status, 200u);
  EXPECT_EQ(index.content_type, "text/html; charset=utf-8");
  EXPECT_NE(index.body.find("FlexLab"), std::string::npos);
  EXPECT_EQ(request(s.port, http::verb::get, "/../CMakeLists.txt").status, 400u);
  EXPECT_EQ(request(s.port, http::verb::get, "/%2e%2e/CMakeLists.txt").status, 400u);
  EXPECT_EQ(request(s.port, http::verb::post, "/index.html", "x").status, 405u);
}

TEST(HttpServer, OversizeBodyGets413AndTheServerGoesOn) {
  Server s(4096);
  const Reply r = request(s.port, http::verb::post, "/api/health", std::string(100000, 'x'));
  EXPECT_EQ(r.status, 413u);
  EXPECT_EQ(nlohmann::json::parse(r.body)["field"], "body");
  EXPECT_EQ(request(s.port, http::verb::get, "/api/health").status, 200u);
}

TEST(HttpServer, RefusesAHostThatIsNotAnAddress) {
  ServerOptions o;
  o.host = "not-an-ip";
  EXPECT_THROW(HttpServer{o}, std::invalid_argument);
  o.host = "127.0.0.1";
  o.token = "short";
  EXPECT_THROW(HttpServer{o}, std::invalid_argument);  // a token must be at least 16 characters
}

TEST(HttpServer, ScriptedRunOverTheWire) {
  const std::string dir = testing::TempDir() + "/flexlab_http_runs";
  std::filesystem::remove_all(dir);
  Server s(1 << 20, dir);
  nlohmann::json exp = nlohmann::json::parse(std::ifstream(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/fig2_4_impulse.json"));
  exp["scenario"]["duration"] = 0.1;
  const Reply posted = request(s.port, http::verb::post, "/api/runs", exp.dump());
  ASSERT_EQ(posted.status, 202u) << posted.body;
  const std::string id = nlohmann::json::parse(posted.body)["id"];
  nlohmann::json st = nlohmann::json::object();
  for (int i = 0; i < 400 && st.value("state", "") != "done"; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    st = nlohmann::json::parse(request(s.port, http::verb::get, "/api/runs/" + id).body);
  }
  EXPECT_EQ(st["state"], "done") << st.dump();
  EXPECT_EQ(st["summary"]["runs"].size(), 2u);
}

}  // namespace test_http_server
