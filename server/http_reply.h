// HttpReply: what a handler answers, as plain data (status, content type, body,
// extra headers), independent of the network layer so handlers are testable alone.
// Errors are JSON {"error", "field", "detail"}: what went wrong, the request field
// it concerns ("" if none), and a human explanation.
//
// Client text (paths, headers, names) may hold any bytes: every JSON text the
// server writes goes through json_text(), which replaces invalid UTF-8 by U+FFFD
// instead of throwing (nlohmann's strict writer throws type_error.316).
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace flexlab {

struct HttpReply {
  unsigned status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;
  /// Non-empty: the body is this file, streamed from disk (body is then unused).
  std::string file;
  /// Held until the reply is written (a budget slot of a large reply).
  std::shared_ptr<void> hold;
};

/// The JSON text of j (indent < 0: compact); invalid UTF-8 in any string becomes U+FFFD.
std::string json_text(const nlohmann::json& j, int indent = -1);
/// s is valid UTF-8 (nlohmann's decoder: no overlong forms, no surrogates).
bool valid_utf8(std::string_view s);

HttpReply json_reply(unsigned status, const nlohmann::json& j);
HttpReply error_reply(unsigned status, const std::string& error, const std::string& field,
                      const std::string& detail);

}  // namespace flexlab
