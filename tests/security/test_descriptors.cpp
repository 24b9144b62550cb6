// Hardening item 6: with `ulimit -n 64` and 100 idle connections the accept loop spun
// at 137 % CPU and /api/health stopped answering. Now a client address holds at most
// --max-connections-per-client connections (more get 503), and when the process is out
// of descriptors the accept loop backs off and answers 503 from one kept in reserve.
#include <gtest/gtest.h>

#include <thread>
#include <vector>

#include "server_process.h"

using namespace flexlab::test;

namespace test_descriptors {

// Opens n idle connections from `from` (descriptors that connected; the kernel's
// backlog may take more than the server accepts).
std::vector<int> idle_connections(unsigned short port, int n, const char* from) {
  std::vector<int> fds;
  for (int i = 0; i < n; ++i) {
    const int fd = tcp_connect(port, from);
    if (fd >= 0) fds.push_back(fd);
  }
  return fds;
}

// The server's CPU use over `window` [fraction of one core].
double cpu_use(ServerProcess& srv, std::chrono::milliseconds window) {
  const double c0 = srv.cpu_seconds();
  std::this_thread::sleep_for(window);
  return (srv.cpu_seconds() - c0) / std::chrono::duration<double>(window).count();
}

TEST(SecurityDescriptors, IdleConnectionsFromOneAddressAreCappedAndHealthAnswers) {
  ServerProcess srv({"--max-connections-per-client", "32"}, /*max_fds=*/64);
  const unsigned short port = srv.port();
  std::vector<int> fds = idle_connections(port, 100, "127.0.0.1");
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const double cpu = cpu_use(srv, std::chrono::milliseconds(2000));
  const auto t0 = std::chrono::steady_clock::now();
  const RawReply h = http_raw(port, "GET", "/api/health", "", "", std::chrono::milliseconds(3000), "127.0.0.2");
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("100 idle connections, ulimit -n 64: server CPU %.0f %%, /api/health %d in %.1f ms\n", 100 * cpu,
              h.status, 1e3 * took);
  EXPECT_LT(cpu, 0.2);
  EXPECT_EQ(h.status, 200);
  EXPECT_LT(took, 1.0);
  for (int fd : fds) ::close(fd);
  EXPECT_TRUE(srv.alive());
}

TEST(SecurityDescriptors, OutOfDescriptorsTheAcceptLoopBacksOffAndAnswers503) {
  // A cap above the descriptor limit: the process itself runs out.
  ServerProcess srv({"--max-connections-per-client", "100000"}, /*max_fds=*/64);
  const unsigned short port = srv.port();
  std::vector<int> fds = idle_connections(port, 100, "127.0.0.1");
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const double cpu = cpu_use(srv, std::chrono::milliseconds(2000));
  const RawReply h = http_raw(port, "GET", "/api/health", "", "", std::chrono::milliseconds(3000), "127.0.0.2");
  std::printf("out of descriptors: server CPU %.0f %%, /api/health answers %d\n", 100 * cpu, h.status);
  EXPECT_LT(cpu, 0.2) << "the accept loop spins";
  EXPECT_TRUE(h.status == 503 || h.status == 200) << h.status;
  // The idle ones go (they time out, or their clients leave): the server answers again.
  for (int fd : fds) ::close(fd);
  RawReply after;
  for (int i = 0; i < 50 && after.status != 200; ++i) {
    after = http_raw(port, "GET", "/api/health", "", "", std::chrono::milliseconds(2000), "127.0.0.2");
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_EQ(after.status, 200);
  EXPECT_TRUE(srv.alive());
}

}  // namespace test_descriptors
