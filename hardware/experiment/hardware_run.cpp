#include "hardware/experiment/hardware_run.h"

#include <Eigen/Dense>


namespace flexlab {

using nlohmann::json;

json rig_stats_json(const NetworkRigStats& s) {
  return {{"sensor_accepted", s.sensor_accepted}, {"lost", s.lost},
          {"refused_replay", s.refused_replay}, {"refused_window", s.refused_window},
          {"refused_mac", s.refused_mac},       {"refused_other", s.refused_other},
          {"repeats", s.repeats},
          {"commands_sent", s.commands_sent},   {"rig_status", s.rig_status},
          {"last_age_s", s.last_age},           {"armed", s.armed},
          {"estopped", s.estopped},             {"faulted", s.faulted},
          {"fault", s.fault}};
}

json timing_json(const TimingStats& t) {
  return {{"periods", t.periods},         {"wakeups", t.wakeups},         {"overruns", t.overruns},
          {"jitter_p50_s", t.jitter_p50},
          {"jitter_p99_s", t.jitter_p99}, {"jitter_max_s", t.jitter_max}, {"compute_p50_s", t.compute_p50},
          {"compute_p99_s", t.compute_p99}, {"compute_max_s", t.compute_max}};
}

NetworkRigConfig network_rig_config(const std::string& url, const SimRig& twin, double Ts, int stale_periods,
                                    int rig_watchdog_periods, const RigKey& key, bool insecure_no_key) {
  NetworkRigConfig nc;
  nc.url = url;
  nc.period = Ts;
  nc.stale_periods = stale_periods;
  nc.rig_watchdog_periods = rig_watchdog_periods;
  nc.expect_sensors = twin.measurement_labels();
  nc.torque_limit = twin.config().torque_limit;
  nc.key = key;
  nc.insecure_no_key = insecure_no_key;
  return nc;
}

ExperimentResult run_experiment_on_rig(const json& config, const std::string& config_dir,
                                       const HardwareRunOptions& o) {
  if (!o.arm) {
    throw std::invalid_argument("--arm: a hardware run moves the rig; arm it explicitly (--arm)");
  }
  const RealTimeSetup rt = apply_realtime(o.realtime);
  std::shared_ptr<NetworkRig> rig;
  auto clock = std::make_shared<RealTimeClock>();
  RunOptions ro;
  ro.only_run = o.run;
  ro.first_run_only = o.run.empty();
  ro.clock = clock;
  ro.make_rig = [&](const SimRig& twin, double Ts) {
    rig = std::make_shared<NetworkRig>(
        network_rig_config(o.url, twin, Ts, o.stale_periods, o.rig_watchdog_periods, o.key, o.insecure_no_key));
    return rig;
  };
  auto prepared = prepare_experiment(config, config_dir, ro);
  if (o.on_connected) o.on_connected(*rig);
  rig->arm();
  ExperimentResult r = run_prepared(*prepared);
  rig->disarm();
  // One more zero command so the rig sees the disarm at once, not at its watchdog.
  try {
    rig->write(Eigen::VectorXd::Zero(rig->num_actuators()), {});
  } catch (const std::exception&) {
  }
  json hw = {{"url", o.url},
             {"authenticated", !o.insecure_no_key},
             {"rig", rig_stats_json(rig->stats())},
             {"timing", timing_json(clock->timing())}};
  hw["realtime"] = {{"sched_fifo", rt.sched_fifo}, {"priority", rt.priority},
                    {"memory_locked", rt.memory_locked}, {"note", rt.note}};
  r.summary["hardware"] = hw;
  return r;
}

}  // namespace flexlab
