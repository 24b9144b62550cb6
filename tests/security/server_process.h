// A real `flexlab serve` process for the security tests (tests/security/): started
// with chosen options (and resource limits), its port read from what it prints;
// whether it is still alive, its memory and CPU time from /proc; raw bytes sent over
// TCP for requests no well-behaved client library would write.
#pragma once

#include <fcntl.h>
#include <sys/stat.h>
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace flexlab::test {

class ServerProcess {
 public:
  /// Starts `flexlab serve --port 0 <args…>` (FLEXLAB_BIN) with at most `max_fds`
  /// open descriptors (0: as inherited) and waits for its "serving" line.
  explicit ServerProcess(std::vector<std::string> args, int max_fds = 0) {
    int out[2];
    if (::pipe(out) != 0) throw std::runtime_error("pipe");
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork");
    if (pid_ == 0) {
      ::dup2(out[1], 1);
      ::close(out[0]);
      ::close(out[1]);
      if (max_fds > 0) {
        rlimit r{static_cast<rlim_t>(max_fds), static_cast<rlim_t>(max_fds)};
        ::setrlimit(RLIMIT_NOFILE, &r);
      }
      // FLEXLAB_TEST_BIN: another build's flexlab (to show that a test fails on it).
      const char* other = std::getenv("FLEXLAB_TEST_BIN");
      const std::string bin = other && *other ? other : FLEXLAB_BIN;
      std::vector<std::string> all = {bin, "serve", "--port", "0", "--config-dir", FLEXLAB_CONFIG_DIR,
                                      "--web", FLEXLAB_WEB_DIR};
      all.insert(all.end(), args.begin(), args.end());
      std::vector<char*> argv;
      for (auto& a : all) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(bin.c_str(), argv.data());
      ::_exit(127);
    }
    ::close(out[1]);
    out_ = out[0];
    // "flexlab: serving http://127.0.0.1:PORT/…"
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (port_ == 0 && std::chrono::steady_clock::now() < until) {
      pollfd p{out_, POLLIN, 0};
      if (::poll(&p, 1, 100) <= 0) continue;
      char buf[512];
      const ssize_t n = ::read(out_, buf, sizeof buf);
      if (n <= 0) break;
      log_.append(buf, static_cast<std::size_t>(n));
      const auto at = log_.find("serving http://127.0.0.1:");
      if (at != std::string::npos) port_ = static_cast<unsigned short>(std::stoi(log_.substr(at + 25)));
    }
    if (port_ == 0) throw std::runtime_error("flexlab serve did not start: " + log_);
  }
  ~ServerProcess() {
    if (pid_ > 0 && alive()) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    if (out_ >= 0) ::close(out_);
  }
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  unsigned short port() const { return port_; }
  pid_t pid() const { return pid_; }
  /// The process has not exited (reaps it if it has; exit_status() then tells how).
  bool alive() {
    if (exited_) return false;
    int st = 0;
    if (::waitpid(pid_, &st, WNOHANG) == pid_) {
      exited_ = true;
      status_ = st;
      return false;
    }
    return true;
  }
  int exit_status() const { return status_; }
  /// Sends SIGTERM and returns the seconds until the process exited (or < 0 after `wait`).
  double terminate(std::chrono::milliseconds wait) {
    const auto t0 = std::chrono::steady_clock::now();
    ::kill(pid_, SIGTERM);
    while (std::chrono::steady_clock::now() - t0 < wait) {
      if (!alive()) return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return -1;
  }
  /// Resident memory [kB] (VmRSS of /proc/<pid>/status).
  long rss_kb() const {
    std::ifstream f("/proc/" + std::to_string(pid_) + "/status");
    std::string line;
    while (std::getline(f, line)) {
      if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
    }
    return -1;
  }
  /// User + system CPU time [s] (/proc/<pid>/stat, fields 14 and 15).
  double cpu_seconds() const {
    std::ifstream f("/proc/" + std::to_string(pid_) + "/stat");
    std::string s((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    std::istringstream in(s.substr(s.rfind(')') + 2));
    std::string field;
    double ticks = 0;
    for (int i = 3; i <= 15 && in >> field; ++i) {
      if (i >= 14) ticks += std::stod(field);
    }
    return ticks / static_cast<double>(::sysconf(_SC_CLK_TCK));
  }
  /// What it printed so far (stdout).
  const std::string& log() {
    char buf[4096];
    for (;;) {
      pollfd p{out_, POLLIN, 0};
      if (::poll(&p, 1, 0) <= 0) break;
      const ssize_t n = ::read(out_, buf, sizeof buf);
      if (n <= 0) break;
      log_.append(buf, static_cast<std::size_t>(n));
    }
    return log_;
  }

 private:
  pid_t pid_ = -1;
  int out_ = -1;
  unsigned short port_ = 0;
  bool exited_ = false;
  int status_ = 0;
  std::string log_;
};

/// A file in the temporary folder holding `text`, with permission bits `mode` (a token
/// file for --token-file or --instructor-token-file); its path.
inline std::string token_file(const std::string& name, const std::string& text, int mode) {
  const std::string path = (std::filesystem::temp_directory_path() / name).string();
  std::filesystem::remove(path);
  std::ofstream(path) << text;
  ::chmod(path.c_str(), static_cast<mode_t>(mode));
  return path;
}

/// A TCP connection to 127.0.0.1:port from the loopback address `from` (any of
/// 127.0.0.0/8: several "client addresses" on one machine); a raw descriptor, -1 on failure.
inline int tcp_connect(unsigned short port, const char* from = "127.0.0.1") {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in src{};
  src.sin_family = AF_INET;
  ::inet_pton(AF_INET, from, &src.sin_addr);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&src), sizeof src) != 0) {
    ::close(fd);
    return -1;
  }
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

/// Sends `bytes` as they are and reads the answer until the server closes or `wait`
/// passes ("" if nothing came).
inline std::string raw_exchange(unsigned short port, const std::string& bytes,
                                std::chrono::milliseconds wait = std::chrono::milliseconds(5000),
                                const char* from = "127.0.0.1") {
  const int fd = tcp_connect(port, from);
  if (fd < 0) return "";
  ::send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL);
  std::string out;
  const auto until = std::chrono::steady_clock::now() + wait;
  while (std::chrono::steady_clock::now() < until) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 20) <= 0) {
      if (!out.empty() && out.find("\r\n\r\n") != std::string::npos) {
        // A complete response with a Content-Length we have read in full: done.
        const auto cl = out.find("Content-Length: ");
        const auto body = out.find("\r\n\r\n") + 4;
        if (cl != std::string::npos && out.size() >= body + std::stoul(out.substr(cl + 16))) break;
        if (out.rfind("HTTP/1.1 101", 0) == 0) break;
      }
      continue;
    }
    char buf[65536];
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) break;
    out.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fd);
  return out;
}

/// The status code of a raw HTTP response (0 if none).
inline int status_of(const std::string& response) {
  if (response.rfind("HTTP/1.", 0) != 0 || response.size() < 12) return 0;
  return std::atoi(response.c_str() + 9);
}

/// The body of a raw HTTP response.
inline std::string body_of(const std::string& response) {
  const auto at = response.find("\r\n\r\n");
  return at == std::string::npos ? "" : response.substr(at + 4);
}

/// A WebSocket upgrade request for `target` with extra header lines (each ending "\r\n").
inline std::string upgrade_request(const std::string& target, unsigned short port, const std::string& extra = "") {
  return "GET " + target + " HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) +
         "\r\nConnection: Upgrade\r\nUpgrade: websocket\r\nSec-WebSocket-Version: 13\r\n"
         "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n" +
         extra + "\r\n";
}

}  // namespace flexlab::test

namespace flexlab::test {

struct RawReply {
  int status = 0;
  std::string body;
};

/// One HTTP/1.1 request written by hand (headers: "Name: value\r\n" lines), Connection: close.
inline RawReply http_raw(unsigned short port, const std::string& method, const std::string& target,
                         const std::string& body = "", const std::string& headers = "",
                         std::chrono::milliseconds wait = std::chrono::milliseconds(30000),
                         const char* from = "127.0.0.1") {
  const std::string req = method + " " + target + " HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) +
                          "\r\nConnection: close\r\n" + headers + "Content-Length: " + std::to_string(body.size()) +
                          "\r\n\r\n" + body;
  const std::string res = raw_exchange(port, req, wait, from);
  return {status_of(res), body_of(res)};
}

}  // namespace flexlab::test
