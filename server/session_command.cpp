#include "server/session_command.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "model/field_error.h"

namespace flexlab {

namespace {

using nlohmann::json;

// Replaces every byte that is not part of a well-formed UTF-8 sequence by '?', so
// an error can always be written as JSON (nlohmann's dump() throws on bad UTF-8).
// Well-formed text is returned unchanged.
std::string valid_utf8(std::string s) {
  const auto* b = reinterpret_cast<const unsigned char*>(s.data());
  const std::size_t n = s.size();
  std::size_t i = 0;
  while (i < n) {
    const unsigned c = b[i];
    std::size_t len = 0;
    unsigned lo = 0x80, hi = 0xBF;  // allowed range of the second byte
    if (c < 0x80) {
      len = 1;
    } else if (c >= 0xC2 && c <= 0xDF) {
      len = 2;
    } else if (c >= 0xE0 && c <= 0xEF) {
      len = 3;
      if (c == 0xE0) lo = 0xA0;  // no overlong forms
      if (c == 0xED) hi = 0x9F;  // no surrogates
    } else if (c >= 0xF0 && c <= 0xF4) {
      len = 4;
      if (c == 0xF0) lo = 0x90;
      if (c == 0xF4) hi = 0x8F;  // ≤ U+10FFFF
    }
    bool ok = len > 0 && i + len <= n;
    for (std::size_t k = 1; ok && k < len; ++k) {
      const unsigned d = b[i + k];
      ok = k == 1 ? (d >= lo && d <= hi) : (d >= 0x80 && d <= 0xBF);
    }
    if (ok) {
      i += len;
    } else {
      s[i] = '?';
      ++i;
    }
  }
  return s;
}

// At most `max` bytes of well-formed UTF-8 text, cut at a character boundary.
std::string clip(const std::string& s, std::size_t max) {
  if (s.size() <= max) return s;
  std::size_t end = max;
  while (end > 0 && (static_cast<unsigned char>(s[end]) & 0xC0) == 0x80) --end;
  return s.substr(0, end) + "…";
}

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

[[noreturn]] void fail(const std::optional<long long>& id, const std::string& field, const std::string& detail) {
  throw CommandError{valid_utf8(field), valid_utf8(detail), id};
}

// The commands, in the order of session_command.h, with the fields each takes
// besides "id" and "cmd".
struct CommandSpec {
  const char* name;
  std::vector<const char*> fields;
};
const std::vector<CommandSpec>& command_specs() {
  static const std::vector<CommandSpec> specs = {
      {"set_controller", {"spec", "patch"}},
      {"set_reference", {"value", "ramp"}},
      {"apply_force", {"node", "force", "moment", "duration"}},
      {"spring_pull", {"node", "target", "stiffness", "damping"}},
      {"release", {}},
      {"set_plant", {"overrides"}},
      {"preset", {"name", "run"}},
      {"pause", {}},
      {"resume", {}},
      {"reset", {}},
      {"step", {"count"}},
      {"speed", {"value"}},
      {"display", {"rate"}},
      {"subscribe", {"columns", "precision"}},
      {"arm", {}},
      {"disarm", {}},
      {"estop", {}},
      {"clear_fault", {}},
      {"lab", {"name"}},
  };
  return specs;
}

// The overrides a live plant may change (mechanism_overrides_from_json reads
// these and elements_per_beam, which a running session refuses).
const char* const kPlantOverrides[] = {"E_scale", "rho_scale", "length_scale", "zero_gravity", "zero_damping",
                                       "damping_scale", "rayleigh_alpha", "rayleigh_beta"};

// Reads the fields of one command object; every error carries the command's id.
class Reader {
 public:
  Reader(const json& obj, std::optional<long long> id) : obj_(obj), id_(id) {}

  [[noreturn]] void fail(const std::string& field, const std::string& detail) const {
    flexlab::fail(id_, field, detail);
  }

  const json* find(const char* key) const {
    auto it = obj_.find(key);
    return it == obj_.end() ? nullptr : &*it;
  }
  const json& require(const char* key) const {
    const json* v = find(key);
    if (!v) fail(key, "missing");
    return *v;
  }

  double number(const json& v, const std::string& field, double min, double max, bool open_min = false) const {
    if (!v.is_number()) fail(field, std::string("expected a number, got ") + v.type_name());
    const double x = v.get<double>();
    if (!std::isfinite(x)) fail(field, "must be finite");
    if (x < min || (open_min && x <= min) || x > max) {
      fail(field, std::string("must be in ") + (open_min ? "(" : "[") + num(min) + ", " + num(max) + "], got " +
                      num(x));
    }
    return x;
  }
  double number(const char* key, double fallback, double min, double max, bool open_min = false) const {
    const json* v = find(key);
    return v ? number(*v, key, min, max, open_min) : fallback;
  }
  double required_number(const char* key, double min, double max, bool open_min = false) const {
    return number(require(key), key, min, max, open_min);
  }

  long long integer(const json& v, const std::string& field, long long min, long long max) const {
    return integer_value(v, field, min, max, id_);
  }
  static long long integer_value(const json& v, const std::string& field, long long min, long long max,
                                 const std::optional<long long>& id) {
    const std::string range = "must be in [" + std::to_string(min) + ", " + std::to_string(max) + "], got ";
    if (!v.is_number()) flexlab::fail(id, field, std::string("expected an integer, got ") + v.type_name());
    if (v.is_number_unsigned()) {
      const std::uint64_t u = v.get<std::uint64_t>();
      if (max < 0 || u > static_cast<std::uint64_t>(max) || (min > 0 && u < static_cast<std::uint64_t>(min))) {
        flexlab::fail(id, field, range + std::to_string(u));
      }
      return static_cast<long long>(u);
    }
    if (v.is_number_integer()) {
      const std::int64_t i = v.get<std::int64_t>();
      if (i < min || i > max) flexlab::fail(id, field, range + std::to_string(i));
      return i;
    }
    const double d = v.get<double>();
    if (!std::isfinite(d)) flexlab::fail(id, field, "must be finite");
    if (d != std::trunc(d)) flexlab::fail(id, field, "expected an integer, got " + num(d));
    // ±2^63 bound the doubles that convert to long long without overflow.
    constexpr double two63 = 9223372036854775808.0;
    if (d < -two63 || d >= two63 || d < static_cast<double>(min) || d > static_cast<double>(max)) {
      flexlab::fail(id, field, range + num(d));
    }
    const auto i = static_cast<long long>(d);
    if (i < min || i > max) flexlab::fail(id, field, range + num(d));
    return i;
  }

  Eigen::Vector3d vector3(const char* key, double bound) const {
    const json& a = require(key);
    if (!a.is_array() || a.size() != 3) {
      fail(key, std::string("expected an array of 3 numbers, got ") +
                    (a.is_array() ? std::to_string(a.size()) + " entries" : a.type_name()));
    }
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) {
      v[i] = number(a[static_cast<std::size_t>(i)], std::string(key) + "[" + std::to_string(i) + "]", -bound, bound);
    }
    return v;
  }

  int node(const CommandLimits& limits) const {
    const json& v = require("node");
    if (limits.num_nodes < 1) fail("node", "this session has no nodes");
    return static_cast<int>(integer(v, "node", 1, limits.num_nodes));
  }

  // [A-Za-z0-9_-]{1,64}
  std::string name(const json& v, const char* key) const {
    if (!v.is_string()) fail(key, std::string("expected a string, got ") + v.type_name());
    const std::string& s = v.get_ref<const std::string&>();
    if (s.empty() || s.size() > 64) fail(key, "expected 1 to 64 letters, digits, '_' or '-'");
    for (const char c : s) {
      // Run labels may hold '+' and '.' too (variants such as "E+30_nonlinear").
      const bool label = std::string_view(key) == "run";
      const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
                      c == '-' || (label && (c == '+' || c == '.'));
      if (!ok) fail(key, "expected only letters, digits, '_' or '-', got '" + clip(s, 64) + "'");
    }
    return s;
  }

 private:
  const json& obj_;
  std::optional<long long> id_;
};

SetControllerCommand parse_set_controller(const Reader& r) {
  const json* spec = r.find("spec");
  const json* patch = r.find("patch");
  if (spec && patch) r.fail("patch", "give either spec or patch, not both");
  if (!spec && !patch) r.fail("spec", "missing (give spec or patch)");
  SetControllerCommand c;
  if (spec) {
    if (!spec->is_object()) r.fail("spec", std::string("expected an object, got ") + spec->type_name());
    auto t = spec->find("type");
    if (t == spec->end()) r.fail("spec.type", "missing");
    if (!t->is_string()) r.fail("spec.type", std::string("expected a string, got ") + t->type_name());
    c.spec = *spec;
  } else {
    if (!patch->is_object()) r.fail("patch", std::string("expected an object, got ") + patch->type_name());
    c.spec = *patch;
    c.is_patch = true;
  }
  return c;
}

SetReferenceCommand parse_set_reference(const Reader& r, const CommandLimits& limits) {
  SetReferenceCommand c;
  const json& v = r.require("value");
  const int n = limits.reference_size;
  if (!v.is_null()) {
    if (n < 1) r.fail("value", "this session takes no reference (only null)");
    Eigen::VectorXd value(n);
    if (v.is_array()) {
      if (v.size() != static_cast<std::size_t>(n)) {
        r.fail("value", "expected " + std::to_string(n) + " numbers, got " + std::to_string(v.size()));
      }
      for (int i = 0; i < n; ++i) {
        value[i] = r.number(v[static_cast<std::size_t>(i)], "value[" + std::to_string(i) + "]", -kMaxReference,
                            kMaxReference);
      }
    } else if (v.is_number() && n == 1) {
      value[0] = r.number(v, "value", -kMaxReference, kMaxReference);
    } else {
      r.fail("value", (n == 1 ? "expected a number, an array of 1 number or null, got "
                              : "expected an array of " + std::to_string(n) + " numbers or null, got ") +
                          std::string(v.type_name()));
    }
    c.value = std::move(value);
  }
  c.ramp = r.number("ramp", 0.0, 0.0, kMaxRamp);
  return c;
}

ApplyForceCommand parse_apply_force(const Reader& r, const CommandLimits& limits) {
  ApplyForceCommand c;
  c.node = r.node(limits);
  c.force = r.vector3("force", kMaxForce);
  if (r.find("moment")) c.moment = r.vector3("moment", kMaxForce);
  c.duration = r.required_number("duration", 0.0, kMaxForceDuration, /*open_min=*/true);
  return c;
}

SpringPullCommand parse_spring_pull(const Reader& r, const CommandLimits& limits) {
  SpringPullCommand c;
  c.node = r.node(limits);
  c.target = r.vector3("target", kMaxTargetDistance);
  c.stiffness = r.required_number("stiffness", 0.0, kMaxStiffness);
  c.damping = r.number("damping", 0.0, 0.0, kMaxDamping);
  return c;
}

// Names only here: whether each is a column of the run is the connection's check (ws_session.cpp).
SubscribeCommand parse_subscribe(const Reader& r) {
  SubscribeCommand c;
  const json& cols = r.require("columns");
  if (!cols.is_null()) {
    if (!cols.is_array()) r.fail("columns", std::string("expected an array of column names or null, got ") + cols.type_name());
    if (cols.size() > kMaxSubscribedColumns) {
      r.fail("columns", "at most " + std::to_string(kMaxSubscribedColumns) + " names, got " + std::to_string(cols.size()));
    }
    std::vector<std::string> names;
    names.reserve(cols.size());
    std::unordered_map<std::string_view, std::size_t> seen;  // name → its index (views into cols)
    for (std::size_t i = 0; i < cols.size(); ++i) {
      const std::string field = "columns[" + std::to_string(i) + "]";
      if (!cols[i].is_string()) r.fail(field, std::string("expected a column name, got ") + cols[i].type_name());
      const std::string& s = cols[i].get_ref<const std::string&>();
      const bool printable = std::all_of(s.begin(), s.end(), [](char ch) { return ch > ' ' && ch <= '~'; });
      if (s.empty() || s.size() > kMaxColumnNameBytes || !printable) {
        r.fail(field, "expected a column name: 1 to " + std::to_string(kMaxColumnNameBytes) +
                          " printable ASCII characters (layout.columns)");
      }
      if (const auto [it, added] = seen.emplace(s, i); !added) {
        r.fail(field, "'" + clip(s, 64) + "' is named twice (also columns[" + std::to_string(it->second) + "])");
      }
      names.push_back(s);
    }
    c.columns = std::move(names);
  }
  if (const json* p = r.find("precision")) {
    if (!p->is_string() || (*p != "float32" && *p != "float64")) {
      r.fail("precision", std::string("expected \"float32\" or \"float64\", got ") +
                              (p->is_string() ? "'" + clip(p->get<std::string>(), 64) + "'" : p->type_name()));
    }
    c.float64 = *p == "float64";
  }
  return c;
}

SetPlantCommand parse_set_plant(const Reader& r, const json& j) {
  const json& o = r.require("overrides");
  if (!o.is_object()) r.fail("overrides", std::string("expected an object, got ") + o.type_name());
  for (auto it = o.begin(); it != o.end(); ++it) {
    const std::string& k = it.key();
    if (k == "elements_per_beam") {
      r.fail("overrides.elements_per_beam", "the mesh of a running session cannot change");
    }
    bool known = false;
    for (const char* p : kPlantOverrides) known = known || k == p;
    if (!known) {
      r.fail("overrides." + k,
             "unknown override; known: E_scale, rho_scale, length_scale, zero_gravity, zero_damping, "
             "damping_scale, rayleigh_alpha, rayleigh_beta");
    }
  }
  SetPlantCommand c;
  c.given = o;
  try {
    c.overrides = mechanism_overrides_from_json(j, "overrides", "", {});
  } catch (const std::invalid_argument& e) {
    const FieldError f = as_field_error(e, "overrides");  // the path from the root: "overrides.E_scale"
    r.fail(f.field, f.detail);
  }
  return c;
}

PresetCommand parse_preset(const Reader& r) {
  PresetCommand c;
  c.name = r.name(r.require("name"), "name");
  if (const json* run = r.find("run")) c.run = r.name(*run, "run");
  return c;
}

// Whether j nests deeper than `max` arrays/objects (the top-level one counts 1);
// iterative, linear in the number of values.
bool deeper_than(const json& j, int max) {
  std::vector<std::pair<const json*, int>> stack{{&j, 1}};
  while (!stack.empty()) {
    const auto [v, d] = stack.back();
    stack.pop_back();
    if (!v->is_structured()) continue;
    if (d > max) return true;
    for (const json& child : *v) {
      if (child.is_structured()) stack.emplace_back(&child, d + 1);
    }
  }
  return false;
}

SessionCommand parse_object(const json& j, const CommandLimits& limits) {
  if (!j.is_object()) fail({}, "", std::string("expected a JSON object, got ") + j.type_name());
  SessionCommand out;
  if (auto it = j.find("id"); it != j.end()) {
    out.id = Reader::integer_value(*it, "id", std::numeric_limits<long long>::min(),
                                   std::numeric_limits<long long>::max(), {});
  }
  const Reader r(j, out.id);
  const json& cmd = r.require("cmd");
  if (!cmd.is_string()) r.fail("cmd", std::string("expected a string, got ") + cmd.type_name());
  const std::string& name = cmd.get_ref<const std::string&>();

  const CommandSpec* spec = nullptr;
  for (const CommandSpec& s : command_specs()) {
    if (name == s.name) spec = &s;
  }
  if (!spec) {
    std::string known;
    for (const CommandSpec& s : command_specs()) known += std::string(known.empty() ? "" : ", ") + s.name;
    r.fail("cmd", "unknown command '" + clip(name, 64) + "'; known: " + known);
  }
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& k = it.key();
    if (k == "id" || k == "cmd") continue;
    bool ok = false;
    for (const char* f : spec->fields) ok = ok || k == f;
    if (!ok) {
      std::string known = "id, cmd";
      for (const char* f : spec->fields) known += std::string(", ") + f;
      r.fail(k, "unknown field for " + name + "; known: " + known);
    }
  }
  out.name = name;

  if (name == "set_controller") {
    out.action = parse_set_controller(r);
  } else if (name == "set_reference") {
    out.action = parse_set_reference(r, limits);
  } else if (name == "apply_force") {
    out.action = parse_apply_force(r, limits);
  } else if (name == "spring_pull") {
    out.action = parse_spring_pull(r, limits);
  } else if (name == "release") {
    out.action = ReleaseCommand{};
  } else if (name == "set_plant") {
    out.action = parse_set_plant(r, j);
  } else if (name == "preset") {
    out.action = parse_preset(r);
  } else if (name == "pause") {
    out.action = PauseCommand{};
  } else if (name == "resume") {
    out.action = ResumeCommand{};
  } else if (name == "reset") {
    out.action = ResetCommand{};
  } else if (name == "step") {
    const json* c = r.find("count");
    out.action = StepCommand{c ? static_cast<long>(r.integer(*c, "count", 1, kMaxStepCount)) : 1L};
  } else if (name == "speed") {
    out.action = SpeedCommand{r.required_number("value", kMinSpeed, kMaxSpeed)};
  } else if (name == "arm" || name == "disarm") {
    out.action = ArmCommand{name == "arm"};
  } else if (name == "estop") {
    out.action = EstopCommand{};
  } else if (name == "clear_fault") {
    out.action = ClearFaultCommand{};
  } else if (name == "lab") {
    const json& n = r.require("name");
    out.action = n.is_null() ? LabCommand{} : LabCommand{r.name(n, "name")};
  } else if (name == "subscribe") {
    out.action = parse_subscribe(r);
  } else {  // display
    out.action = DisplayCommand{r.required_number("rate", kMinDisplayRate, kMaxDisplayRate)};
  }
  return out;
}

}  // namespace

SessionCommand parse_session_command(std::string_view text, const CommandLimits& limits) {
  if (text.size() > kMaxCommandBytes) {
    fail({}, "", "message of " + std::to_string(text.size()) + " bytes exceeds " + std::to_string(kMaxCommandBytes));
  }
  struct TooDeep {};
  json j;
  try {
    j = json::parse(text.begin(), text.end(), [](int depth, json::parse_event_t event, json&) {
      // depth is that of the container being opened (0 for the top level).
      if ((event == json::parse_event_t::object_start || event == json::parse_event_t::array_start) &&
          depth >= kMaxCommandDepth) {
        throw TooDeep{};
      }
      return true;
    });
  } catch (const TooDeep&) {
    fail({}, "", "invalid JSON: nested deeper than " + std::to_string(kMaxCommandDepth));
  } catch (const json::exception& e) {
    // parse_error, and out_of_range for numbers beyond double ("1e400").
    fail({}, "", "invalid JSON: " + clip(valid_utf8(e.what()), 300));
  }
  return parse_object(j, limits);
}

SessionCommand parse_session_command(const nlohmann::json& j, const CommandLimits& limits) {
  if (deeper_than(j, kMaxCommandDepth)) fail({}, "", "nested deeper than " + std::to_string(kMaxCommandDepth));
  return parse_object(j, limits);
}

bool immediate(const SessionCommand& c) {
  return !std::holds_alternative<SetControllerCommand>(c.action) && !std::holds_alternative<SetPlantCommand>(c.action) &&
         !std::holds_alternative<PresetCommand>(c.action) && !std::holds_alternative<ResetCommand>(c.action);
}

void check_command_fits(const SessionCommand& c, const CommandLimits& limits) {
  const auto node_fits = [&](int node) {
    if (node < 1 || node > limits.num_nodes) {
      throw CommandError{"node",
                         "expected a node 1 … " + std::to_string(limits.num_nodes) + " of the run now, got " +
                             std::to_string(node),
                         c.id};
    }
  };
  if (const auto* f = std::get_if<ApplyForceCommand>(&c.action)) node_fits(f->node);
  if (const auto* p = std::get_if<SpringPullCommand>(&c.action)) node_fits(p->node);
  if (const auto* r = std::get_if<SetReferenceCommand>(&c.action); r && r->value &&
                                                                   r->value->size() != limits.reference_size) {
    throw CommandError{"value",
                       "expected " + std::to_string(limits.reference_size) + " numbers for the run now, got " +
                           std::to_string(r->value->size()),
                       c.id};
  }
}

}  // namespace flexlab
