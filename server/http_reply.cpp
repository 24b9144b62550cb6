#include "server/http_reply.h"

namespace flexlab {

HttpReply json_reply(unsigned status, const nlohmann::json& j) {
  HttpReply r;
  r.status = status;
  r.body = j.dump() + "\n";
  return r;
}

HttpReply error_reply(unsigned status, const std::string& error, const std::string& field,
                      const std::string& detail) {
  return json_reply(status, {{"error", error}, {"field", field}, {"detail", detail}});
}

}  // namespace flexlab
