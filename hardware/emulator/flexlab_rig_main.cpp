// flexlab-rig: the rig emulator (hardware/emulator/rig_emulator.h) as a program — the rig
// side of the rig protocol around the simulated nonlinear plant of an experiment
// config, on a UDP port, until SIGINT or SIGTERM.
//
//   flexlab-rig --experiment PATH|NAME (--key-file KEY | --insecure-no-key)
//               [--config-dir DIR] [--host H] [--port P] [--rig-id N]
//               [--latency-ms X] [--jitter-ms X] [--loss P] [--seed N]
//   flexlab-rig --gen-key KEY
//
// Every packet is authenticated under the pre-shared key of --key-file (64 hex digits,
// mode 0600: hardware/rig_key.h); without one it refuses to start unless told
// --insecure-no-key (the all-zero key: a warning on stderr). --gen-key writes a new key
// file and exits. Prints one line when listening and one status line per second
// (stdout). Exit codes: 0 stopped by a signal (or a key written), 1 the rig failed (the
// socket, the rig thread), 2 bad options or config (the message names the option or
// the field).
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

#include "model/data_dirs.h"
#include "hardware/emulator/rig_emulator.h"
#include "hardware/rig_key.h"
#include "model/json_fields.h"

namespace {

using flexlab::RigEmulator;
using flexlab::RigEmulatorConfig;

const char* kUsage = R"(usage: flexlab-rig --experiment PATH|NAME (--key-file KEY | --insecure-no-key) [options]
       flexlab-rig --gen-key KEY
  The rig emulator: answers the rig protocol (docs/rig-protocol.md) on UDP with the
  experiment's nonlinear plant, sensors and torque limit, at its scenario's Ts.
  Disarmed, a holding brake keeps the plant still. Stops on Ctrl-C (SIGINT) or SIGTERM.
  Every packet is authenticated (HMAC-SHA-256) under a pre-shared key that the host
  (flexlab run/serve --rig ... --key-file KEY) must hold too.
options:
  --experiment PATH   experiment config (e.g. config/experiments/rig_lshape_lqg.json), or
                      its name in the config dir's experiments/ (rig_lshape_lqg)
  --key-file KEY      the pre-shared key: a file of 64 hex digits, mode 0600 (required,
                      unless --insecure-no-key)
  --insecure-no-key   run WITHOUT authentication (the all-zero key): anyone who can send
                      a datagram to the port can arm the rig; for an isolated machine only
  --gen-key KEY       write a new random key to the file KEY (mode 0600; never over an
                      existing file) and exit; or: (umask 077; openssl rand -hex 32 > KEY)
  --config-dir DIR    where its paths are relative to (default: PATH's parent's parent)
  --host H            address to bind (default 127.0.0.1; "" or 0.0.0.0: every interface)
  --port P            UDP port (default 9000; 0: any free port)
  --rig-id N          the rig id (default 1)
  --latency-ms X      extra latency of each sensor packet [ms] (default 0)
  --jitter-ms X       uniform extra latency 0 … X [ms] (default 0)
  --loss P            probability 0 … 1 that a sensor packet is dropped (default 0)
  --seed N            seed of the loss and jitter generator (default 0)
  --help              this text
exit codes: 0 stopped by a signal (or --gen-key wrote the key), 1 the rig failed,
2 bad options or config.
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

// PATH as given, else a name in <config dir>/experiments/ (--config-dir, else ./config,
// then model/data_dirs.h's default: $FLEXLAB_CONFIG_DIR, the installed one, the source tree's).
std::string find_experiment(const std::string& arg, const std::string& config_dir, bool have_dir) {
  namespace fs = std::filesystem;
  if (fs::exists(arg)) return arg;
  std::vector<fs::path> dirs;
  if (have_dir) {
    dirs.push_back(config_dir);
  } else {
    dirs.push_back("config");
    dirs.push_back(flexlab::default_config_dir());
  }
  const std::string file = arg.size() > 5 && arg.ends_with(".json") ? arg : arg + ".json";
  for (const fs::path& d : dirs) {
    const fs::path p = d / "experiments" / file;
    if (fs::exists(p)) return p.string();
  }
  throw UsageError("--experiment: no such file or experiment name: " + arg);
}

struct Parsed {
  RigEmulatorConfig config;
  bool help = false;
  std::string gen_key;  // --gen-key PATH: write a key there and exit
};

Parsed parse(int argc, char** argv) {
  Parsed p;
  RigEmulatorConfig& c = p.config;
  c.port = 9000;
  std::string experiment, config_dir, key_file;
  bool have_dir = false;
  for (int i = 1; i < argc; ++i) {
    const std::string opt = argv[i];
    if (opt == "--help" || opt == "-h") {
      p.help = true;
      return p;
    }
    if (opt == "--insecure-no-key") {
      c.insecure_no_key = true;
      continue;
    }
    if (opt.rfind("--", 0) != 0) throw UsageError("unexpected argument \"" + opt + "\"");
    if (i + 1 >= argc) throw UsageError(opt + ": needs a value");
    const std::string v = argv[++i];
    if (opt == "--gen-key") {
      if (v.empty()) throw UsageError("--gen-key: needs a file name");
      p.gen_key = v;
    } else if (opt == "--key-file") {
      key_file = v;
    } else if (opt == "--experiment") {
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
  if (!p.gen_key.empty()) {
    if (argc != 3) throw UsageError("--gen-key: takes no other option");
    return p;
  }
  if (!key_file.empty() && c.insecure_no_key) {
    throw UsageError("--key-file and --insecure-no-key: choose one");
  }
  if (key_file.empty() && !c.insecure_no_key) {
    throw UsageError("--key-file: required (the rig protocol's pre-shared key; make one with flexlab-rig "
                     "--gen-key KEY), or --insecure-no-key to run without authentication");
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
  if (!key_file.empty()) {
    try {
      c.key = flexlab::load_rig_key(key_file);
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());  // "--key-file: PATH: …"
    }
  }
  return p;
}

std::string sensor_list(const flexlab::rigproto::Description& d) {
  std::string s;
  for (const auto& ch : d.sensors) s += (s.empty() ? "" : ", ") + ch.name + " (" + ch.unit + ")";
  return "[" + s + "]";
}

}  // namespace

int main(int argc, char** argv) {
  Parsed parsed;
  try {
    parsed = parse(argc, argv);
  } catch (const UsageError& e) {
    std::cerr << "flexlab-rig: " << e.what() << "\n" << kUsage;
    return 2;
  }
  if (parsed.help) {
    std::cout << kUsage;
    return 0;
  }
  if (!parsed.gen_key.empty()) {
    try {
      flexlab::write_new_rig_key(parsed.gen_key);
    } catch (const std::exception& e) {
      std::cerr << "flexlab-rig: " << e.what() << "\n";
      return 2;
    }
    std::printf("flexlab-rig: wrote a new rig key to %s (mode 0600); give the same file to the host: "
                "flexlab run/serve --rig ... --key-file %s\n",
                parsed.gen_key.c_str(), parsed.gen_key.c_str());
    return 0;
  }
  const RigEmulatorConfig& config = parsed.config;
  if (config.insecure_no_key) {
    std::string w = flexlab::kInsecureNoKeyWarning;
    for (std::size_t at = 0; (at = w.find("WARNING", at)) != std::string::npos; at += 20) {
      w.insert(at, "flexlab-rig: ");
    }
    std::cerr << w;
    std::cerr.flush();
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
  for (const auto& a : d.actuators) {
    if (!std::isfinite(a.min) || !std::isfinite(a.max)) {
      std::cerr << "flexlab-rig: warning: actuator " << a.name
                << " has no torque limit (the experiment's torque_limit): commands to it are not clamped\n";
    }
  }
  std::printf("flexlab-rig: listening on udp://%s:%u, period %g ms, sensors %s, %s\n",
              config.host.c_str(), static_cast<unsigned>(rig->port()), rig->period() * 1e3,
              sensor_list(d).c_str(), config.insecure_no_key ? "NOT AUTHENTICATED" : "authenticated");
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
    const long refused = s.refused_mac + s.refused_short + s.refused_rig_id + s.refused_type +
                         s.refused_payload + s.refused_session + s.refused_replay + s.refused_window +
                         s.refused_rate + s.refused_busy + s.refused_watchdog + s.refused_cookie;
    std::printf("periods %ld  session %s  armed %s  sent %ld  dropped %ld  refused %ld (mac %ld)  "
                "watchdog trips %ld",
                s.periods, s.session_open ? "open" : "none", s.armed ? "yes" : "no", s.sensor_sent,
                s.sensor_dropped, refused, s.refused_mac, s.watchdog_trips);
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
