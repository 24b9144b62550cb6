#include "hardware/emulator/rig_emulator.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <random>
#include <stdexcept>
#include <utility>

#include "hardware/experiment/experiment.h"
#include "hardware/realtime_clock.h"
#include "hardware/sim_rig.h"
#include "model/json_fields.h"

namespace flexlab {

namespace {

using nlohmann::json;
constexpr double kInf = std::numeric_limits<double>::infinity();

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

[[noreturn]] void fault_error(const std::string& field, const std::string& what) {
  throw std::invalid_argument("rig_emulator.faults." + field + ": " + what);
}

// "u25" → 25 (its 1-based global DOF), else 0.
int dof_of(const std::string& label) {
  if (label.size() < 2 || label[0] != 'u') return 0;
  if (label.find_first_not_of("0123456789", 1) != std::string::npos || label.size() > 6) return 0;
  return std::stoi(label.substr(1));
}

// The experiment's optional "rig": {"position_limits_deg": [min, max]} in rad; ±inf if absent.
std::pair<double, double> position_limits(const json& experiment) {
  if (!experiment.is_object() || !experiment.contains("rig")) return {-kInf, kInf};
  const json& rig = experiment["rig"];
  if (!rig.is_object()) json_error("experiment.rig", "expected an object");
  if (!rig.contains("position_limits_deg")) return {-kInf, kInf};
  const json& l = rig["position_limits_deg"];
  const std::string p = "experiment.rig.position_limits_deg";
  if (!l.is_array() || l.size() != 2 || !l[0].is_number() || !l[1].is_number()) {
    json_error(p, "expected [min, max] in degrees");
  }
  const double lo = l[0].get<double>(), hi = l[1].get<double>();
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi)) {
    json_error(p, "expected finite min < max, got [" + num(lo) + ", " + num(hi) + "]");
  }
  return {lo * M_PI / 180.0, hi * M_PI / 180.0};
}

// What the rig thread alone touches.
struct ThreadState {
  RigSession session;             // the protocol's rig side
  Eigen::VectorXd torque;         // session.torque as the SimRig takes it
  Eigen::VectorXd zero;
  std::string plant_fault;        // why the plant failed, empty if not
  std::mt19937_64 rng;
  std::uint64_t seed = 0;
  int stuck = -1;
  bool stuck_captured = false;
  double stuck_value = 0.0;
  Eigen::VectorXd last_y;
  struct Queued {
    UdpPeer peer;
    rigproto::Header header;
    rigproto::Sensor sensor;
  };
  std::multimap<std::uint64_t, Queued> queue;  // by due time [ns]
  std::vector<std::uint8_t> rx, tx, reply;
  RigEmulatorStats stats;
};

}  // namespace

void validate(const RigFaults& f, int sensors) {
  if (!std::isfinite(f.latency_s) || f.latency_s < 0.0) {
    fault_error("latency_s", "must be finite and >= 0 [s], got " + num(f.latency_s));
  }
  if (!std::isfinite(f.jitter_s) || f.jitter_s < 0.0) {
    fault_error("jitter_s", "must be finite and >= 0 [s], got " + num(f.jitter_s));
  }
  if (!(f.loss >= 0.0 && f.loss <= 1.0)) {
    fault_error("loss", "must be a probability in [0, 1], got " + num(f.loss));
  }
  if (f.stuck_sensor < -1 || f.stuck_sensor >= sensors) {
    fault_error("stuck_sensor", "must be -1 (none) or a sensor index in [0, " +
                                    std::to_string(sensors) + "), got " +
                                    std::to_string(f.stuck_sensor));
  }
}

// The cable robot's state labels (model/cable_robot_plant.h): x, y [m], θ, φ_i [rad],
// their rates, "d" + a label for the rate of a motor angle.
std::string cable_measurement_unit(const std::string& label) {
  if (label == "x" || label == "y") return "m";
  if (label == "vx" || label == "vy") return "m/s";
  if (label == "theta" || label.rfind("phi", 0) == 0) return "rad";
  if (label == "omega" || label.rfind("dphi", 0) == 0) return "rad/s";
  if (label.rfind("ddphi", 0) == 0) return "rad/s2";
  return "SI";
}

std::string measurement_unit(const std::string& label, const std::vector<std::string>& joints) {
  auto is_joint = [&](const std::string& b) {
    return std::find(joints.begin(), joints.end(), b) != joints.end();
  };
  std::string base = label;
  int derivatives = 0;
  while (!is_joint(base) && dof_of(base) == 0 && base.size() > 1 && base[0] == 'd') {
    base.erase(0, 1);
    ++derivatives;
  }
  const int dof = dof_of(base);
  if ((!is_joint(base) && dof == 0) || derivatives > 2) return "SI";
  const std::string unit = is_joint(base) || (dof - 1) % 6 >= 3 ? "rad" : "m";
  return unit + (derivatives == 1 ? "/s" : derivatives == 2 ? "/s2" : "");
}

RigEmulator::RigEmulator(RigEmulatorConfig config) : config_(std::move(config)) {
  if (is_insecure(config_.key) && !config_.insecure_no_key) {
    throw std::invalid_argument(
        "rig_emulator.key: no key; give the rig a pre-shared key (flexlab-rig --key-file), or set "
        "insecure_no_key (--insecure-no-key) to run without authentication");
  }
  if (!is_insecure(config_.key) && config_.insecure_no_key) {
    throw std::invalid_argument("rig_emulator.key: a key and insecure_no_key both given; choose one");
  }
  RunOptions options;
  options.first_run_only = true;
  // The experiment's actuator_delay_samples models a real rig's period of delay in a
  // simulation; here the protocol's own timing brings it, so it is not added again.
  nlohmann::json experiment = config_.experiment;
  experiment.erase("actuator_delay_samples");
  prepared_ = prepare_experiment(experiment, config_.config_dir, options);
  const PreparedRun run = prepared_run(*prepared_, 0);
  rig_ = run.rig;
  Ts_ = run.loop->scenario().Ts;
  clock_ = config_.clock ? config_.clock : std::make_shared<RealTimeClock>(1.0);
  const double period_ns = std::round(Ts_ * 1e9);
  if (!(period_ns >= 1.0 && period_ns <= 4294967295.0)) {
    json_error("experiment.scenario.Ts", "the rig period must be 1 ns … 4.29 s, got " + num(Ts_));
  }

  std::vector<std::string> joints;
  if (run.mechanism) {
    for (const MechanismJoint& j : run.mechanism->joints) joints.push_back(j.name);
  }
  const auto [q_min, q_max] = position_limits(config_.experiment);
  description_.mechanism = run.cable_robot ? rigproto::Mechanism::kFeriba3 : rigproto::Mechanism::kLShape;
  description_.period_ns = static_cast<std::uint32_t>(period_ns);
  description_.watchdog_periods = 20;
  for (const std::string& label : rig_->measurement_labels()) {
    const bool q = label == "q";
    description_.sensors.push_back({label, run.cable_robot ? cable_measurement_unit(label) : measurement_unit(label, joints),
                                    q ? q_min : -kInf, q ? q_max : kInf});
  }
  const int na = rig_->num_actuators();
  torque_limit_ = Eigen::VectorXd::Constant(na, kInf);
  if (rig_->config().torque_limit.size() == na) torque_limit_ = rig_->config().torque_limit;
  for (int i = 0; i < na; ++i) {
    const std::string name = na == 1 ? "tau" : "tau" + std::to_string(i + 1);
    description_.actuators.push_back({name, "N.m", -torque_limit_[i], torque_limit_[i]});
  }
  // Refuse now what could not go on the wire (too many channels, long labels).
  try {
    std::vector<std::uint8_t> probe;
    rigproto::encode_description(config_.key, {}, description_, probe);
  } catch (const std::invalid_argument& e) {
    json_error("experiment.sensors",
               std::to_string(description_.sensors.size()) + " sensors and " + std::to_string(na) +
                   " actuator(s) do not fit one DESCRIPTION packet (" + e.what() +
                   "); list the sensors the rig has (none = every state)");
  }
  validate(config_.faults, static_cast<int>(description_.sensors.size()));
  faults_ = config_.faults;
  session_config_ = {config_.key, config_.rig_id, description_};
  stats_.last_torque.assign(na, 0.0);
  stats_.plant_time = rig_->time();

  socket_ = std::make_unique<UdpSocket>(config_.host, config_.port);
  port_ = socket_->local_port();
}

RigEmulator::~RigEmulator() { stop(); }

void RigEmulator::start() {
  if (started_) return;
  started_ = true;
  thread_ = std::thread([this] { run(); });
}

void RigEmulator::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

rigproto::Description RigEmulator::description() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return description_;
}

void RigEmulator::set_faults(const RigFaults& faults) {
  validate(faults, static_cast<int>(description_.sensors.size()));
  std::lock_guard<std::mutex> lock(mutex_);
  faults_ = faults;
}

RigFaults RigEmulator::faults() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return faults_;
}

RigEmulatorStats RigEmulator::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

namespace {

void send(UdpSocket& socket, const UdpPeer& to, const std::vector<std::uint8_t>& bytes,
          RigEmulatorStats& s) {
  try {
    socket.send_to(to, bytes);
  } catch (const std::runtime_error&) {
    ++s.send_errors;
  }
}

void send_sensor(UdpSocket& socket, const RigKey& key, ThreadState::Queued& q, ThreadState& st) {
  q.header.t_send_ns = monotonic_ns();
  rigproto::encode_sensor(key, q.header, q.sensor, st.tx);
  send(socket, q.peer, st.tx, st.stats);
}

}  // namespace

void RigEmulator::run() {
  ThreadState st;
  const int na = rig_->num_actuators();
  const int ns = static_cast<int>(description_.sensors.size());
  st.session = new_rig_session(session_config_, monotonic_ns());
  st.zero = Eigen::VectorXd::Zero(na);
  st.torque = st.zero;
  st.rx.resize(rigproto::kMaxPacketBytes + 64);
  st.tx.reserve(rigproto::kMaxPacketBytes);
  st.reply.reserve(rigproto::kMaxDescriptionBytes);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    st.stats = stats_;
    st.seed = faults_.seed;
  }
  st.rng.seed(st.seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  // Published before every send, so a host that got a packet finds it counted.
  auto publish = [&] {
    static_cast<RigSessionStats&>(st.stats) = st.session.stats;
    st.stats.armed = st.session.armed;
    st.stats.session_open = st.session.open;
    st.stats.plant_time = rig_->time();
    st.stats.fault = !st.plant_fault.empty()       ? st.plant_fault
                     : st.session.command_fault ? "a command's torque is not finite"
                                                : "";
    std::lock_guard<std::mutex> lock(mutex_);
    stats_ = st.stats;
    description_.watchdog_periods = st.session.watchdog_periods;
  };
  auto plant_failed = [&](const std::exception& e) {
    st.session.plant_fault = true;
    st.session.armed = false;
    st.plant_fault = std::string("plant: ") + e.what();
  };

  try {
    clock_->start(0.0);
    for (long k = 0; !stop_; ++k) {
      RigFaults f;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        f = faults_;
      }
      if (f.seed != st.seed) st.rng.seed(st.seed = f.seed);
      if (f.dead) {
        socket_.reset();
        st.stats.dead = true;
        break;
      }
      ++st.stats.periods;

      if (!f.frozen) {
        // 1. Drain the socket (bounded, so a flood cannot stall the plant).
        bool accepted = false;
        for (int n = 0; n < 256; ++n) {
          UdpPeer from;
          const std::size_t got = socket_->receive(st.rx, 0.0, &from);
          if (got == 0) break;
          accepted |= rig_receive(st.session, session_config_, {st.rx.data(), got}, from, monotonic_ns(), st.reply);
          if (!st.reply.empty()) {
            publish();
            send(*socket_, from, st.reply, st.stats);
          }
        }
        if (st.session.stats.estops > 0 && st.stats.estop_period < 0) st.stats.estop_period = st.stats.periods;
        // 2. The watchdog; a silent owner's session lapses.
        rig_end_period(st.session, session_config_, accepted, monotonic_ns());
      }

      // 3. The torque from now on; the sample.
      const bool armed = st.session.armed;
      for (int i = 0; i < na; ++i) st.torque[i] = st.session.torque[i];
      try {
        rig_->write(armed ? st.torque : st.zero, {});
      } catch (const std::exception& e) {
        plant_failed(e);
        rig_->write(st.zero, {});
      }
      if (!f.frozen) {
        Eigen::VectorXd y = rig_->read().y;
        if (f.stuck_sensor != st.stuck) {
          st.stuck = f.stuck_sensor;
          st.stuck_captured = st.stuck >= 0 && st.last_y.size() == ns;
          if (st.stuck_captured) st.stuck_value = st.last_y[st.stuck];
        }
        if (st.stuck >= 0) {
          if (!st.stuck_captured) st.stuck_value = y[st.stuck];
          st.stuck_captured = true;
          y[st.stuck] = st.stuck_value;
        }
        st.last_y = y;
        const Eigen::VectorXd applied = st.session.armed ? rig_->applied_torque() : st.zero;
        std::uint32_t status = 0;
        if (st.session.armed) status |= rigproto::kStatusArmed;
        if (st.session.estop) status |= rigproto::kStatusEstop;
        if (st.session.watchdog) status |= rigproto::kStatusWatchdog;
        if (st.session.command_fault || st.session.plant_fault) status |= rigproto::kStatusFault;
        for (int i = 0; i < na; ++i) {
          if (std::abs(applied[i]) >= torque_limit_[i]) status |= rigproto::kStatusSaturated;
        }
        st.stats.status = status;
        st.stats.last_values.assign(y.data(), y.data() + y.size());
        st.stats.last_torque.assign(applied.data(), applied.data() + applied.size());
        if (st.session.open) {
          ThreadState::Queued q;
          q.peer = st.session.host;
          q.header = rig_next_header(st.session, session_config_, rigproto::PacketType::kSensor, 0);
          q.sensor.t_sample_ns = monotonic_ns();
          q.sensor.command_seq = st.session.last_command;
          q.sensor.status = status;
          q.sensor.values = st.stats.last_values;
          q.sensor.applied = st.stats.last_torque;
          if (f.loss > 0.0 && uniform(st.rng) < f.loss) {
            ++st.stats.sensor_dropped;
          } else {
            double delay = f.latency_s;
            if (f.jitter_s > 0.0) delay += f.jitter_s * uniform(st.rng);
            const std::uint64_t due =
                q.sensor.t_sample_ns + static_cast<std::uint64_t>(std::llround(delay * 1e9));
            st.queue.emplace(due, std::move(q));
          }
        }
        // Everything due goes out, in order of due time.
        const std::uint64_t now = monotonic_ns();
        st.stats.sensor_sent +=
            static_cast<long>(std::distance(st.queue.begin(), st.queue.upper_bound(now)));
        publish();
        while (!st.queue.empty() && st.queue.begin()->first <= now) {
          send_sensor(*socket_, config_.key, st.queue.begin()->second, st);
          st.queue.erase(st.queue.begin());
        }
      }

      // 4. The plant runs while armed; disarmed the brake holds it.
      if (st.session.armed && !st.session.plant_fault) {
        try {
          rig_->advance_to(rig_->time() + Ts_);
        } catch (const std::exception& e) {
          plant_failed(e);
          rig_->write(st.zero, {});
        }
      }
      publish();
      clock_->wait_until(static_cast<double>(k + 1) * Ts_);
    }
  } catch (const std::exception& e) {
    publish();
    st.stats.fault = std::string("rig thread ended: ") + e.what();
    st.stats.dead = true;
    st.stats.armed = false;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  stats_ = st.stats;
}

}  // namespace flexlab
