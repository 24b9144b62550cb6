// A real client for the server tests, over loopback with Boost.Beast: HTTP
// requests with chosen headers, and a WebSocket client that reads the protocol's
// text and binary messages (docs/protocol.md).
#pragma once

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <map>
#include <optional>
#include <nlohmann/json.hpp>
#include <string>

#include "server/http_server.h"

namespace flexlab::test {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = boost::asio::ip::tcp;

struct Reply {
  unsigned status = 0;
  std::string content_type, body;
  nlohmann::json json() const { return nlohmann::json::parse(body); }
};

using Headers = std::map<std::string, std::string>;

inline Reply request(unsigned short port, http::verb verb, const std::string& target, const std::string& body = "",
                     const Headers& headers = {}) {
  boost::asio::io_context ioc;
  tcp::resolver resolver(ioc);
  beast::tcp_stream stream(ioc);
  stream.connect(resolver.resolve("127.0.0.1", std::to_string(port)));
  http::request<http::string_body> req{verb, target, 11};
  req.set(http::field::host, "127.0.0.1");
  for (const auto& [k, v] : headers) req.set(k, v);
  req.body() = body;
  req.prepare_payload();
  http::write(stream, req);
  beast::flat_buffer buffer;
  http::response<http::string_body> res;
  http::read(stream, buffer, res);
  beast::error_code ec;
  stream.socket().shutdown(tcp::socket::shutdown_both, ec);
  return {res.result_int(), std::string(res[http::field::content_type]), res.body()};
}

/// A server on an ephemeral loopback port with the source tree's config and web files.
struct TestServer {
  HttpServer server;
  unsigned short port;
  explicit TestServer(ServerOptions o = {}) : server(defaults(std::move(o))), port(server.start()) {}
  static ServerOptions defaults(ServerOptions o) {
    o.port = 0;
    if (o.web_root.empty()) o.web_root = FLEXLAB_WEB_DIR;
    if (o.config_dir.empty()) o.config_dir = FLEXLAB_CONFIG_DIR;
    return o;
  }
};

/// A WebSocket client of one live session.
class WsClient {
 public:
  /// Connects and upgrades; throws beast::system_error when refused (the HTTP
  /// status is then in refused_status()).
  /// deflate: offer permessage-deflate, as browsers do.
  WsClient(unsigned short port, const std::string& target, const Headers& headers = {}, bool deflate = false)
      : ws_(ioc_) {
    tcp::resolver resolver(ioc_);
    beast::get_lowest_layer(ws_).connect(resolver.resolve("127.0.0.1", std::to_string(port)));
    ws_.set_option(websocket::stream_base::decorator([headers](websocket::request_type& req) {
      for (const auto& [k, v] : headers) req.set(k, v);
    }));
    if (deflate) {
      websocket::permessage_deflate pmd;
      pmd.client_enable = true;
      ws_.set_option(pmd);
    }
    ws_.read_message_max(64 << 20);
    ws_.handshake(res_, "127.0.0.1:" + std::to_string(port), target);
  }
  /// The next message; text() says which kind it was.
  std::string read() {
    beast::flat_buffer b;
    ws_.read(b);
    return beast::buffers_to_string(b.data());
  }
  bool text() const { return ws_.got_text(); }
  /// The next message if one comes within `wait`; nothing otherwise (the stream
  /// is then unusable: for a last look at a connection).
  std::optional<std::string> read_for(std::chrono::milliseconds wait) {
    beast::flat_buffer b;
    bool done = false;
    beast::error_code ec;
    ws_.async_read(b, [&](beast::error_code e, std::size_t) {
      ec = e;
      done = true;
    });
    ioc_.restart();
    ioc_.run_for(wait);
    if (!done) {
      beast::get_lowest_layer(ws_).socket().cancel();
      ioc_.restart();
      ioc_.run();
      return std::nullopt;
    }
    if (ec) throw beast::system_error(ec);
    return beast::buffers_to_string(b.data());
  }
  /// Reads until a text message of this "type" arrives (frames and others are skipped).
  nlohmann::json read_json(const std::string& type, int max_messages = 100000) {
    for (int i = 0; i < max_messages; ++i) {
      const std::string m = read();
      if (!text()) continue;
      nlohmann::json j = nlohmann::json::parse(m);
      if (j["type"] == type) return j;
    }
    throw std::runtime_error("no " + type + " message");
  }
  void send(const std::string& text) {
    ws_.text(true);
    ws_.write(boost::asio::buffer(text));
  }
  void close() {
    beast::error_code ec;
    ws_.close(websocket::close_code::normal, ec);
  }
  tcp::socket& socket() { return beast::get_lowest_layer(ws_).socket(); }
  /// The upgrade's answer (its Sec-WebSocket-Extensions says whether deflate was agreed).
  const websocket::response_type& response() const { return res_; }

 private:
  boost::asio::io_context ioc_;
  websocket::stream<beast::tcp_stream> ws_;
  websocket::response_type res_;
};

/// The HTTP status an upgrade was refused with (0 if it was accepted: 101).
/// A plain HTTP exchange, so the refusal's status is visible.
inline unsigned upgrade_status(unsigned short port, const std::string& target, const Headers& headers = {}) {
  Headers h = headers;
  h.emplace("Connection", "Upgrade");
  h.emplace("Upgrade", "websocket");
  h.emplace("Sec-WebSocket-Version", "13");
  h.emplace("Sec-WebSocket-Key", "dGhlIHNhbXBsZSBub25jZQ==");
  boost::asio::io_context ioc;
  tcp::resolver resolver(ioc);
  beast::tcp_stream stream(ioc);
  stream.connect(resolver.resolve("127.0.0.1", std::to_string(port)));
  http::request<http::empty_body> req{http::verb::get, target, 11};
  req.set(http::field::host, "127.0.0.1:" + std::to_string(port));
  for (const auto& [k, v] : h) req.set(k, v);
  http::write(stream, req);
  beast::flat_buffer buffer;
  http::response_parser<http::empty_body> res;
  res.skip(true);  // headers only: a 101 has no body, a refusal's body is not needed
  http::read_header(stream, buffer, res);
  const unsigned status = res.get().result_int();
  beast::error_code ec;
  stream.socket().shutdown(tcp::socket::shutdown_both, ec);
  return status == 101 ? 0 : status;
}

}  // namespace flexlab::test
