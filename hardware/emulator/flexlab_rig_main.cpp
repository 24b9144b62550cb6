// flexlab-rig: the rig emulator (hardware/rig_emulator.h) as a program — the rig
// side of the rig protocol around the simulated nonlinear plant of an experiment
// config, on a UDP port, until SIGINT or SIGTERM.
//
//   flexlab-rig --experiment PATH|NAME [--config-dir DIR] [--host H] [--port P] [--rig-id N]
//               [--latency-ms X] [--jitter-ms X] [--loss P] [--seed N]
//
// Prints one line when listening and one status line per second (stdout). Exit
// codes: 0 stopped by a signal, 1 the rig failed (the socket, the rig thread),
// 2 bad options or config (the message names the option or the field).
#include <csignal>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <limits>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "hardware/rig_emulator.h"
#include "model/json_fields.h"

namespace {

using flexlab::RigEmulator;
using flexlab::RigEmulatorConfig;

const char* kUsage = R"(usage: flexlab-rig --experiment PATH|NAME [options]
  The rig emulator: answers the rig protocol (docs/rig-protocol.md) on UDP with the
  experiment's nonlinear plant, sensors and torque limit, at its scenario's Ts.
  Disarmed, a holding brake keeps the plant still. Stops on Ctrl-C (SIGINT) or SIGTERM.
options:
  --experiment PATH   experiment config (e.g. config/experiments/rig_lshape_lqg.json), or
                      its name in the config dir's experiments/ (rig_lshape_lqg)
  --config-dir DIR    where its paths are relative to (default: PATH's parent's parent)
  --host H            address to bind (default 127.0.0.1; "" or 0.0.0.0: every interface)
  --port P            UDP port (default 9000; 0: any free port)
  --rig-id N          the rig id (default 1)
  --latency-ms X      extra latency of each sensor packet [ms] (default 0)
  --jitter-ms X       uniform extra latency 0 … X [ms] (default 0)
  --loss P            probability 0 … 1 that a sensor packet is dropped (default 0)
  --seed N            seed of the loss and jitter generator (default 0)
  --help              this text
exit codes: 0 stopped by a signal, 1 the rig failed, 2 bad options or config.
)";

struct UsageError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

double number_option(const std::string& opt, const std::string& v, double min, double max) {
  std::size_t used = 0;
  double x = 0.0;
  try {
    x = std::stod(v, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != v.size() || v.empty() || !std::isfinite(x) || x < min || x > max) {
    char range[64];
    std::snprintf(range, sizeof range, "[%g, %g]", min, max);
    throw UsageError(opt + ": expected a number in " + range + ", got \"" + v + "\"");
  }
  return x;
}

unsigned long long integer_option(const std::string& opt, const std::string& v,
                                  unsigned long long max) {
  std::size_t used = 0;
  unsigned long long x = 0;
  const bool digits = !v.empty() && v.find_first_not_of("0123456789") == std::string::npos;
  try {
    if (digits) x = std::stoull(v, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (!digits || used != v.size() || x > max) {
    throw UsageError(opt + ": expected an integer 0 … " + std::to_string(max) + ", got \"" + v +
                     "\"");
  }
  return x;
}

// PATH as given, else a name in <config dir>/experiments/ (--config-dir, else
// $FLEXLAB_CONFIG_DIR, ./config and the source tree's config/).
std::string find_experiment(const std::string& arg, const std::string& config_dir, bool have_dir) {
  namespace fs = std::filesystem;
  if (fs::exists(arg)) return arg;
  std::vector<fs::path> dirs;
  if (have_dir) {
    dirs.push_back(config_dir);
  } else {
    if (const char* env = std::getenv("FLEXLAB_CONFIG_DIR")) dirs.push_back(env);
    dirs.push_back("config");
    dirs.push_back(fs::path(__FILE__).parent_path().parent_path().parent_path() / "config");
  }
  const std::string file = arg.size() > 5 && arg.ends_with(".json") ? arg : arg + ".json";
  for (const fs::path& d : dirs) {
    const fs::path p = d / "experiments" / file;
    if (fs::exists(p)) return p.string();
  }
  throw UsageError("--experiment: no such file or experiment name: " + arg);
}

RigEmulatorConfig parse(int argc, char** argv, bool& help) {
  RigEmulatorConfig c;
  c.port = 9000;
  std::string experiment, config_dir;
  bool have_dir = false;
  for (int i = 1; i < argc; ++i) {
    const std::string opt = argv[i];
    if (opt == "--help" || opt == "-h") {
      help = true;
      return c;
    }
    if (opt.rfind("--", 0) != 0) throw UsageError("unexpected argument \"" + opt + "\"");
    if (i + 1 >= argc) throw UsageError(opt + ": needs a value");
    const std::string v = argv[++i];
    if (opt == "--experiment") {
      experiment = v;
    } else if (opt == "--config-dir") {
      config_dir = v;
      have_dir = true;
    } else if (opt == "--host") {
      c.host = v;
    } else if (opt == "--port") {
      c.port = static_cast<std::uint16_t>(integer_option(opt, v, 65535));
    } else if (opt == "--rig-id") {
      c.rig_id = static_cast<std::uint32_t>(integer_option(opt, v, 0xFFFFFFFFull));
    } else if (opt == "--latency-ms") {
      c.faults.latency_s = number_option(opt, v, 0.0, 1e6) * 1e-3;
    } else if (opt == "--jitter-ms") {
      c.faults.jitter_s = number_option(opt, v, 0.0, 1e6) * 1e-3;
    } else if (opt == "--loss") {
      c.faults.loss = number_option(opt, v, 0.0, 1.0);
    } else if (opt == "--seed") {
      c.faults.seed = integer_option(opt, v, std::numeric_limits<std::uint64_t>::max());
    } else {
      throw UsageError("unknown option " + opt);
    }
  }
  if (experiment.empty()) throw UsageError("--experiment: required");
  experiment = find_experiment(experiment, config_dir, have_dir);
  if (!have_dir) {
    const std::filesystem::path dir = std::filesystem::path(experiment).parent_path().parent_path();
    config_dir = dir.empty() ? "." : dir.string();
  }
  try {
    c.experiment = flexlab::json_load_file(experiment);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--experiment: ") + e.what());
  }
  c.config_dir = config_dir;
  return c;
}

std::string sensor_list(const flexlab::rigproto::Description& d) {
  std::string s;
  for (const auto& ch : d.sensors) s += (s.empty() ? "" : ", ") + ch.name + " (" + ch.unit + ")";
  return "[" + s + "]";
}

}  // namespace

int main(int argc, char** argv) {
  RigEmulatorConfig config;
  bool help = false;
  try {
    config = parse(argc, argv, help);
  } catch (const UsageError& e) {
    std::cerr << "flexlab-rig: " << e.what() << "\n" << kUsage;
    return 2;
  }
  if (help) {
    std::cout << kUsage;
    return 0;
  }
  std::unique_ptr<RigEmulator> rig;
  try {
    rig = std::make_unique<RigEmulator>(config);
  } catch (const std::invalid_argument& e) {
    std::cerr << "flexlab-rig: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "flexlab-rig: " << e.what() << "\n";
    return 1;
  }

  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  const flexlab::rigproto::Description d = rig->description();
  int q_index = -1;
  for (std::size_t i = 0; i < d.sensors.size(); ++i) {
    if (d.sensors[i].name == "q") q_index = static_cast<int>(i);
  }
  std::printf("flexlab-rig: listening on udp://%s:%u, period %g ms, sensors %s\n",
              config.host.c_str(), static_cast<unsigned>(rig->port()), rig->period() * 1e3,
              sensor_list(d).c_str());
  std::fflush(stdout);
  rig->start();

  using clock = std::chrono::steady_clock;
  auto next = clock::now() + std::chrono::seconds(1);
  int code = 0;
  while (!g_stop) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (clock::now() < next) continue;
    next += std::chrono::seconds(1);
    const flexlab::RigEmulatorStats s = rig->stats();
    const long refused = s.refused_checksum + s.refused_session + s.refused_replay +
                         s.refused_payload + s.refused_other;
    std::printf("periods %ld  armed %s  sent %ld  dropped %ld  refused %ld  watchdog trips %ld",
                s.periods, s.armed ? "yes" : "no", s.sensor_sent, s.sensor_dropped, refused,
                s.watchdog_trips);
    if (q_index >= 0 && q_index < static_cast<int>(s.last_values.size())) {
      std::printf("  q %.3f deg", s.last_values[q_index] * 180.0 / M_PI);
    }
    if (!s.fault.empty()) std::printf("  fault: %s", s.fault.c_str());
    std::printf("\n");
    std::fflush(stdout);
    if (s.dead) {
      code = 1;
      break;
    }
  }
  rig->stop();
  std::printf("flexlab-rig: stopped after %ld periods\n", rig->stats().periods);
  return code;
}
