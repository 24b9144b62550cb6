// The instructor view (server/class_report.h): GET /api/class and /api/class.csv need the
// instructor token (a file of mode 0600, flexlab serve --instructor-token-file) as a
// Bearer header — not the access token, not in the URL; a server without one has no such
// view (403); the overview and the CSV say what the sessions' status messages say; a
// token file others may read, or a short one, is refused at start.
// --token-file, the access token from a file, is checked the same way.
#include <gtest/gtest.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <string>
#include <thread>

#include "../server/test_client.h"
#include "server_process.h"
#include "server/class_report.h"

using namespace flexlab;
using namespace flexlab::test;
using nlohmann::json;

namespace test_instructor {

std::string bearer(const std::string& t) { return "Authorization: Bearer " + t + "\r\n"; }

TEST(SecurityInstructor, TheClassViewNeedsTheInstructorTokenAndSaysWhatTheSessionsSay) {
  const std::string teacher = "instructor-0123456789abcdef";
  const std::string access = "0123456789abcdef0123456789abcdef";
  ServerProcess srv({"--instructor-token-file", token_file("flexlab-instructor.token", teacher + "\n", 0600),
                     "--token", access});
  const unsigned short port = srv.port();
  EXPECT_EQ(http_raw(port, "GET", "/api/class").status, 401);
  EXPECT_EQ(http_raw(port, "GET", "/api/class", "", bearer(access)).status, 401);  // the access token is not it
  EXPECT_EQ(http_raw(port, "GET", "/api/class", "", bearer(teacher + "x")).status, 401);
  EXPECT_EQ(http_raw(port, "GET", "/api/class?token=" + teacher).status, 400);      // never in a URL
  EXPECT_EQ(http_raw(port, "POST", "/api/class", "{}", bearer(access)).status, 405);                    // read only
  const RawReply empty = http_raw(port, "GET", "/api/class", "", bearer(teacher));
  ASSERT_EQ(empty.status, 200) << empty.body;
  EXPECT_EQ(json::parse(empty.body), json::array());
  // A session with a lab and a step: the overview and the CSV carry them.
  const RawReply made = http_raw(port, "POST", "/api/sessions", R"({"speed": 10})", bearer(access));
  ASSERT_EQ(made.status, 201) << made.body;
  const json s = json::parse(made.body);
  const std::string id = s["id"], key = s["control_key"];
  const auto command = [&](const json& c) {
    const RawReply r = http_raw(port, "POST", "/api/sessions/" + id + "/commands", c.dump(),
                                bearer(access) + "X-Control-Key: " + key + "\r\n");
    ASSERT_EQ(r.status, 200) << r.body;
  };
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  command({{"cmd", "lab"}, {"name", "lqr_weights"}});
  command({{"cmd", "set_reference"}, {"value", {95 * std::numbers::pi / 180}}});
  json status;
  for (int i = 0; i < 200; ++i) {  // the step completes 5 s (0.5 s at 10x) after it began
    status = json::parse(http_raw(port, "GET", "/api/sessions/" + id).body);
    if (!status["steps"].empty()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_EQ(status["steps"].size(), 1u);
  const json cls = json::parse(http_raw(port, "GET", "/api/class", "", bearer(teacher)).body);
  ASSERT_EQ(cls.size(), 1u);
  EXPECT_EQ(cls[0]["id"], id);
  EXPECT_EQ(cls[0]["preset"], "live_lshape");
  EXPECT_EQ(cls[0]["controller"]["type"], "lqr");
  EXPECT_EQ(cls[0]["last_step"]["rise_time_s"], status["steps"][0]["rise_time_s"]);
  EXPECT_EQ(cls[0]["lab"]["name"], "lqr_weights");
  EXPECT_EQ(cls[0]["lab"]["of"], 3);
  EXPECT_EQ(cls[0]["lab"]["met"], 1);  // the preset's stiff LQR is the "fast" design
  EXPECT_EQ(cls[0]["watch"], "/?watch=" + id);
  const RawReply csv = http_raw(port, "GET", "/api/class.csv", "", bearer(teacher));
  ASSERT_EQ(csv.status, 200);
  std::istringstream lines(csv.body);
  std::string header, row, extra;
  std::getline(lines, header);
  std::getline(lines, row);
  EXPECT_FALSE(std::getline(lines, extra) && !extra.empty()) << "one step, one row: " << csv.body;
  std::string want;
  for (std::size_t i = 0; i < kClassCsvColumns.size(); ++i) want += (i ? "," : "") + kClassCsvColumns[i];
  EXPECT_EQ(header, want);
  EXPECT_EQ(row.rfind(id + ",live_lshape,step,1,", 0), 0u) << row;
  EXPECT_NE(row.find(",lqr,\"{\"\"R\"\":"), std::string::npos) << "the spec quoted as a CSV field: " << row;
  EXPECT_NE(row.find(",lqr_weights,fast"), std::string::npos) << row;
}

TEST(SecurityAccessToken, FromATokenFileItIsRequiredAndNeverPrinted) {
  // --token-file (deploy/flexlab.service): the token from a file only its owner reads, the
  // same checks as the instructor's, and not on the command line or in the start line.
  const std::string access = "access-0123456789abcdef-from-a-file";
  ServerProcess srv({"--token-file", token_file("flexlab-access.token", access + "\n", 0600)});
  const unsigned short port = srv.port();
  EXPECT_EQ(srv.log().find(access), std::string::npos) << "the token is printed: " << srv.log();
  EXPECT_EQ(http_raw(port, "POST", "/api/sessions", R"({"speed": 1})").status, 401);
  EXPECT_EQ(http_raw(port, "POST", "/api/sessions", R"({"speed": 1})", bearer(access + "x")).status, 401);
  const RawReply made = http_raw(port, "POST", "/api/sessions", R"({"speed": 1})", bearer(access));
  EXPECT_EQ(made.status, 201) << made.body;
  EXPECT_EQ(http_raw(port, "GET", "/api/health").status, 200);  // reading needs no token
  EXPECT_THROW(ServerProcess({"--token-file", token_file("flexlab-open-access.token", access, 0644)}), std::runtime_error);
  EXPECT_THROW(ServerProcess({"--token-file", token_file("flexlab-short-access.token", "short", 0600)}),
               std::runtime_error);
  EXPECT_THROW(ServerProcess({"--token-file", token_file("flexlab-spaced-access.token", "has a space in it 0123", 0600)}),
               std::runtime_error);
  EXPECT_THROW(ServerProcess({"--token-file", "/nonexistent/flexlab.token"}), std::runtime_error);
  EXPECT_THROW(ServerProcess({"--token-file", token_file("flexlab-both.token", access, 0600), "--token", access}),
               std::runtime_error);
}

TEST(SecurityInstructor, WithoutATokenThereIsNoViewAndABadTokenFileIsRefused) {
  {
    ServerProcess srv({});
    const RawReply r = http_raw(srv.port(), "GET", "/api/class", "", bearer("anything-at-all-here"));
    EXPECT_EQ(r.status, 403);
    EXPECT_EQ(json::parse(r.body)["field"], "authorization");
  }
  EXPECT_THROW(ServerProcess({"--instructor-token-file", token_file("flexlab-open.token", "instructor-0123456789", 0644)}),
               std::runtime_error);
  EXPECT_THROW(ServerProcess({"--instructor-token-file", token_file("flexlab-short.token", "short", 0600)}),
               std::runtime_error);
  EXPECT_THROW(ServerProcess({"--instructor-token-file", "/nonexistent/flexlab.token"}), std::runtime_error);
}

}  // namespace test_instructor
