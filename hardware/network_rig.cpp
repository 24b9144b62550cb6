#include "hardware/network_rig.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

namespace flexlab {

using namespace rigproto;

namespace {

void require(bool ok, const std::string& field, const std::string& what) {
  if (!ok) throw std::invalid_argument("network_rig." + field + ": " + what);
}

std::string format_value(double v) {
  std::ostringstream o;
  o.precision(6);
  o << v;
  return o.str();
}

}  // namespace

NetworkRig::NetworkRig(NetworkRigConfig config)
    : config_(std::move(config)),
      address_(parse_udp_url(config_.url)),
      peer_(UdpSocket::resolve(address_.host, address_.port)),
      socket_("", 0),
      session_(random_nonce()),
      t_origin_ns_(monotonic_ns()) {
  require(std::isfinite(config_.period) && config_.period > 0 && config_.period <= 1.0, "period",
          "must be in (0, 1] s");
  require(config_.stale_periods >= 1 && config_.stale_periods <= 10000, "stale_periods", "must be 1 … 10000");
  require(config_.rig_watchdog_periods >= 1 && config_.rig_watchdog_periods <= kMaxWatchdogPeriods,
          "rig_watchdog_periods", "must be 1 … " + std::to_string(kMaxWatchdogPeriods));
  require(!is_insecure(config_.key) || config_.insecure_no_key, "key",
          "no key; give the rig's pre-shared key (--key-file), or insecure_no_key (--insecure-no-key) to "
          "connect without authentication");
  require(is_insecure(config_.key) || !config_.insecure_no_key, "key",
          "a key and insecure_no_key both given; choose one");
  require(std::isfinite(config_.connect_timeout) && config_.connect_timeout > 0, "connect_timeout",
          "must be > 0 s");
  for (int i = 0; i < config_.torque_limit.size(); ++i) {
    require(config_.torque_limit[i] > 0, "torque_limit[" + std::to_string(i) + "]", "must be > 0");
  }
  rx_.resize(kMaxDescriptionBytes + 1);
  tx_loop_.reserve(kMaxPacketBytes);
  if (config_.before_connect) config_.before_connect();
  handshake();
}

NetworkRig::~NetworkRig() {
  try {
    close();
  } catch (...) {
  }
}

void NetworkRig::handshake() {
  std::vector<std::uint8_t> hello;
  const std::uint64_t t_end = monotonic_ns() + static_cast<std::uint64_t>(config_.connect_timeout * 1e9);
  std::uint64_t next_hello = 0;
  Hello h{static_cast<std::uint32_t>(std::llround(config_.period * 1e9)),
          static_cast<std::uint16_t>(config_.rig_watchdog_periods),
          {}};
  bool busy = false, described = false;
  long refused_mac = 0;
  while (monotonic_ns() < t_end) {
    if (monotonic_ns() >= next_hello) {
      encode_hello(config_.key, {PacketType::kHello, 0, session_, ++tx_seq_, monotonic_ns()}, h, hello);
      socket_.send_to(peer_, hello);
      next_hello = monotonic_ns() + 100'000'000;
    }
    const std::size_t n = socket_.receive(rx_, 0.01);
    if (n == 0) continue;
    const Frame f = decode_frame(config_.key, {rx_.data(), n});
    if (f.error == DecodeError::kMac) ++refused_mac;
    if (f.error != DecodeError::kNone || host_nonce(f.header.session) != host_nonce(session_)) {
      continue;  // sensor packets of an earlier session, noise, forgeries
    }
    if (f.header.type == PacketType::kChallenge && rig_nonce(f.header.session) == 0) {
      Challenge c;
      if (decode_challenge(f, c) != DecodeError::kNone) continue;
      if (c.refusal == Refusal::kWatchdog) {
        throw std::invalid_argument("network_rig.rig_watchdog_periods: the rig at " + config_.url + " refuses " +
                                    std::to_string(config_.rig_watchdog_periods) + " periods");
      }
      busy = c.refusal == Refusal::kBusy;
      if (busy) continue;  // the next HELLO in 100 ms asks again
      h.cookie = c.cookie;
      next_hello = 0;  // at once, with the cookie
      continue;
    }
    if (f.header.type != PacketType::kDescription || rig_nonce(f.header.session) == 0) continue;
    if (decode_description(f, description_) != DecodeError::kNone) {
      throw std::runtime_error("rig " + config_.url + ": its description is malformed");
    }
    session_ = f.header.session;
    rig_id_ = f.header.rig_id;
    last_seq_ = f.header.seq;  // one sequence per sender and session, over every type
    described = true;
    break;
  }
  {
    std::lock_guard lock(stats_mutex_);
    stats_.refused_mac += refused_mac;
  }
  if (!described && busy) {
    throw std::runtime_error("rig " + config_.url + ": busy: its session belongs to another host (a rig serves one "
                             "host at a time, until that host closes or falls silent)");
  }
  if (!described) {
    throw std::runtime_error("rig " + config_.url + ": no answer to HELLO within " +
                             format_value(config_.connect_timeout) +
                             " s (is the rig, or flexlab-rig, running there, with this key? a rig answers nothing "
                             "that fails its MAC)");
  }
  const int na = static_cast<int>(description_.actuators.size());
  const int ns = static_cast<int>(description_.sensors.size());
  if (na < 1 || ns < 1) throw std::runtime_error("rig " + config_.url + ": describes no sensors or no actuators");
  std::set<std::string> seen;
  for (const Channel& c : description_.sensors) {
    if (c.name.empty() || !seen.insert(c.name).second) {
      throw std::runtime_error("rig " + config_.url + ": sensor names must be unique and non-empty");
    }
    labels_.push_back(c.name);
  }
  if (!config_.expect_sensors.empty() && config_.expect_sensors != labels_) {
    std::string have, want;
    for (const auto& l : labels_) have += (have.empty() ? "" : ", ") + l;
    for (const auto& l : config_.expect_sensors) want += (want.empty() ? "" : ", ") + l;
    throw std::invalid_argument("network_rig.expect_sensors: the rig measures [" + have +
                                "] but the controller needs [" + want + "]");
  }
  if (config_.torque_limit.size() != 0 && config_.torque_limit.size() != na) {
    throw std::invalid_argument("network_rig.torque_limit: " + std::to_string(config_.torque_limit.size()) +
                                " values for a rig with " + std::to_string(na) + " actuators");
  }
  limit_.resize(na);
  for (int i = 0; i < na; ++i) {
    const Channel& a = description_.actuators[i];
    double lim = std::min(std::abs(a.min), std::abs(a.max));
    if (!std::isfinite(lim) || lim <= 0) lim = INFINITY;
    if (config_.torque_limit.size() != 0) lim = std::min(lim, config_.torque_limit[i]);
    limit_[i] = lim;
  }
  zero_ = Eigen::VectorXd::Zero(na);
  applied_ = zero_;
  y_ = Eigen::VectorXd::Zero(ns);
  sample_.y = y_;
  packet_.values.reserve(ns);
  packet_.applied.reserve(na);
  command_.torque.reserve(na);
  last_rx_ns_ = monotonic_ns();  // the description counts as the rig's first sign of life
}

double NetworkRig::time() const { return static_cast<double>(monotonic_ns() - t_origin_ns_) * 1e-9; }

void NetworkRig::receive_all() {
  const int ns = static_cast<int>(description_.sensors.size());
  const int na = static_cast<int>(description_.actuators.size());
  long accepted = 0, lost = 0, replay = 0, window = 0, mac = 0, other = 0;
  bool fresh = false;
  for (;;) {
    const std::size_t n = socket_.receive(rx_, 0.0);
    if (n == 0) break;
    const Frame f = decode_frame(config_.key, {rx_.data(), n});
    if (f.error == DecodeError::kMac) {
      ++mac;
      continue;
    }
    if (f.error != DecodeError::kNone || f.header.rig_id != rig_id_ || f.header.session != session_ ||
        f.header.type != PacketType::kSensor) {
      // (a DESCRIPTION the rig sent again, or a CHALLENGE, of this handshake: not an error)
      const bool handshake = f.error == DecodeError::kNone && host_nonce(f.header.session) == host_nonce(session_) &&
                             (f.header.type == PacketType::kDescription || f.header.type == PacketType::kChallenge);
      if (!handshake) ++other;
      continue;
    }
    if (f.header.seq <= last_seq_) {
      ++replay;
      continue;
    }
    if (!seq_fresh(f.header.seq, last_seq_)) {
      ++window;
      continue;
    }
    if (decode_sensor(f, ns, na, packet_) != DecodeError::kNone) {
      ++other;
      continue;
    }
    lost += f.header.seq - last_seq_ - 1;
    last_seq_ = f.header.seq;
    ++accepted;
    fresh = true;
    for (int i = 0; i < ns; ++i) y_[i] = packet_.values[i];
    last_rx_ns_ = monotonic_ns();
  }
  const double age = static_cast<double>(monotonic_ns() - last_rx_ns_) * 1e-9;
  std::lock_guard lock(stats_mutex_);
  stats_.sensor_accepted += accepted;
  stats_.lost += lost;
  stats_.refused_replay += replay;
  stats_.refused_window += window;
  stats_.refused_mac += mac;
  stats_.refused_other += other;
  if (!fresh) ++stats_.repeats;
  if (fresh) stats_.rig_status = packet_.status;
  if (fresh) have_packet_ = true;
  stats_.last_age = age;
}

void NetworkRig::fault(const std::string& why) {
  armed_ = false;
  faulted_ = true;
  try {
    send_command(estop_ ? std::uint32_t{kCommandEstop} : 0u, zero_);
  } catch (...) {
  }
  applied_ = zero_;
  {
    std::lock_guard lock(stats_mutex_);
    if (stats_.fault.empty()) stats_.fault = why;
  }
  throw RigFault(why);
}

const Measurement& NetworkRig::read() {
  if (closed_) throw RigFault("rig: session closed");
  if (estop_) fault("rig: e-stop");
  if (faulted_) {
    std::lock_guard lock(stats_mutex_);
    throw RigFault(stats_.fault);
  }
  receive_all();
  // Nothing is returned before the rig's first sensor packet (zeros would be taken
  // for a measurement): wait for it up to the watchdog's time.
  const std::uint64_t first_deadline = monotonic_ns() + static_cast<std::uint64_t>(config_.stale_periods * config_.period * 1e9);
  while (!have_packet_ && monotonic_ns() < first_deadline) {
    socket_.wait_readable(config_.period);
    receive_all();
  }
  if (!have_packet_) fault("rig.watchdog: no sensor packet within " + std::to_string(config_.stale_periods) + " periods of connecting");
  const double age = static_cast<double>(monotonic_ns() - last_rx_ns_) * 1e-9;
  if (age > config_.stale_periods * config_.period) {
    fault("rig.watchdog: no valid sensor packet for " + format_value(age * 1e3) + " ms (limit " +
          std::to_string(config_.stale_periods) + " periods of " + format_value(config_.period * 1e3) +
          " ms): commands zeroed");
  }
  if (have_packet_) {
    const std::uint32_t st = packet_.status;
    if (armed_ && (st & kStatusEstop)) fault("rig: the rig reports its e-stop latched");
    if (armed_ && (st & kStatusWatchdog)) fault("rig: the rig's command watchdog tripped (it got no command in time)");
    if (armed_ && (st & kStatusFault)) fault("rig: the rig reports a fault");
    for (int i = 0; i < y_.size(); ++i) {
      const Channel& c = description_.sensors[i];
      if (!(y_[i] >= c.min && y_[i] <= c.max)) {
        fault("rig.limits: " + c.name + " = " + format_value(y_[i]) + " " + c.unit + " outside [" +
              format_value(c.min) + ", " + format_value(c.max) + "]");
      }
    }
  }
  sample_.t = time();
  sample_.y = y_;  // sized at the handshake: no allocation
  return sample_;
}

void NetworkRig::write(const Eigen::VectorXd& torque, const std::vector<NodalLoad>&) {
  if (torque.size() != zero_.size()) {
    throw std::invalid_argument("network_rig.write: " + std::to_string(torque.size()) + " torques for " +
                                std::to_string(zero_.size()) + " actuators");
  }
  if (estop_ || faulted_ || !armed_) {
    applied_ = zero_;
    send_command(estop_ ? std::uint32_t{kCommandEstop} : 0u, zero_);
    return;
  }
  for (int i = 0; i < torque.size(); ++i) {
    if (!std::isfinite(torque[i])) fault("rig: non-finite torque command");
    applied_[i] = std::clamp(torque[i], -limit_[i], limit_[i]);
  }
  send_command(kCommandArm, applied_);
}

void NetworkRig::send_command(std::uint32_t flags, const Eigen::VectorXd& torque) {
  if (closed_) return;
  command_.flags = flags;
  command_.torque.assign(torque.data(), torque.data() + torque.size());  // keeps its capacity
  encode_command(config_.key, {PacketType::kCommand, rig_id_, session_, ++tx_seq_, monotonic_ns()}, command_,
                 tx_loop_);
  socket_.send_to(peer_, tx_loop_);
  std::lock_guard lock(stats_mutex_);
  ++stats_.commands_sent;
}

void NetworkRig::arm() {
  if (estop_ || faulted_) {
    throw std::invalid_argument("rig.arm: the rig is " + std::string(estop_ ? "e-stopped" : "faulted") +
                                "; clear it first");
  }
  armed_ = true;
}

void NetworkRig::disarm() { armed_ = false; }

void NetworkRig::estop() {
  estop_ = true;
  armed_ = false;
  // From the calling thread at once, on its own buffer; twice, in case one is lost.
  std::vector<std::uint8_t> tx;
  Command c{kCommandEstop, std::vector<double>(zero_.size(), 0.0)};
  for (int i = 0; i < 2; ++i) {
    encode_command(config_.key, {PacketType::kCommand, rig_id_, session_, ++tx_seq_, monotonic_ns()}, c, tx);
    socket_.send_to(peer_, tx);
  }
}

void NetworkRig::clear() {
  if (closed_) return;
  estop_ = false;
  faulted_ = false;
  armed_ = false;
  std::vector<std::uint8_t> tx;
  Command c{kCommandClear, std::vector<double>(zero_.size(), 0.0)};
  encode_command(config_.key, {PacketType::kCommand, rig_id_, session_, ++tx_seq_, monotonic_ns()}, c, tx);
  socket_.send_to(peer_, tx);
  std::lock_guard lock(stats_mutex_);
  stats_.fault.clear();
}

void NetworkRig::close() {
  if (closed_.exchange(true)) return;
  armed_ = false;
  std::vector<std::uint8_t> tx;
  Command c{kCommandClose | (estop_ ? std::uint32_t{kCommandEstop} : 0u), std::vector<double>(zero_.size(), 0.0)};
  for (int i = 0; i < 2; ++i) {  // in case one is lost (the second is refused as no session: harmless)
    encode_command(config_.key, {PacketType::kCommand, rig_id_, session_, ++tx_seq_, monotonic_ns()}, c, tx);
    socket_.send_to(peer_, tx);
  }
}

NetworkRigStats NetworkRig::stats() const {
  std::lock_guard lock(stats_mutex_);
  NetworkRigStats s = stats_;
  s.armed = armed_;
  s.estopped = estop_;
  s.faulted = faulted_;
  return s;
}

}  // namespace flexlab
