// Sessions per core: how many real-time live sessions (preset live_lshape: nonlinear
// ERLS plant, discrete LQR, 1 kHz, speed 1) one CPU sustains. The process pins
// itself to one CPU (its session threads inherit the mask), starts N LiveSessions,
// waits out a warm-up, then measures over a window each session's real-time factor
// (ring next_seq() difference × Ts ÷ wall time) and the process's CPU time
// (getrusage: user + system, all threads; sys% the kernel's part) and divides it by the periods run
// (µs of CPU per session period). Other processes sharing the CPU are not seen here.
//
//   build/tests/flexlab_sessions_per_core [--n 10,20,30,40,60] [--pull] [--warmup 2]
//                                         [--measure 10] [--cpu 0] [--min-rtf 0.95]
//                                         [--wake-every 0.004]
// --pull: every session gets a constant spring pull on its tip (200 N/m towards a
// point 2 cm off the tip along its direction of travel about the motor axis).
// --wake-every: LiveSessionOptions::wake_every [wall s] (0: a sleep every period).
// Stops after the first N whose min RTF < min-rtf.
#include <sched.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "model/json_fields.h"
#include "model/node_poses.h"
#include "server/live_session.h"
#include "server/session_command.h"

using namespace flexlab;
using nlohmann::json;

namespace {

struct CpuTimes {
  double user = 0, sys = 0;  // [s], all threads
};
CpuTimes cpu_times() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return {static_cast<double>(ru.ru_utime.tv_sec) + 1e-6 * static_cast<double>(ru.ru_utime.tv_usec),
          static_cast<double>(ru.ru_stime.tv_sec) + 1e-6 * static_cast<double>(ru.ru_stime.tv_usec)};
}

std::vector<int> parse_list(const char* s) {
  std::vector<int> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) out.push_back(std::atoi(item.c_str()));
  return out;
}

json run_command(LiveSession& s, const json& j) {
  return s.execute(parse_session_command(std::string_view(j.dump()), s.limits()));
}

void start_pull(LiveSession& s) {
  const auto run = s.current();
  const Mechanism& m = *run->run.mechanism;
  Eigen::VectorXd x;
  std::vector<double> tmp;
  run->ring->read(run->ring->next_seq() - 1, 1, tmp, x);
  const NodePose p0 = node_pose(m, x, m.tip_node);
  const MechanismJoint& j = m.joints[0];
  const Eigen::Vector3d tangent = j.axis0.cross(p0.position - j.point0).normalized();
  const Eigen::Vector3d goal = p0.position + 0.02 * tangent;
  run_command(s, json{{"cmd", "spring_pull"},
                      {"node", m.tip_node + 1},
                      {"target", {goal.x(), goal.y(), goal.z()}},
                      {"stiffness", 200}});
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> counts = {10, 20, 30, 40, 60};
  bool pull = false;
  double warmup = 2.0, measure = 10.0, min_rtf_target = 0.95;
  double wake_every = LiveSessionOptions{}.wake_every;
  int cpu = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--n") counts = parse_list(next());
    else if (a == "--pull") pull = true;
    else if (a == "--warmup") warmup = std::atof(next());
    else if (a == "--measure") measure = std::atof(next());
    else if (a == "--cpu") cpu = std::atoi(next());
    else if (a == "--min-rtf") min_rtf_target = std::atof(next());
    else if (a == "--wake-every") wake_every = std::atof(next());
    else {
      std::fprintf(stderr,
                   "usage: %s [--n 10,20,...] [--pull] [--warmup s] [--measure s] [--cpu k] [--min-rtf r] [--wake-every s]\n",
                   argv[0]);
      return 2;
    }
  }

  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  if (sched_setaffinity(0, sizeof set, &set) != 0) {
    std::printf("pinning to CPU %d FAILED (%s): the figures below are for the whole machine\n", cpu,
                std::strerror(errno));
  } else {
    std::printf("pinned to CPU %d (of %ld online)\n", cpu, sysconf(_SC_NPROCESSORS_ONLN));
  }
  std::printf("preset live_lshape, speed 1, %s, warm-up %.1f s, window %.1f s, a wake-up every %g ms\n",
              pull ? "spring pull on the tip (200 N/m, 2 cm)" : "plant at rest (no input)", warmup, measure,
              wake_every * 1e3);
  std::printf("%4s %8s %8s %8s %8s %8s %14s %8s %9s\n", "N", "min_rtf", "med_rtf", "max_rtf", "cpu%", "sys%",
              "us_cpu/period", "slips", "overruns");
  std::fflush(stdout);

  const json preset = json_load_file(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/live_lshape.json");
  LiveSessionOptions o;
  o.config_dir = FLEXLAB_CONFIG_DIR;
  o.speed = 1.0;
  o.wake_every = wake_every;

  for (const int n : counts) {
    std::vector<std::unique_ptr<LiveSession>> sessions;
    sessions.reserve(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      sessions.push_back(std::make_unique<LiveSession>("s" + std::to_string(i), SessionSource{preset, "live_lshape", ""}, o));
    }
    if (pull) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      for (auto& s : sessions) start_pull(*s);
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(warmup));

    std::vector<std::uint64_t> seq0(sessions.size());
    std::vector<long> slips0(sessions.size()), over0(sessions.size());
    const auto w0 = std::chrono::steady_clock::now();
    const CpuTimes c0 = cpu_times();
    for (std::size_t i = 0; i < sessions.size(); ++i) {
      seq0[i] = sessions[i]->current()->ring->next_seq();
      const json st = sessions[i]->status();
      slips0[i] = st["slips"].get<long>();
      over0[i] = st["overruns"].get<long>();
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(measure));
    std::vector<double> rtf(sessions.size());
    long slips = 0, overruns = 0;
    double periods = 0;
    for (std::size_t i = 0; i < sessions.size(); ++i) {
      const auto run = sessions[i]->current();
      const auto rows = static_cast<double>(run->ring->next_seq() - seq0[i]);
      periods += rows;
      rtf[i] = rows * run->run.design.Ts;
      const json st = sessions[i]->status();
      slips += st["slips"].get<long>() - slips0[i];
      // overruns restart at a slip (the clock re-anchors): count what is there now
      overruns += std::max(0L, st["overruns"].get<long>() - over0[i]);
      if (st["state"] != "running") std::printf("  session %zu: %s %s\n", i, st["state"].get<std::string>().c_str(),
                                                st["error"].get<std::string>().c_str());
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    const CpuTimes c1 = cpu_times();
    const double cpu_used = (c1.user - c0.user) + (c1.sys - c0.sys), sys_used = c1.sys - c0.sys;
    for (double& r : rtf) r /= wall;
    std::sort(rtf.begin(), rtf.end());
    const double med = rtf[rtf.size() / 2];
    std::printf("%4d %8.3f %8.3f %8.3f %8.1f %8.1f %14.2f %8ld %9ld\n", n, rtf.front(), med, rtf.back(),
                100 * cpu_used / wall, 100 * sys_used / wall, 1e6 * cpu_used / periods, slips, overruns);
    std::fflush(stdout);
    sessions.clear();
    if (rtf.front() < min_rtf_target) break;
  }
  return 0;
}
