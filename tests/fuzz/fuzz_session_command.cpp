// libFuzzer target for the session command parser (server/session_command.h).
// Built and run by scripts/fuzz (clang, -fsanitize=fuzzer,address,undefined).
//
// Any input bytes must give either a command within the documented ranges or a
// CommandError whose field and detail are writable as JSON. Anything else — an
// exception of another type, a value out of range, the text and the parsed-JSON
// overloads disagreeing — aborts, so libFuzzer records the input as a crash.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <string>
#include <string_view>
#include <variant>

#include "server/session_command.h"

namespace {

using namespace flexlab;
using nlohmann::json;

const CommandLimits kLimits{11, 1};

[[noreturn]] void broken(const char* what) {
  std::fprintf(stderr, "fuzz_session_command: invariant broken: %s\n", what);
  std::abort();
}
void check(bool ok, const char* what) {
  if (!ok) broken(what);
}

bool in(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }
bool vec_in(const Eigen::Vector3d& v, double bound) {
  for (int i = 0; i < 3; ++i) {
    if (!in(v[i], -bound, bound)) return false;
  }
  return true;
}
bool node_ok(int n) { return n >= 1 && n <= kLimits.num_nodes; }
// A preset name: [A-Za-z0-9_-]{1,64}; a run label may also hold '+' and '.'.
bool name_ok(const std::string& s, bool label = false) {
  if (s.empty() || s.size() > 64) return false;
  for (const char c : s) {
    if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-' ||
          (label && (c == '+' || c == '.')))) {
      return false;
    }
  }
  return true;
}

// In the order of CommandAction's alternatives (ArmCommand is "arm" or "disarm").
const char* const kNames[] = {"set_controller", "set_reference", "apply_force", "spring_pull", "release",
                              "set_plant",      "preset",        "pause",       "resume",      "reset",
                              "step",           "speed",         "display",     "subscribe",   "arm",
                              "estop",          "clear_fault",   "lab"};
static_assert(std::size(kNames) == std::variant_size_v<CommandAction>);

void check_command(const SessionCommand& c) {
  const bool disarm = std::holds_alternative<ArmCommand>(c.action) && c.name == "disarm";
  check(c.action.index() < std::size(kNames) && (disarm || c.name == kNames[c.action.index()]), "name matches the action");
  if (const auto* a = std::get_if<SetControllerCommand>(&c.action)) {
    check(a->spec.is_object(), "set_controller: spec is an object");
    check(a->is_patch || (a->spec.contains("type") && a->spec["type"].is_string()), "set_controller: spec.type");
    (void)a->spec.dump();  // throws (→ crash) if a string is not UTF-8
  } else if (const auto* a = std::get_if<SetReferenceCommand>(&c.action)) {
    check(!a->value || (a->value->size() == kLimits.reference_size && a->value->allFinite() &&
                        a->value->cwiseAbs().maxCoeff() <= kMaxReference),
          "set_reference: value");
    check(in(a->ramp, 0, kMaxRamp), "set_reference: ramp");
  } else if (const auto* a = std::get_if<ApplyForceCommand>(&c.action)) {
    check(node_ok(a->node), "apply_force: node");
    check(vec_in(a->force, kMaxForce), "apply_force: force");
    check(vec_in(a->moment, kMaxForce), "apply_force: moment");
    check(in(a->duration, 0, kMaxForceDuration) && a->duration > 0, "apply_force: duration");
  } else if (const auto* a = std::get_if<SpringPullCommand>(&c.action)) {
    check(node_ok(a->node), "spring_pull: node");
    check(vec_in(a->target, kMaxTargetDistance), "spring_pull: target");
    check(in(a->stiffness, 0, kMaxStiffness), "spring_pull: stiffness");
    check(in(a->damping, 0, kMaxDamping), "spring_pull: damping");
  } else if (const auto* a = std::get_if<SetPlantCommand>(&c.action)) {
    const MechanismOverrides& o = a->overrides;
    check(o.elements_per_beam == 0, "set_plant: elements_per_beam");
    check(std::isfinite(o.E_scale) && o.E_scale > 0 && std::isfinite(o.rho_scale) && o.rho_scale > 0 &&
              std::isfinite(o.length_scale) && o.length_scale > 0,
          "set_plant: scales");
  } else if (const auto* a = std::get_if<PresetCommand>(&c.action)) {
    check(name_ok(a->name), "preset: name");
    check(a->run.empty() || name_ok(a->run, true), "preset: run");
  } else if (const auto* a = std::get_if<StepCommand>(&c.action)) {
    check(a->count >= 1 && a->count <= kMaxStepCount, "step: count");
  } else if (const auto* a = std::get_if<SpeedCommand>(&c.action)) {
    check(in(a->value, kMinSpeed, kMaxSpeed), "speed: value");
  } else if (const auto* a = std::get_if<DisplayCommand>(&c.action)) {
    check(in(a->rate, kMinDisplayRate, kMaxDisplayRate), "display: rate");
  } else if (const auto* a = std::get_if<SubscribeCommand>(&c.action)) {
    if (a->columns) {
      check(a->columns->size() <= kMaxSubscribedColumns, "subscribe: count");
      std::set<std::string> unique;
      for (const std::string& n : *a->columns) {
        check(!n.empty() && n.size() <= kMaxColumnNameBytes, "subscribe: name size");
        check(unique.insert(n).second, "subscribe: a name twice");
      }
    }
  }
}

void check_error(const CommandError& e) {
  // The server writes {"error", "field", "detail", "id"} as JSON: dump() throws
  // (→ crash) on text that is not UTF-8.
  json reply = {{"field", e.field}, {"detail", e.detail}};
  if (e.id) reply["id"] = *e.id;
  (void)reply.dump();
  check(!e.detail.empty(), "an error says why");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);

  bool text_ok = false;
  SessionCommand from_text;
  CommandError text_error;
  try {
    from_text = parse_session_command(text, kLimits);
    text_ok = true;
    check_command(from_text);
  } catch (const CommandError& e) {
    text_error = e;
    check_error(e);
  }

  // The parsed-JSON overload must agree on anything that is valid JSON.
  const json j = json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) {
    check(!text_ok, "text accepted but JSON invalid");
    return 0;
  }
  try {
    const SessionCommand from_json = parse_session_command(j, kLimits);
    check(text_ok, "JSON overload accepts what the text overload refused");
    check_command(from_json);
    check(from_json.name == from_text.name && from_json.id == from_text.id &&
              from_json.action.index() == from_text.action.index(),
          "overloads agree");
  } catch (const CommandError& e) {
    check(!text_ok, "JSON overload refuses what the text overload accepted");
    check_error(e);
    check(e.field == text_error.field && e.id == text_error.id, "overloads name the same field and id");
  }
  return 0;
}
