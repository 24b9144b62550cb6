// HttpReply: what a handler answers, as plain data (status, content type, body,
// extra headers), independent of the network layer so handlers are testable alone.
// Errors are JSON {"error", "field", "detail"}: what went wrong, the request field
// it concerns ("" if none), and a human explanation.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

namespace flexlab {

struct HttpReply {
  unsigned status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;
};

HttpReply json_reply(unsigned status, const nlohmann::json& j);
HttpReply error_reply(unsigned status, const std::string& error, const std::string& field,
                      const std::string& detail);

}  // namespace flexlab
