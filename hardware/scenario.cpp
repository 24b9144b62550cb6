#include "hardware/scenario.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <initializer_list>
#include <stdexcept>

#include "model/json_fields.h"

namespace flexlab {

using nlohmann::json;

namespace {

[[noreturn]] void field_error(const std::string& path, const std::string& what) {
  throw std::invalid_argument(path + ": " + what);
}

std::string idx(const std::string& path, std::size_t i) {
  return path + "[" + std::to_string(i) + "]";
}

// ---- sampling -------------------------------------------------------------

double tolerance(double tau, double edge, double Ts) {
  return std::max(1e-9 * Ts, 16.0 * DBL_EPSILON * std::max(std::abs(tau), std::abs(edge)));
}

bool at_or_after(double tau, double edge, double Ts) {
  return tau >= edge - tolerance(tau, edge, Ts);
}

// ---- value checks ---------------------------------------------------------

void check_vector(const Eigen::VectorXd& v, const std::string& path) {
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    json_check_finite(v[i], idx(path, static_cast<std::size_t>(i)));
  }
}

void check_size(const Eigen::VectorXd& v, Eigen::Index n, const std::string& path,
                const std::string& what) {
  if (v.size() != n) {
    field_error(path, "has " + std::to_string(v.size()) + " entries, expected " +
                          std::to_string(n) + " (" + what + ")");
  }
}

// ---- JSON reading ---------------------------------------------------------

Eigen::VectorXd to_vector(const json& j, const std::string& path) {
  if (j.is_number()) return Eigen::VectorXd::Constant(1, json_to_number(j, path));
  if (!j.is_array()) {
    field_error(path, std::string("must be an array of numbers, got ") + j.type_name());
  }
  Eigen::VectorXd v(static_cast<Eigen::Index>(j.size()));
  for (std::size_t i = 0; i < j.size(); ++i) v[static_cast<Eigen::Index>(i)] = json_to_number(j[i], idx(path, i));
  return v;
}

Eigen::Vector3d to_vector3(const json& j, const std::string& path) {
  const Eigen::VectorXd v = to_vector(j, path);
  if (v.size() != 3) {
    field_error(path, "must have 3 entries (x, y, z), got " + std::to_string(v.size()));
  }
  return v;
}

const json& array_member(const json& j, const char* key, const std::string& path) {
  const json& a = *json_member(j, key);
  if (!a.is_array()) field_error(path + "." + key, std::string("must be an array, got ") + a.type_name());
  return a;
}

json to_json_vector(const Eigen::VectorXd& v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

}  // namespace

// ---- validation -----------------------------------------------------------

void validate(const Scenario& s) {
  const std::string root = "scenario";
  json_check_positive(s.duration, root + ".duration");
  json_check_positive(s.Ts, root + ".Ts");
  if (!(s.Ts >= kMinTs && s.Ts <= kMaxTs)) {
    field_error(root + ".Ts", "expected " + json_number_text(kMinTs) + " … " + json_number_text(kMaxTs) + " s, got " +
                                  json_number_text(s.Ts));
  }
  if (s.duration / s.Ts > kMaxScenarioSamples) {
    field_error(root + ".duration", "duration / Ts = " + json_number_text(s.duration / s.Ts) +
                                        " samples exceeds the limit of " +
                                        json_number_text(kMaxScenarioSamples));
  }

  // Reference.
  if (s.trajectory) {
    if (s.reference_initial.size() != 0 || !s.reference.empty()) {
      field_error(root + ".reference", "a scenario with a trajectory has no reference changes");
    }
    validate(*s.trajectory, root + ".trajectory");
  }
  check_vector(s.reference_initial, root + ".reference.initial");
  const Eigen::Index nr = s.reference_initial.size() != 0 || s.reference.empty()
                              ? s.reference_initial.size()
                              : s.reference.front().value.size();
  for (std::size_t i = 0; i < s.reference.size(); ++i) {
    const ReferenceChange& c = s.reference[i];
    const std::string p = idx(root + ".reference.changes", i);
    json_check_non_negative(c.t, p + ".t");
    json_check_non_negative(c.ramp, p + ".ramp");
    check_vector(c.value, p + ".value");
    if (c.value.size() == 0) field_error(p + ".value", "must not be empty");
    check_size(c.value, nr, p + ".value",
               s.reference_initial.size() != 0 ? "the size of reference.initial"
                                               : "the size of reference.changes[0].value");
    if (i > 0) {
      const ReferenceChange& prev = s.reference[i - 1];
      if (c.t <= prev.t) {
        field_error(p + ".t", "must be > reference.changes[" + std::to_string(i - 1) +
                                  "].t = " + json_number_text(prev.t) + ", got " + json_number_text(c.t));
      }
      if (c.t < prev.t + prev.ramp) {
        field_error(p + ".t", "must be >= the end of the previous ramp (" +
                                  json_number_text(prev.t + prev.ramp) + "), got " + json_number_text(c.t));
      }
    }
  }

  // Torque pulses: all the same size (the Loop checks it against the actuators).
  for (std::size_t i = 0; i < s.torque_pulses.size(); ++i) {
    const TorquePulse& p = s.torque_pulses[i];
    const std::string path = idx(root + ".torque_pulses", i);
    json_check_non_negative(p.t_start, path + ".t_start");
    json_check_positive(p.duration, path + ".duration");
    if (p.torque.size() == 0) field_error(path + ".torque", "must not be empty");
    check_vector(p.torque, path + ".torque");
    check_size(p.torque, s.torque_pulses.front().torque.size(), path + ".torque",
               "the size of torque_pulses[0].torque");
  }

  for (std::size_t i = 0; i < s.measurement_pulses.size(); ++i) {
    const MeasurementPulse& p = s.measurement_pulses[i];
    const std::string path = idx(root + ".measurement_pulses", i);
    json_check_non_negative(p.t_start, path + ".t_start");
    json_check_positive(p.duration, path + ".duration");
    json_check_finite(p.value, path + ".value");
    if (p.measurement.empty()) field_error(path + ".measurement", "must name a measurement (\"q\", \"u19\" …)");
  }

  for (std::size_t i = 0; i < s.load_pulses.size(); ++i) {
    const LoadPulse& p = s.load_pulses[i];
    const std::string path = idx(root + ".load_pulses", i);
    json_check_non_negative(p.t_start, path + ".t_start");
    json_check_positive(p.duration, path + ".duration");
    if (p.load.node < 1) {
      field_error(path + ".node", "must be a node number >= 1, got " + std::to_string(p.load.node));
    }
    check_vector(p.load.force, path + ".force");
    check_vector(p.load.moment, path + ".moment");
  }
}

// ---- sampling -------------------------------------------------------------

long sample_count(const Scenario& s) {
  const double r = s.duration / s.Ts;
  const double tol = std::max(1e-9, 16.0 * DBL_EPSILON * r);
  return static_cast<long>(std::ceil(r - tol));
}

bool pulse_active(double t_start, double duration, double tau, double Ts) {
  return at_or_after(tau, t_start, Ts) && !at_or_after(tau, t_start + duration, Ts);
}

int reference_size(const Scenario& s) {
  if (s.trajectory) return kPlanarReferenceSize;
  if (s.reference_initial.size() != 0) return static_cast<int>(s.reference_initial.size());
  return s.reference.empty() ? 0 : static_cast<int>(s.reference.front().value.size());
}

void reference_at(const Scenario& s, double tau, Eigen::VectorXd& r) {
  if (s.trajectory) {
    planar_reference_at(*s.trajectory, tau, r);
    return;
  }
  if (s.reference_initial.size() != 0) {
    r = s.reference_initial;
  } else {
    r.setZero(reference_size(s));
  }
  for (const ReferenceChange& c : s.reference) {
    if (!at_or_after(tau, c.t, s.Ts)) break;
    if (c.ramp > 0.0 && !at_or_after(tau, c.t + c.ramp, s.Ts)) {
      const double frac = std::clamp((tau - c.t) / c.ramp, 0.0, 1.0);
      r += frac * (c.value - r);
    } else {
      r = c.value;
    }
  }
}

Eigen::VectorXd reference_at(const Scenario& s, double tau) {
  Eigen::VectorXd r;
  reference_at(s, tau, r);
  return r;
}

void disturbance_torque_at(const Scenario& s, double tau, int num_actuators, Eigen::VectorXd& d) {
  d.setZero(num_actuators);
  for (std::size_t i = 0; i < s.torque_pulses.size(); ++i) {
    const TorquePulse& p = s.torque_pulses[i];
    if (p.torque.size() != num_actuators) {
      field_error(idx("scenario.torque_pulses", i) + ".torque",
                  "has " + std::to_string(p.torque.size()) + " entries, the rig has " +
                      std::to_string(num_actuators) + " actuators");
    }
    if (pulse_active(p.t_start, p.duration, tau, s.Ts)) d += p.torque;
  }
}

Eigen::VectorXd disturbance_torque_at(const Scenario& s, double tau, int num_actuators) {
  Eigen::VectorXd d;
  disturbance_torque_at(s, tau, num_actuators, d);
  return d;
}

void loads_at(const Scenario& s, double tau, std::vector<NodalLoad>& out) {
  out.clear();
  for (const LoadPulse& p : s.load_pulses) {
    if (!pulse_active(p.t_start, p.duration, tau, s.Ts)) continue;
    auto it = std::find_if(out.begin(), out.end(),
                           [&](const NodalLoad& l) { return l.node == p.load.node; });
    if (it == out.end()) {
      out.push_back(p.load);
    } else {
      it->force += p.load.force;
      it->moment += p.load.moment;
    }
  }
}

std::vector<NodalLoad> loads_at(const Scenario& s, double tau) {
  std::vector<NodalLoad> out;
  loads_at(s, tau, out);
  return out;
}

// ---- JSON -----------------------------------------------------------------

Scenario scenario_from_json(const json& j) {
  const std::string root = "scenario";
  json_check_keys(j, root,
               {"name", "description", "duration", "Ts", "reference", "trajectory", "torque_pulses",
                "load_pulses", "measurement_pulses"});
  Scenario s;
  if (const json* n = json_member(j, "name")) {
    if (!n->is_string()) field_error(root + ".name", std::string("must be a string, got ") + n->type_name());
    s.name = n->get<std::string>();
  }
  if (const json* d = json_member(j, "description")) {
    if (!d->is_string()) field_error(root + ".description", std::string("must be a string, got ") + d->type_name());
    s.description = d->get<std::string>();
  }
  s.duration = json_to_number(json_require(j, "duration", root), root + ".duration");
  s.Ts = json_to_number(json_require(j, "Ts", root), root + ".Ts");

  if (const json* ref = json_member(j, "reference")) {
    const std::string rp = root + ".reference";
    json_check_keys(*ref, rp, {"initial", "changes"});
    if (const json* init = json_member(*ref, "initial")) s.reference_initial = to_vector(*init, rp + ".initial");
    if (json_member(*ref, "changes")) {
      const json& a = array_member(*ref, "changes", rp);
      for (std::size_t i = 0; i < a.size(); ++i) {
        const std::string p = idx(rp + ".changes", i);
        json_check_keys(a[i], p, {"t", "value", "ramp"});
        ReferenceChange c;
        c.t = json_to_number(json_require(a[i], "t", p), p + ".t");
        c.value = to_vector(json_require(a[i], "value", p), p + ".value");
        c.ramp = json_number_or(a[i], "ramp", p, 0.0);
        s.reference.push_back(std::move(c));
      }
    }
  }

  if (const json* tr = json_member(j, "trajectory")) {
    s.trajectory = planar_trajectory_from_json(*tr, root + ".trajectory");
  }

  if (json_member(j, "torque_pulses")) {
    const json& a = array_member(j, "torque_pulses", root);
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::string p = idx(root + ".torque_pulses", i);
      json_check_keys(a[i], p, {"t_start", "duration", "torque"});
      TorquePulse tp;
      tp.t_start = json_to_number(json_require(a[i], "t_start", p), p + ".t_start");
      tp.duration = json_to_number(json_require(a[i], "duration", p), p + ".duration");
      tp.torque = to_vector(json_require(a[i], "torque", p), p + ".torque");
      s.torque_pulses.push_back(std::move(tp));
    }
  }

  if (json_member(j, "load_pulses")) {
    const json& a = array_member(j, "load_pulses", root);
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::string p = idx(root + ".load_pulses", i);
      json_check_keys(a[i], p, {"t_start", "duration", "node", "force", "moment"});
      LoadPulse lp;
      lp.t_start = json_to_number(json_require(a[i], "t_start", p), p + ".t_start");
      lp.duration = json_to_number(json_require(a[i], "duration", p), p + ".duration");
      const json& node = json_require(a[i], "node", p);
      if (!node.is_number_integer()) {
        field_error(p + ".node", std::string("must be an integer node number, got ") +
                                     (node.is_number() ? "a fractional number" : node.type_name()));
      }
      const long long n = node.get<long long>();
      if (n < 1 || n > 1000000) field_error(p + ".node", "must be in [1, 1000000], got " + std::to_string(n));
      lp.load.node = static_cast<int>(n);
      if (const json* f = json_member(a[i], "force")) lp.load.force = to_vector3(*f, p + ".force");
      if (const json* m = json_member(a[i], "moment")) lp.load.moment = to_vector3(*m, p + ".moment");
      if (!json_member(a[i], "force") && !json_member(a[i], "moment")) {
        field_error(p, "needs a \"force\" or a \"moment\"");
      }
      s.load_pulses.push_back(std::move(lp));
    }
  }

  if (json_member(j, "measurement_pulses")) {
    const json& a = array_member(j, "measurement_pulses", root);
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::string p = idx(root + ".measurement_pulses", i);
      json_check_keys(a[i], p, {"t_start", "duration", "measurement", "value"});
      MeasurementPulse mp;
      mp.t_start = json_to_number(json_require(a[i], "t_start", p), p + ".t_start");
      mp.duration = json_to_number(json_require(a[i], "duration", p), p + ".duration");
      const json& label = json_require(a[i], "measurement", p);
      if (!label.is_string()) field_error(p + ".measurement", std::string("must be a string, got ") + label.type_name());
      mp.measurement = label.get<std::string>();
      mp.value = json_to_number(json_require(a[i], "value", p), p + ".value");
      s.measurement_pulses.push_back(std::move(mp));
    }
  }

  validate(s);
  return s;
}

json scenario_to_json(const Scenario& s) {
  json j;
  if (!s.name.empty()) j["name"] = s.name;
  if (!s.description.empty()) j["description"] = s.description;
  j["duration"] = s.duration;
  j["Ts"] = s.Ts;
  if (s.reference_initial.size() != 0 || !s.reference.empty()) {
    json ref = json::object();
    if (s.reference_initial.size() != 0) ref["initial"] = to_json_vector(s.reference_initial);
    json changes = json::array();
    for (const ReferenceChange& c : s.reference) {
      json e = {{"t", c.t}, {"value", to_json_vector(c.value)}};
      if (c.ramp != 0.0) e["ramp"] = c.ramp;
      changes.push_back(std::move(e));
    }
    ref["changes"] = std::move(changes);
    j["reference"] = std::move(ref);
  }
  if (s.trajectory) j["trajectory"] = planar_trajectory_to_json(*s.trajectory);
  json tps = json::array();
  for (const TorquePulse& p : s.torque_pulses) {
    tps.push_back({{"t_start", p.t_start}, {"duration", p.duration},
                   {"torque", to_json_vector(p.torque)}});
  }
  j["torque_pulses"] = std::move(tps);
  json lps = json::array();
  for (const LoadPulse& p : s.load_pulses) {
    lps.push_back({{"t_start", p.t_start},
                   {"duration", p.duration},
                   {"node", p.load.node},
                   {"force", to_json_vector(p.load.force)},
                   {"moment", to_json_vector(p.load.moment)}});
  }
  j["load_pulses"] = std::move(lps);
  if (!s.measurement_pulses.empty()) {
    json mps = json::array();
    for (const MeasurementPulse& p : s.measurement_pulses) {
      mps.push_back({{"t_start", p.t_start}, {"duration", p.duration}, {"measurement", p.measurement},
                     {"value", p.value}});
    }
    j["measurement_pulses"] = std::move(mps);
  }
  return j;
}

std::vector<int> measurement_pulse_indices(const Scenario& s, const std::vector<std::string>& labels) {
  std::vector<int> index;
  for (std::size_t i = 0; i < s.measurement_pulses.size(); ++i) {
    const auto it = std::find(labels.begin(), labels.end(), s.measurement_pulses[i].measurement);
    if (it == labels.end()) {
      std::string known;
      for (const std::string& l : labels) known += (known.empty() ? "" : ", ") + l;
      field_error(idx("scenario.measurement_pulses", i) + ".measurement",
                  "\"" + s.measurement_pulses[i].measurement + "\" is not measured by the rig (it measures " +
                      known + ")");
    }
    index.push_back(static_cast<int>(it - labels.begin()));
  }
  return index;
}

void add_measurement_pulses(const Scenario& s, double tau, const std::vector<int>& index, Eigen::VectorXd& y) {
  for (std::size_t i = 0; i < s.measurement_pulses.size() && i < index.size(); ++i) {
    const MeasurementPulse& p = s.measurement_pulses[i];
    if (pulse_active(p.t_start, p.duration, tau, s.Ts)) y(index[i]) += p.value;
  }
}

}  // namespace flexlab
