#include "server/http_server.h"

#include <fcntl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/version.hpp>
#include <boost/beast/websocket.hpp>
#include <cstdlib>
#include <iostream>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include "hardware/rig_protocol.h"
#include "server/access.h"
#include "server/compute_pool.h"
#include "server/http_route.h"
#include "server/rest_api.h"
#include "server/run_store.h"
#include "server/sweep_store.h"
#include "server/session_manager.h"
#include "server/ws_session.h"

namespace flexlab {

namespace beast = boost::beast;
namespace http = beast::http;
namespace net = boost::asio;
using tcp = net::ip::tcp;

namespace {

// Connections per client address. acquire() hands out a slot that gives the count
// back when the last holder (the HttpSession, then its WsSession) lets it go.
class ConnectionCounter {
 public:
  explicit ConnectionCounter(int per_client) : cap_(per_client) {}
  std::shared_ptr<void> acquire(const std::string& client) {
    std::lock_guard<std::mutex> lock(mu_);
    int& n = count_[client];
    if (n >= cap_) {
      if (n == 0) count_.erase(client);
      return nullptr;
    }
    ++n;
    struct Slot {
      Slot(ConnectionCounter* c, std::string name) : counter(c), client(std::move(name)) {}
      Slot(const Slot&) = delete;
      Slot& operator=(const Slot&) = delete;
      ~Slot() { counter->release(client); }
      ConnectionCounter* counter;
      std::string client;
    };
    return std::make_shared<Slot>(this, client);
  }

 private:
  void release(const std::string& client) {
    std::lock_guard<std::mutex> lock(mu_);
    const auto it = count_.find(client);
    if (it != count_.end() && --it->second <= 0) count_.erase(it);
  }
  const int cap_;
  std::mutex mu_;
  std::map<std::string, int> count_;
};

// What every connection shares.
struct Shared {
  ServerOptions o;
  AccessPolicy policy;
  RunStore* runs = nullptr;
  SweepStore* sweeps = nullptr;
  SessionManager* sessions = nullptr;
  ComputePool* compute = nullptr;
  ConnectionCounter* connections = nullptr;

  RouteContext route(const CancelToken* cancel, const std::string& client) const {
    RouteContext r{&policy, o.config_dir, o.web_root, runs, sessions, cancel, client};
    r.sweeps = sweeps;
    return r;
  }
};

// HttpReply → a Beast response (string body; a file body is written by write_file).
http::response<http::string_body> to_response(const HttpReply& r, unsigned version, bool keep_alive, bool head) {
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

std::string compute_refusal(ComputePool::Admit a) {
  switch (a) {
    case ComputePool::Admit::client_busy: return "too many requests from this address are waiting or running";
    case ComputePool::Admit::full: return "the server's compute queue is full";
    case ComputePool::Admit::stopping: return "the server is stopping";
    case ComputePool::Admit::ok: break;
  }
  return "";
}

// One connection: read → answer → write, until the client closes or idles out.
class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket&& socket, const Shared& sh, std::string peer, std::string client, std::shared_ptr<void> slot)
      : stream_(std::move(socket)), deadline_(stream_.get_executor()), sh_(sh), peer_(std::move(peer)),
        client_(std::move(client)), slot_(std::move(slot)) {}

  void start() {
    net::dispatch(stream_.get_executor(), beast::bind_front_handler(&HttpSession::begin, shared_from_this()));
  }

 private:
  void begin() {
    if (!slot_) {
      // Over this address's connection cap: one 503, then close.
      HttpReply r = error_reply(503, "too many connections", "",
                                "at most " + std::to_string(sh_.o.max_connections_per_client) +
                                    " connections from one address");
      r.headers.push_back({"Retry-After", "1"});
      drain_seconds_ = 1;  // the refusal is read, briefly: a refused connection must not linger
      return write(to_response(r, 11, false, false));
    }
    read();
  }

  void read() {
    parser_.emplace();
    parser_->body_limit(sh_.o.body_limit);
    parser_->header_limit(16 * 1024);
    stream_.expires_after(sh_.o.idle_timeout);
    http::async_read(stream_, buffer_, *parser_, beast::bind_front_handler(&HttpSession::on_read, shared_from_this()));
  }

  void on_read(beast::error_code ec, std::size_t) {
    try {
      if (ec == http::error::end_of_stream || ec == beast::error::timeout || ec == net::error::operation_aborted) {
        return close();
      }
      if (ec == http::error::body_limit) {
        return write(to_response(error_reply(413, "payload too large", "body",
                                             "at most " + std::to_string(sh_.o.body_limit) + " bytes"),
                                 11, false, false));
      }
      if (ec == http::error::header_limit) {
        return write(to_response(error_reply(431, "request header fields too large", "", "at most 16384 bytes"), 11,
                                 false, false));
      }
      if (ec) return write(to_response(error_reply(400, "bad request", "", ec.message()), 11, false, false));
      if (beast::websocket::is_upgrade(parser_->get())) return upgrade(parser_->release());
      auto req = std::make_shared<HttpRequest>(parser_->release());
      if (request_lane(*req) == Lane::compute) return compute(std::move(req));
      answer(*req, route_request(*req, sh_.route(nullptr, client_of(*req))));
    } catch (const std::exception& e) {
      write(to_response(error_reply(500, "internal error", "", e.what()), 11, false, false));
    } catch (...) {
      close();
    }
  }

  // On the compute pool, fairly shared per client address; the client is answered
  // by the deadline whatever the job does (its late result is dropped).
  void compute(std::shared_ptr<HttpRequest> req) {
    stream_.expires_never();
    std::shared_ptr<CancelToken> token;
    const auto self = shared_from_this();
    // Each job and its deadline timer answer only the request they were made for: a job
    // past its deadline (already answered 504) may finish while the next request waits.
    const std::uint64_t job = ++job_seq_;
    const std::string client = client_of(*req);
    const ComputePool::Admit a = sh_.compute->submit(
        client,
        [self, req, job, client](const CancelToken& t) {
          HttpReply r = route_request(*req, self->sh_.route(&t, client));
          net::post(self->stream_.get_executor(), [self, req, job, r = std::move(r)] { self->finish(job, *req, r); });
        },
        &token);
    if (a != ComputePool::Admit::ok) {
      HttpReply r = error_reply(a == ComputePool::Admit::client_busy ? 429 : 503,
                                a == ComputePool::Admit::client_busy ? "too many requests" : "unavailable", "",
                                compute_refusal(a));
      r.headers.push_back({"Retry-After", "1"});
      return answer(*req, r);
    }
    waiting_ = true;
    deadline_.expires_at(token->deadline());
    deadline_.async_wait([self, req, job](beast::error_code ec) {
      if (ec) return;
      self->finish(job, *req, error_reply(504, "deadline exceeded", "",
                                          "the request took longer than its deadline of " +
                                              std::to_string(self->sh_.o.compute_deadline.count()) +
                                              " ms; it was cancelled"));
    });
  }

  // The answer to compute job `job`, unless that request is answered already (its
  // deadline passed, or this is a late job's result and another request waits now).
  void finish(std::uint64_t job, const HttpRequest& req, const HttpReply& r) {
    if (!waiting_ || job != job_seq_) return;
    waiting_ = false;
    deadline_.cancel();
    answer(req, r);
  }

  void answer(const HttpRequest& req, const HttpReply& r) {
    const bool head = req.method() == http::verb::head;
    if (!r.file.empty()) return write_file(r, req.version(), req.keep_alive(), head);
    write(to_response(r, req.version(), req.keep_alive(), head), r.hold);
  }

  // GET /ws/sessions/{id}[?control=<key>][&token=<token>][&protocol=3] → a WsSession, or an HTTP error.
  void upgrade(HttpRequest req) {
    const std::string client = client_of(req);
    UpgradeCheck c = check_upgrade(req, sh_.route(nullptr, client));
    if (!c.grant) return write(to_response(c.refusal, req.version(), false, false));
    WsOptions wo;
    wo.control = c.grant->control;
    wo.protocol = c.grant->protocol;
    wo.deflate = sh_.o.ws_deflate;
    stream_.expires_never();
    start_ws_session(stream_.release_socket(), std::move(req), c.grant->session, wo, *sh_.compute, client,
                     std::move(slot_));
  }

  // Whom this request counts against: the peer, or behind a trusted proxy the client it names.
  std::string client_of(const HttpRequest& req) const {
    const auto xff = req.find("X-Forwarded-For");
    return xff == req.end() ? client_
                            : client_key(peer_, std::string_view(xff->value().data(), xff->value().size()),
                                         sh_.policy.trusted_proxies);
  }

  void write(http::response<http::string_body>&& res, std::shared_ptr<void> hold = {}) {
    auto sp = std::make_shared<http::response<http::string_body>>(std::move(res));
    stream_.expires_after(sh_.o.idle_timeout);
    http::async_write(stream_, *sp, [self = shared_from_this(), sp, hold](beast::error_code ec, std::size_t) {
      if (ec || !sp->keep_alive()) return self->close();
      self->read();
    });
  }

  // A file streamed from disk in the body's own chunks: constant memory whatever its size.
  void write_file(const HttpReply& r, unsigned version, bool keep_alive, bool head) {
    http::file_body::value_type body;
    beast::error_code ec;
    body.open(r.file.c_str(), beast::file_mode::scan, ec);
    if (ec) return write(to_response(error_reply(404, "not found", "", "the file is gone"), version, keep_alive, head));
    if (head) {
      HttpReply h = r;
      h.file.clear();
      auto res = to_response(h, version, keep_alive, true);
      res.content_length(body.size());
      return write(std::move(res));
    }
    auto sp = std::make_shared<http::response<http::file_body>>(std::piecewise_construct, std::make_tuple(std::move(body)),
                                                                std::make_tuple(http::status::ok, version));
    sp->set(http::field::server, std::string("flexlab/") + kFlexlabVersion);
    sp->set(http::field::content_type, r.content_type);
    for (const auto& [k, v] : r.headers) sp->set(k, v);
    sp->keep_alive(keep_alive);
    sp->prepare_payload();
    write_some(sp, std::make_shared<http::response_serializer<http::file_body>>(*sp));
  }

  // One chunk at a time, each with the idle timeout: a long download is fine, a
  // stalled reader is dropped.
  void write_some(std::shared_ptr<http::response<http::file_body>> res,
                  std::shared_ptr<http::response_serializer<http::file_body>> sr) {
    stream_.expires_after(sh_.o.idle_timeout);
    http::async_write_some(stream_, *sr, [self = shared_from_this(), res, sr](beast::error_code e, std::size_t) {
      if (e) return self->close();
      if (!sr->is_done()) return self->write_some(res, sr);
      if (!res->keep_alive()) return self->close();
      self->read();
    });
  }

  // Half-closes, then reads and discards what the client is still sending (at most
  // kDrainBytes, for at most drain_seconds_) before the socket closes: a client still
  // writing an oversize body then reads our 413 instead of a connection reset.
  void close() {
    beast::error_code ec;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
    if (ec) return;
    drained_ = 0;
    stream_.expires_after(std::chrono::seconds(drain_seconds_));
    drain();
  }

  void drain() {
    drain_buffer_.resize(64 * 1024);
    stream_.async_read_some(net::buffer(drain_buffer_), [self = shared_from_this()](beast::error_code ec, std::size_t n) {
      self->drained_ += n;
      if (!ec && self->drained_ < kDrainBytes) self->drain();
    });
  }

  static constexpr std::size_t kDrainBytes = 16 << 20;
  std::vector<char> drain_buffer_;
  std::size_t drained_ = 0;
  int drain_seconds_ = 5;

  beast::tcp_stream stream_;
  net::steady_timer deadline_;
  bool waiting_ = false;       // a compute job's answer is due
  std::uint64_t job_seq_ = 0;  // the compute job whose answer is due
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  const Shared& sh_;
  const std::string peer_;    // the peer's address
  const std::string client_;  // its key (client_key: IPv6 by /64): what its connections count against
  std::shared_ptr<void> slot_;
};

}  // namespace

struct HttpServer::Impl {
  Shared sh;
  // Declared before the io_context so they outlive its handlers.
  std::unique_ptr<ConnectionCounter> connections;
  std::unique_ptr<RunStore> runs;
  std::unique_ptr<SweepStore> sweeps;
  std::unique_ptr<SessionManager> sessions;
  net::io_context ioc;
  tcp::acceptor acceptor{net::make_strand(ioc)};
  net::steady_timer backoff{acceptor.get_executor()};
  // Declared after the io_context: its workers are joined first, while the (stopped)
  // io_context still takes the answers they post.
  std::unique_ptr<ComputePool> compute;
  int reserve_fd = -1;  // kept open to answer 503 when the process is out of descriptors
  std::vector<std::thread> threads;
  bool running = false;

  void accept() {
    acceptor.async_accept(net::make_strand(ioc), [this](beast::error_code ec, tcp::socket socket) {
      if (ec == net::error::operation_aborted || !acceptor.is_open()) return;
      if (ec) {
        // Out of descriptors (or any other accept failure): never spin. Shed what waits
        // with a 503 from the reserve descriptor, then wait a little before accepting.
        if (ec == net::error::no_descriptors || ec.value() == ENFILE) shed();
        backoff.expires_after(std::chrono::milliseconds(50));
        backoff.async_wait([this](beast::error_code e) {
          if (!e && acceptor.is_open()) accept();
        });
        return;
      }
      admit(std::move(socket));
      accept();
    });
  }

  void admit(tcp::socket socket) {
    if (reserve_fd < 0) reserve_fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
    beast::error_code ec;
    const auto remote = socket.remote_endpoint(ec);
    if (ec) return;  // gone already
    const std::string peer = remote.address().to_string();
    const std::string client = client_key(peer, "", {});
    std::make_shared<HttpSession>(std::move(socket), sh, peer, client, connections->acquire(client))->start();
  }

  // Frees the reserve descriptor, answers 503 to up to 16 waiting connections and
  // closes them, then takes the reserve back.
  void shed() {
    if (reserve_fd >= 0) ::close(reserve_fd);
    static constexpr char kBusy[] =
        "HTTP/1.1 503 Service Unavailable\r\nContent-Type: application/json\r\nConnection: close\r\n"
        "Retry-After: 1\r\nContent-Length: 89\r\n\r\n"
        "{\"error\":\"unavailable\",\"field\":\"\",\"detail\":\"the server is out of file descriptors\"}\n";
    for (int i = 0; i < 16; ++i) {
      const int fd = ::accept4(acceptor.native_handle(), nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (fd < 0) break;
      // Read what the client sent already (unread data would turn the close into a reset).
      char sink[4096];
      [[maybe_unused]] const auto r = ::recv(fd, sink, sizeof sink, MSG_DONTWAIT);
      [[maybe_unused]] const auto n = ::send(fd, kBusy, sizeof kBusy - 1, MSG_NOSIGNAL);
      ::shutdown(fd, SHUT_RDWR);
      ::close(fd);
    }
    reserve_fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);  // (-1 if another thread took it: admit() retries)
  }
};

HttpServer::HttpServer(ServerOptions options) : impl_(std::make_unique<Impl>()) {
  if (options.threads < 1 || options.threads > 64) throw std::invalid_argument("server.threads: expected 1 … 64");
  if (options.body_limit < 1024) throw std::invalid_argument("server.body_limit: at least 1024 bytes");
  if (options.max_connections_per_client < 1) {
    throw std::invalid_argument("--max-connections-per-client: must be ≥ 1");
  }
  beast::error_code ec;
  const auto addr = net::ip::make_address(options.host, ec);
  if (ec) throw std::invalid_argument("--host: not an IP address: " + options.host);
  // Off loopback, and wherever a real rig can be armed, commands need the token.
  if ((!addr.is_loopback() || !options.rig_url.empty()) && options.token.empty()) options.token = generate_token();
  if (!options.rig_url.empty()) rigproto::parse_udp_url(options.rig_url);  // "--rig: …" early
  if (!options.token.empty() && options.token.size() < 16) {
    throw std::invalid_argument("--token: at least 16 characters");
  }
  Impl& s = *impl_;
  s.sh.o = std::move(options);
  s.sh.policy.token = s.sh.o.token;
  s.sh.policy.instructor_token = s.sh.o.instructor_token;
  s.sh.policy.allowed_hosts = s.sh.o.allowed_hosts;
  s.sh.policy.allowed_origins = s.sh.o.allowed_origins;
  s.sh.policy.loopback = addr.is_loopback();
  s.sh.policy.trusted_proxies = s.sh.o.trusted_proxies;
  for (const auto& t : s.sh.o.trusted_proxies) {
    beast::error_code pe;
    net::ip::make_address(t, pe);
    if (pe) throw std::invalid_argument("--trusted-proxy: not an IP address: " + t);
  }
  ComputeOptions co;
  co.threads = s.sh.o.compute_threads;
  co.share = s.sh.o.compute_share;
  co.per_client = s.sh.o.compute_per_client;
  co.deadline = s.sh.o.compute_deadline;
  co.nice = s.sh.o.compute_nice;
  s.compute = std::make_unique<ComputePool>(co);  // (checks its options first)
  if (!s.sh.o.results_dir.empty()) {
    RunStoreOptions ro;
    ro.results_dir = s.sh.o.results_dir;
    ro.instance = s.sh.o.instance;
    ro.config_dir = s.sh.o.config_dir;
    ro.workers = s.sh.o.run_workers;
    ro.max_samples = s.sh.o.run_max_samples;
    ro.max_bytes = s.sh.o.run_max_bytes;
    ro.results_max_bytes = s.sh.o.results_max_bytes;
    ro.nice = s.sh.o.compute_nice;
    s.runs = std::make_unique<RunStore>(ro);
    SweepStoreOptions wo;
    wo.results_dir = s.sh.o.results_dir;
    wo.config_dir = s.sh.o.config_dir;
    wo.instance = s.sh.o.instance;
    wo.max_point_periods = s.sh.o.run_max_samples;
    wo.max_periods = 20 * s.sh.o.run_max_samples;
    wo.nice = s.sh.o.compute_nice;
    s.sweeps = std::make_unique<SweepStore>(wo);
  }
  SessionManagerOptions so;
  so.config_dir = s.sh.o.config_dir;
  so.instance = s.sh.o.instance;
  so.max_sessions = s.sh.o.max_sessions;
  so.max_sessions_per_client = s.sh.o.max_sessions_per_client;
  so.idle_timeout = s.sh.o.session_idle;
  so.rig_url = s.sh.o.rig_url;
  so.realtime = s.sh.o.realtime;
  so.stale_periods = s.sh.o.stale_periods;
  so.rig_watchdog_periods = s.sh.o.rig_watchdog_periods;
  so.rig_key = s.sh.o.rig_key;
  so.rig_insecure_no_key = s.sh.o.rig_insecure_no_key;
  s.sessions = std::make_unique<SessionManager>(so);
  s.connections = std::make_unique<ConnectionCounter>(s.sh.o.max_connections_per_client);
  s.sh.runs = s.runs.get();
  s.sh.sweeps = s.sweeps.get();
  s.sh.sessions = s.sessions.get();
  s.sh.compute = s.compute.get();
  s.sh.connections = s.connections.get();
}

const std::string& HttpServer::token() const { return impl_->sh.o.token; }

HttpServer::~HttpServer() { stop(); }

unsigned short HttpServer::start() {
  Impl& s = *impl_;
  const tcp::endpoint ep{net::ip::make_address(s.sh.o.host), s.sh.o.port};
  beast::error_code ec;
  s.acceptor.open(ep.protocol(), ec);
  if (!ec) s.acceptor.set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) s.acceptor.bind(ep, ec);
  if (!ec) s.acceptor.listen(net::socket_base::max_listen_connections, ec);
  if (!ec) s.acceptor.non_blocking(true, ec);  // shed() accepts directly and must never block
  if (ec) {
    throw std::runtime_error("cannot listen on " + s.sh.o.host + ":" + std::to_string(s.sh.o.port) + ": " + ec.message());
  }
  s.reserve_fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  s.sh.policy.port = s.acceptor.local_endpoint().port();
  s.accept();
  s.running = true;
  for (int i = 0; i < s.sh.o.threads; ++i) s.threads.emplace_back([&s] { s.ioc.run(); });
  return s.sh.policy.port;
}

bool HttpServer::stop(std::chrono::milliseconds grace) {
  Impl& s = *impl_;
  if (!s.running) return true;
  s.running = false;
  const auto t0 = std::chrono::steady_clock::now();
  net::post(s.acceptor.get_executor(), [&s] {
    beast::error_code ec;
    s.acceptor.close(ec);
    s.backoff.cancel();
  });
  // Compute jobs and scripted runs are cancelled first (they stop at their next check),
  // sessions end (their clients get a last "stopped" status within a few display ticks).
  // Everything shares one deadline, t0 + grace.
  const auto left = [&] {
    return std::max(std::chrono::milliseconds(0),
                    grace - std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - t0));
  };
  if (s.runs) s.runs->cancel_all();
  const bool compute_done = s.compute->stop(grace / 2);
  s.sessions->stop_all();
  std::this_thread::sleep_for(std::min(left(), std::chrono::milliseconds(300)));
  const bool runs_done = !s.runs || s.runs->wait_idle(left());
  s.ioc.stop();
  for (auto& t : s.threads) t.join();
  s.threads.clear();
  if (s.reserve_fd >= 0) ::close(s.reserve_fd);
  s.reserve_fd = -1;
  return compute_done && runs_done;
}

void HttpServer::run_until_signal() {
  net::io_context sig_ioc;
  net::signal_set signals(sig_ioc, SIGINT, SIGTERM);
  signals.async_wait([](beast::error_code, int) {});
  sig_ioc.run();
  if (!stop(std::chrono::milliseconds(1500))) {
    // A job inside one long library call cannot be interrupted: the process ends
    // without it, and a scripted run still running is marked failed first.
    if (impl_->runs) impl_->runs->fail_unfinished("the server stopped during the run");
    std::cout << "flexlab: a job did not stop within 1.5 s; exiting without it" << std::endl;
    std::_Exit(0);
  }
}

}  // namespace flexlab
