#include "server/http_reply.h"

namespace flexlab {

std::string json_text(const nlohmann::json& j, int indent) {
  return j.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

bool valid_utf8(std::string_view s) {
  try {
    (void)nlohmann::json(std::string(s)).dump();  // the strict writer throws type_error.316
    return true;
  } catch (const nlohmann::json::type_error&) {
    return false;
  }
}

HttpReply json_reply(unsigned status, const nlohmann::json& j) {
  HttpReply r;
  r.status = status;
  r.body = json_text(j) + "\n";
  return r;
}

HttpReply error_reply(unsigned status, const std::string& error, const std::string& field,
                      const std::string& detail) {
  return json_reply(status, {{"error", error}, {"field", field}, {"detail", detail}});
}

}  // namespace flexlab
