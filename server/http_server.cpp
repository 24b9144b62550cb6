#include "server/http_server.h"

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/version.hpp>
#include <iostream>
#include <stdexcept>
#include <thread>
#include <vector>

#include "server/rest_api.h"
#include "server/run_store.h"
#include "server/static_files.h"

namespace flexlab {

namespace beast = boost::beast;
namespace http = beast::http;
namespace net = boost::asio;
using tcp = net::ip::tcp;

namespace {

// The answer to one request: /api/ → REST, otherwise a static file (GET/HEAD).
HttpReply route(const http::request<http::string_body>& req, const ServerOptions& o, RunStore* runs) {
  const std::string target(req.target());
  const std::string method(req.method_string());
  try {
    if (target.rfind("/api/", 0) == 0 || target == "/api") {
      return handle_api(method, target, req.body(), ApiContext{o.config_dir, runs});
    }
    if (req.method() != http::verb::get && req.method() != http::verb::head) {
      return error_reply(405, "method not allowed", "method", method + ": files are read with GET");
    }
    return serve_static(o.web_root, target.substr(0, target.find('?')));
  } catch (const std::exception& e) {
    return error_reply(500, "internal error", "", e.what());
  }
}

http::response<http::string_body> to_response(const HttpReply& r, unsigned version, bool keep_alive,
                                              bool head) {
  http::response<http::string_body> res{static_cast<http::status>(r.status), version};
  res.set(http::field::server, std::string("flexlab/") + kFlexlabVersion);
  res.set(http::field::content_type, r.content_type);
  for (const auto& [k, v] : r.headers) res.set(k, v);
  res.keep_alive(keep_alive);
  if (head) {
    res.content_length(r.body.size());
  } else {
    res.body() = r.body;
    res.prepare_payload();
  }
  return res;
}

// One connection: read → answer → write, until the client closes or idles out.
class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket&& socket, const ServerOptions& o, RunStore* runs)
      : stream_(std::move(socket)), o_(o), runs_(runs) {}

  void start() {
    net::dispatch(stream_.get_executor(), beast::bind_front_handler(&HttpSession::read, shared_from_this()));
  }

 private:
  void read() {
    parser_.emplace();
    parser_->body_limit(o_.body_limit);
    parser_->header_limit(16 * 1024);
    stream_.expires_after(o_.idle_timeout);
    http::async_read(stream_, buffer_, *parser_, beast::bind_front_handler(&HttpSession::on_read, shared_from_this()));
  }

  void on_read(beast::error_code ec, std::size_t) {
    if (ec == http::error::end_of_stream || ec == beast::error::timeout || ec == net::error::operation_aborted) {
      return close();
    }
    if (ec == http::error::body_limit) {
      return write(to_response(error_reply(413, "payload too large", "body",
                                           "at most " + std::to_string(o_.body_limit) + " bytes"),
                               11, false, false));
    }
    if (ec) {
      return write(to_response(error_reply(400, "bad request", "", ec.message()), 11, false, false));
    }
    const auto& req = parser_->get();
    write(to_response(route(req, o_, runs_), req.version(), req.keep_alive(), req.method() == http::verb::head));
  }

  void write(http::response<http::string_body>&& res) {
    auto sp = std::make_shared<http::response<http::string_body>>(std::move(res));
    http::async_write(stream_, *sp, [self = shared_from_this(), sp](beast::error_code ec, std::size_t) {
      if (ec || !sp->keep_alive()) return self->close();
      self->read();
    });
  }

  void close() {
    beast::error_code ec;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
  }

  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  const ServerOptions& o_;
  RunStore* runs_;
};

}  // namespace

struct HttpServer::Impl {
  ServerOptions o;
  std::unique_ptr<RunStore> runs;  // outlives the io_context's handlers (declared before it)
  net::io_context ioc;
  tcp::acceptor acceptor{net::make_strand(ioc)};
  std::vector<std::thread> threads;
  bool running = false;

  void accept() {
    acceptor.async_accept(net::make_strand(ioc), [this](beast::error_code ec, tcp::socket socket) {
      if (ec) {
        if (ec == net::error::operation_aborted) return;
      } else {
        std::make_shared<HttpSession>(std::move(socket), o, runs.get())->start();
      }
      if (acceptor.is_open()) accept();
    });
  }
};

HttpServer::HttpServer(ServerOptions options) : impl_(std::make_unique<Impl>()) {
  if (options.threads < 1 || options.threads > 64) throw std::invalid_argument("server.threads: expected 1 … 64");
  if (options.body_limit < 1024) throw std::invalid_argument("server.body_limit: at least 1024 bytes");
  beast::error_code ec;
  const auto addr = net::ip::make_address(options.host, ec);
  if (ec) throw std::invalid_argument("--host: not an IP address: " + options.host);
  if (!addr.is_loopback()) {
    throw std::invalid_argument("--host: " + options.host +
                                " is not a loopback address; serving off this machine needs the access "
                                "token, which this build does not have yet");
  }
  impl_->o = std::move(options);
  if (!impl_->o.results_dir.empty()) {
    impl_->runs = std::make_unique<RunStore>(
        RunStoreOptions{impl_->o.results_dir, impl_->o.config_dir, impl_->o.run_workers, 16, 2e7});
  }
}

HttpServer::~HttpServer() { stop(); }

unsigned short HttpServer::start() {
  Impl& s = *impl_;
  const tcp::endpoint ep{net::ip::make_address(s.o.host), s.o.port};
  beast::error_code ec;
  s.acceptor.open(ep.protocol(), ec);
  if (!ec) s.acceptor.set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) s.acceptor.bind(ep, ec);
  if (!ec) s.acceptor.listen(net::socket_base::max_listen_connections, ec);
  if (ec) throw std::runtime_error("cannot listen on " + s.o.host + ":" + std::to_string(s.o.port) + ": " + ec.message());
  s.accept();
  s.running = true;
  for (int i = 0; i < s.o.threads; ++i) s.threads.emplace_back([&s] { s.ioc.run(); });
  return s.acceptor.local_endpoint().port();
}

void HttpServer::stop() {
  Impl& s = *impl_;
  if (!s.running) return;
  s.running = false;
  net::post(s.acceptor.get_executor(), [&s] {
    beast::error_code ec;
    s.acceptor.close(ec);
  });
  s.ioc.stop();
  for (auto& t : s.threads) t.join();
  s.threads.clear();
}

void HttpServer::run_until_signal() {
  net::io_context sig_ioc;
  net::signal_set signals(sig_ioc, SIGINT, SIGTERM);
  signals.async_wait([](beast::error_code, int) {});
  sig_ioc.run();
  stop();
}

}  // namespace flexlab
