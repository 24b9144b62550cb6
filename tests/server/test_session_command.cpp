// Session commands (server/session_command.h): every command parsed with its
// values, and every class of error naming its field exactly, with the id echoed.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include "server/session_command.h"

using namespace flexlab;
using nlohmann::json;

namespace test_session_command {

const CommandLimits kLimits{11, 1};  // the L-shape: 11 nodes, one joint angle

SessionCommand parse(const std::string& text, const CommandLimits& limits = kLimits) {
  return parse_session_command(std::string_view(text), limits);
}

template <class T>
T parse_as(const std::string& text, const CommandLimits& limits = kLimits) {
  const SessionCommand c = parse(text, limits);
  const T* a = std::get_if<T>(&c.action);
  EXPECT_NE(a, nullptr) << text;
  return a ? *a : T{};
}

// The error of a refused command (fails the test if it is accepted).
CommandError error_of(const std::string& text, const CommandLimits& limits = kLimits) {
  try {
    parse(text, limits);
  } catch (const CommandError& e) {
    return e;
  }
  ADD_FAILURE() << "accepted: " << text;
  return {"<accepted>", "", {}};
}

// The field an error names.
std::string field_of(const std::string& text, const CommandLimits& limits = kLimits) {
  return error_of(text, limits).field;
}

// ---------------------------------------------------------------- valid commands

TEST(SessionCommand, SetControllerSpecAndPatch) {
  const SessionCommand c = parse(R"({"id": 3, "cmd": "set_controller", "spec": {"type": "lqr", "R": [[0.1]]}})");
  EXPECT_EQ(c.name, "set_controller");
  ASSERT_TRUE(c.id);
  EXPECT_EQ(*c.id, 3);
  const auto& s = std::get<SetControllerCommand>(c.action);
  EXPECT_FALSE(s.is_patch);
  EXPECT_EQ(s.spec["type"], "lqr");
  EXPECT_EQ(s.spec["R"][0][0], 0.1);

  const auto p = parse_as<SetControllerCommand>(R"({"cmd": "set_controller", "patch": {"Q": {"q": 5}}})");
  EXPECT_TRUE(p.is_patch);
  EXPECT_EQ(p.spec, json::parse(R"({"Q": {"q": 5}})"));
  EXPECT_FALSE(parse(R"({"cmd": "set_controller", "patch": {}})").id);
}

TEST(SessionCommand, SetReference) {
  auto r = parse_as<SetReferenceCommand>(R"({"cmd": "set_reference", "value": 0.5, "ramp": 2})");
  ASSERT_TRUE(r.value);
  ASSERT_EQ(r.value->size(), 1);
  EXPECT_EQ((*r.value)[0], 0.5);
  EXPECT_EQ(r.ramp, 2.0);

  r = parse_as<SetReferenceCommand>(R"({"cmd": "set_reference", "value": [-1.25]})");
  ASSERT_TRUE(r.value);
  EXPECT_EQ((*r.value)[0], -1.25);
  EXPECT_EQ(r.ramp, 0.0);

  r = parse_as<SetReferenceCommand>(R"({"cmd": "set_reference", "value": null, "ramp": 0.5})");
  EXPECT_FALSE(r.value);
  EXPECT_EQ(r.ramp, 0.5);

  const CommandLimits two{20, 2};
  r = parse_as<SetReferenceCommand>(R"({"cmd": "set_reference", "value": [1, -100]})", two);
  ASSERT_TRUE(r.value);
  EXPECT_EQ(*r.value, Eigen::Vector2d(1, -100));
  r = parse_as<SetReferenceCommand>(R"({"cmd": "set_reference", "value": [0, 0], "ramp": 3600})", two);
  EXPECT_EQ(r.ramp, kMaxRamp);
}

TEST(SessionCommand, ApplyForce) {
  auto f = parse_as<ApplyForceCommand>(
      R"({"cmd": "apply_force", "node": 11, "force": [0, -5, 1.5], "moment": [0, 0, 0.25], "duration": 0.2})");
  EXPECT_EQ(f.node, 11);
  EXPECT_EQ(f.force, Eigen::Vector3d(0, -5, 1.5));
  EXPECT_EQ(f.moment, Eigen::Vector3d(0, 0, 0.25));
  EXPECT_EQ(f.duration, 0.2);

  f = parse_as<ApplyForceCommand>(R"({"cmd": "apply_force", "node": 1.0, "force": [200, -200, 0], "duration": 60})");
  EXPECT_EQ(f.node, 1);
  EXPECT_EQ(f.moment, Eigen::Vector3d::Zero());
  EXPECT_EQ(f.force, Eigen::Vector3d(kMaxForce, -kMaxForce, 0));
  EXPECT_EQ(f.duration, kMaxForceDuration);
}

TEST(SessionCommand, SpringPullAndRelease) {
  auto s = parse_as<SpringPullCommand>(
      R"({"cmd": "spring_pull", "node": 6, "target": [0.1, 0.2, -0.3], "stiffness": 50, "damping": 2.5})");
  EXPECT_EQ(s.node, 6);
  EXPECT_EQ(s.target, Eigen::Vector3d(0.1, 0.2, -0.3));
  EXPECT_EQ(s.stiffness, 50.0);
  EXPECT_EQ(s.damping, 2.5);

  s = parse_as<SpringPullCommand>(R"({"cmd": "spring_pull", "node": 2, "target": [10, -10, 0], "stiffness": 0})");
  EXPECT_EQ(s.stiffness, 0.0);
  EXPECT_EQ(s.damping, 0.0);

  const SessionCommand r = parse(R"({"id": -4, "cmd": "release"})");
  EXPECT_EQ(r.name, "release");
  EXPECT_TRUE(std::holds_alternative<ReleaseCommand>(r.action));
  EXPECT_EQ(*r.id, -4);
}

TEST(SessionCommand, SetPlant) {
  const auto p = parse_as<SetPlantCommand>(
      R"({"cmd": "set_plant", "overrides": {"E_scale": 0.8, "rho_scale": 1.1, "length_scale": 1.05,
          "zero_gravity": true, "zero_damping": false}})");
  EXPECT_EQ(p.overrides.E_scale, 0.8);
  EXPECT_EQ(p.overrides.rho_scale, 1.1);
  EXPECT_EQ(p.overrides.length_scale, 1.05);
  EXPECT_TRUE(p.overrides.zero_gravity);
  EXPECT_FALSE(p.overrides.zero_damping);
  EXPECT_EQ(p.overrides.elements_per_beam, 0);

  // {} is the nominal plant.
  EXPECT_EQ(parse_as<SetPlantCommand>(R"({"cmd": "set_plant", "overrides": {}})").overrides, MechanismOverrides{});
}

TEST(SessionCommand, Preset) {
  auto p = parse_as<PresetCommand>(R"({"cmd": "preset", "name": "fig3_2_lqr_step"})");
  EXPECT_EQ(p.name, "fig3_2_lqr_step");
  EXPECT_EQ(p.run, "");
  p = parse_as<PresetCommand>(R"({"cmd": "preset", "name": "fig4-9", "run": "Nonlinear_2"})");
  EXPECT_EQ(p.name, "fig4-9");
  EXPECT_EQ(p.run, "Nonlinear_2");
  p = parse_as<PresetCommand>(R"({"cmd": "preset", "name": ")" + std::string(64, 'a') + R"("})");
  EXPECT_EQ(p.name.size(), 64u);
}

TEST(SessionCommand, PauseResumeResetStepSpeedDisplay) {
  EXPECT_TRUE(std::holds_alternative<PauseCommand>(parse(R"({"cmd": "pause"})").action));
  EXPECT_TRUE(std::holds_alternative<ResumeCommand>(parse(R"({"cmd": "resume"})").action));
  EXPECT_TRUE(std::holds_alternative<ResetCommand>(parse(R"({"cmd": "reset", "id": 9})").action));
  EXPECT_EQ(parse_as<StepCommand>(R"({"cmd": "step"})").count, 1);
  EXPECT_EQ(parse_as<StepCommand>(R"({"cmd": "step", "count": 25})").count, 25);
  EXPECT_EQ(parse_as<StepCommand>(R"({"cmd": "step", "count": 1e6})").count, kMaxStepCount);
  EXPECT_EQ(parse_as<SpeedCommand>(R"({"cmd": "speed", "value": 0.1})").value, kMinSpeed);
  EXPECT_EQ(parse_as<SpeedCommand>(R"({"cmd": "speed", "value": 10})").value, kMaxSpeed);
  EXPECT_EQ(parse_as<SpeedCommand>(R"({"cmd": "speed", "value": 2.5})").value, 2.5);
  EXPECT_EQ(parse_as<DisplayCommand>(R"({"cmd": "display", "rate": 60})").rate, 60.0);
  EXPECT_EQ(parse_as<DisplayCommand>(R"({"cmd": "display", "rate": 1})").rate, kMinDisplayRate);
  EXPECT_EQ(parse_as<DisplayCommand>(R"({"cmd": "display", "rate": 120})").rate, kMaxDisplayRate);
}

TEST(SessionCommand, ParsedJsonOverload) {
  const json j = {{"id", 12}, {"cmd", "apply_force"}, {"node", 3}, {"force", {1, 2, 3}}, {"duration", 1}};
  const SessionCommand c = parse_session_command(j, kLimits);
  EXPECT_EQ(*c.id, 12);
  EXPECT_EQ(std::get<ApplyForceCommand>(c.action).force, Eigen::Vector3d(1, 2, 3));

  // NaN and infinity cannot come from text, but can from a built value.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (const double bad : {nan, inf, -inf}) {
    json k = j;
    k["force"][1] = bad;
    try {
      parse_session_command(k, kLimits);
      ADD_FAILURE() << "accepted " << bad;
    } catch (const CommandError& e) {
      EXPECT_EQ(e.field, "force[1]");
      EXPECT_EQ(e.id, 12);
    }
  }
  json deep = json::array();
  for (int i = 0; i < kMaxCommandDepth; ++i) deep = json::array({deep});
  try {
    parse_session_command(json{{"cmd", "pause"}, {"x", deep}}, kLimits);
    ADD_FAILURE() << "deep value accepted";
  } catch (const CommandError& e) {
    EXPECT_EQ(e.field, "");
    EXPECT_NE(e.detail.find("deeper"), std::string::npos) << e.detail;
  }
}

// ---------------------------------------------------------------- the message itself

TEST(SessionCommand, MessageErrors) {
  // Too long: refused before parsing.
  const std::string big = R"({"cmd": "pause", "pad": ")" + std::string(kMaxCommandBytes, 'x') + R"("})";
  EXPECT_EQ(field_of(big), "");
  EXPECT_NE(error_of(big).detail.find("bytes"), std::string::npos);

  // Invalid JSON.
  for (const std::string bad : {"", "{", "{\"cmd\": pause}", "{\"cmd\": \"pause\",}", "NaN", "[1, 2",
                                "{\"cmd\": \"pause\"} x", "\xff\xfe", "{\"cmd\": \"\xc3\x28\"}"}) {
    const CommandError e = error_of(bad);
    EXPECT_EQ(e.field, "") << bad;
    EXPECT_EQ(e.detail.rfind("invalid JSON: ", 0), 0u) << bad << " → " << e.detail;
    EXPECT_NO_THROW((void)json(e.detail).dump()) << "detail not UTF-8";
  }
  // A number beyond double is invalid JSON too (nlohmann: out_of_range, not parse_error).
  EXPECT_EQ(error_of(R"({"cmd": "speed", "value": 1e400})").detail.rfind("invalid JSON: ", 0), 0u);

  // Not an object.
  for (const std::string bad : {"[]", "42", "\"pause\"", "null", "true"}) {
    const CommandError e = error_of(bad);
    EXPECT_EQ(e.field, "") << bad;
    EXPECT_NE(e.detail.find("object"), std::string::npos) << e.detail;
  }
}

TEST(SessionCommand, DepthLimit) {
  // kMaxCommandDepth nested containers pass the parser (the top level is one).
  auto nested = [](int n) { return std::string(static_cast<std::size_t>(n), '[') + std::string(static_cast<std::size_t>(n), ']'); };
  EXPECT_NE(error_of(nested(kMaxCommandDepth)).detail.find("object"), std::string::npos);
  const CommandError deep = error_of(nested(kMaxCommandDepth + 1));
  EXPECT_EQ(deep.field, "");
  EXPECT_NE(deep.detail.find("deeper"), std::string::npos) << deep.detail;

  // In a command: {"x": [[…]]} is 1 + n deep.
  auto in_cmd = [&](int n) { return R"({"cmd": "pause", "x": )" + nested(n) + "}"; };
  EXPECT_EQ(field_of(in_cmd(kMaxCommandDepth - 1)), "x");  // parsed; then an unknown field
  EXPECT_NE(error_of(in_cmd(kMaxCommandDepth)).detail.find("deeper"), std::string::npos);

  // An unclosed deep prefix, big but within the byte limit, is refused quickly.
  const std::string prefix(kMaxCommandBytes, '[');
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_NE(error_of(prefix).detail.find("deeper"), std::string::npos);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
}

TEST(SessionCommand, IdAndCmd) {
  EXPECT_EQ(field_of(R"({"id": "7", "cmd": "pause"})"), "id");
  EXPECT_EQ(field_of(R"({"id": 7.5, "cmd": "pause"})"), "id");
  EXPECT_EQ(field_of(R"({"id": true, "cmd": "pause"})"), "id");
  EXPECT_EQ(field_of(R"({"id": null, "cmd": "pause"})"), "id");
  EXPECT_EQ(field_of(R"({"id": 1e300, "cmd": "pause"})"), "id");
  EXPECT_EQ(field_of(R"({"id": 18446744073709551615, "cmd": "pause"})"), "id");
  EXPECT_FALSE(error_of(R"({"id": 7.5, "cmd": "pause"})").id);
  EXPECT_EQ(*parse(R"({"id": 9223372036854775807, "cmd": "pause"})").id, std::numeric_limits<long long>::max());
  EXPECT_EQ(*parse(R"({"id": -9223372036854775808, "cmd": "pause"})").id, std::numeric_limits<long long>::min());
  EXPECT_EQ(*parse(R"({"id": 5.0, "cmd": "pause"})").id, 5);

  const CommandError missing = error_of(R"({"id": 5})");
  EXPECT_EQ(missing.field, "cmd");
  EXPECT_EQ(missing.id, 5);
  EXPECT_EQ(field_of(R"({"cmd": 3})"), "cmd");
  EXPECT_EQ(field_of(R"({"cmd": null})"), "cmd");
  const CommandError unknown = error_of(R"({"id": 6, "cmd": "explode"})");
  EXPECT_EQ(unknown.field, "cmd");
  EXPECT_EQ(unknown.id, 6);
  EXPECT_NE(unknown.detail.find("explode"), std::string::npos);
  for (const char* name : {"set_controller", "set_reference", "apply_force", "spring_pull", "release", "set_plant",
                           "preset", "pause", "resume", "reset", "step", "speed", "display"}) {
    EXPECT_NE(unknown.detail.find(name), std::string::npos) << name << " not listed: " << unknown.detail;
  }
  EXPECT_EQ(field_of(R"({"cmd": "Pause"})"), "cmd");  // names are case-sensitive
}

TEST(SessionCommand, UnknownFields) {
  EXPECT_EQ(field_of(R"({"cmd": "pause", "count": 1})"), "count");
  EXPECT_EQ(field_of(R"({"cmd": "release", "node": 1})"), "node");
  EXPECT_EQ(field_of(R"({"cmd": "step", "count": 2, "speed": 1})"), "speed");
  EXPECT_EQ(field_of(R"({"cmd": "apply_force", "node": 1, "force": [0,0,0], "duration": 1, "torque": [0,0,0]})"),
            "torque");
  EXPECT_EQ(field_of(R"({"cmd": "display", "rate": 30, "": 1})"), "");
  const CommandError e = error_of(R"({"id": 2, "cmd": "speed", "value": 1, "Value": 2})");
  EXPECT_EQ(e.field, "Value");
  EXPECT_EQ(e.id, 2);
}

// ---------------------------------------------------------------- each command's fields

TEST(SessionCommand, SetControllerErrors) {
  EXPECT_EQ(field_of(R"({"cmd": "set_controller"})"), "spec");
  EXPECT_EQ(field_of(R"({"cmd": "set_controller", "spec": {"type": "lqr"}, "patch": {}})"), "patch");
  EXPECT_EQ(field_of(R"({"cmd": "set_controller", "spec": "lqr"})"), "spec");
  EXPECT_EQ(field_of(R"({"cmd": "set_controller", "spec": {}})"), "spec.type");
  EXPECT_EQ(field_of(R"({"cmd": "set_controller", "spec": {"type": 1}})"), "spec.type");
  EXPECT_EQ(field_of(R"({"cmd": "set_controller", "patch": [1]})"), "patch");
  EXPECT_EQ(field_of(R"({"cmd": "set_controller", "patch": null})"), "patch");
}

TEST(SessionCommand, SetReferenceErrors) {
  EXPECT_EQ(field_of(R"({"cmd": "set_reference"})"), "value");
  EXPECT_EQ(field_of(R"({"cmd": "set_reference", "value": "1"})"), "value");
  EXPECT_EQ(field_of(R"({"cmd": "set_reference", "value": true})"), "value");
  EXPECT_EQ(field_of(R"({"cmd": "set_reference", "value": [1, 2]})"), "value");  // size 1 expected
  EXPECT_EQ(field_of(R"({"cmd": "set_reference", "value": []})"), "value");
  EXPECT_EQ(field_of(R"({"cmd": "set_reference", "value": [true]})"), "value[0]");
  EXPECT_EQ(field_of(R"({"cmd": "set_reference", "value": 100.5})"), "value");
  EXPECT_EQ(field_of(R"({"cmd": "set_reference", "value": -1e300})"), "value");
  EXPECT_EQ(field_of(R"({"cmd": "set_reference", "value": [0], "ramp": -1})"), "ramp");
  EXPECT_EQ(field_of(R"({"cmd": "set_reference", "value": [0], "ramp": 3601})"), "ramp");
  EXPECT_EQ(field_of(R"({"cmd": "set_reference", "value": [0], "ramp": "1"})"), "ramp");
  const CommandLimits two{20, 2};
  EXPECT_EQ(field_of(R"({"cmd": "set_reference", "value": 1})", two), "value");  // scalar only for size 1
  EXPECT_EQ(field_of(R"({"cmd": "set_reference", "value": [1, 101]})", two), "value[1]");
  EXPECT_EQ(field_of(R"({"cmd": "set_reference", "value": [1, null]})", two), "value[1]");
  EXPECT_EQ(field_of(R"({"cmd": "set_reference", "value": [1, 2, 3]})", two), "value");
  const CommandLimits none{11, 0};
  EXPECT_EQ(field_of(R"({"cmd": "set_reference", "value": []})", none), "value");
  EXPECT_FALSE(parse_as<SetReferenceCommand>(R"({"cmd": "set_reference", "value": null})", none).value);
}

TEST(SessionCommand, NodeErrors) {
  const std::string tail = R"(, "force": [0, 0, 0], "duration": 1})";
  EXPECT_EQ(field_of(R"({"cmd": "apply_force")" + tail), "node");
  for (const char* bad : {"0", "12", "-1", "2.5", "\"3\"", "true", "null", "[1]", "1e300", "18446744073709551615",
                          "-9223372036854775808"}) {
    const CommandError e = error_of(R"({"id": 1, "cmd": "apply_force", "node": )" + std::string(bad) + tail);
    EXPECT_EQ(e.field, "node") << bad;
    EXPECT_EQ(e.id, 1) << bad;
  }
  EXPECT_EQ(parse_as<ApplyForceCommand>(R"({"cmd": "apply_force", "node": 2.0)" + tail).node, 2);
  EXPECT_EQ(field_of(R"({"cmd": "apply_force", "node": 1)" + tail, CommandLimits{0, 1}), "node");
  EXPECT_EQ(field_of(R"({"cmd": "spring_pull", "node": 12, "target": [0, 0, 0], "stiffness": 1})"), "node");
}

TEST(SessionCommand, ApplyForceErrors) {
  auto cmd = [](const std::string& fields) { return R"({"id": 8, "cmd": "apply_force", "node": 5, )" + fields + "}"; };
  EXPECT_EQ(field_of(cmd(R"("duration": 1)")), "force");
  EXPECT_EQ(field_of(cmd(R"("force": [0, 0], "duration": 1)")), "force");
  EXPECT_EQ(field_of(cmd(R"("force": [0, 0, 0, 0], "duration": 1)")), "force");
  EXPECT_EQ(field_of(cmd(R"("force": {"x": 1}, "duration": 1)")), "force");
  EXPECT_EQ(field_of(cmd(R"("force": [0, 200.5, 0], "duration": 1)")), "force[1]");
  EXPECT_EQ(field_of(cmd(R"("force": [0, 0, -1e308], "duration": 1)")), "force[2]");
  EXPECT_EQ(field_of(cmd(R"("force": [false, 0, 0], "duration": 1)")), "force[0]");
  EXPECT_EQ(field_of(cmd(R"("force": [0, "1", 0], "duration": 1)")), "force[1]");
  EXPECT_EQ(field_of(cmd(R"("force": [0, 0, 0], "moment": [0, 0, 201], "duration": 1)")), "moment[2]");
  EXPECT_EQ(field_of(cmd(R"("force": [0, 0, 0], "moment": null, "duration": 1)")), "moment");
  EXPECT_EQ(field_of(cmd(R"("force": [0, 0, 0])")), "duration");
  EXPECT_EQ(field_of(cmd(R"("force": [0, 0, 0], "duration": 0)")), "duration");
  EXPECT_EQ(field_of(cmd(R"("force": [0, 0, 0], "duration": -1)")), "duration");
  EXPECT_EQ(field_of(cmd(R"("force": [0, 0, 0], "duration": 60.001)")), "duration");
  EXPECT_EQ(field_of(cmd(R"("force": [0, 0, 0], "duration": true)")), "duration");
  EXPECT_EQ(error_of(cmd(R"("force": [0, 1000, 0], "duration": 1)")).id, 8);
}

TEST(SessionCommand, SpringPullErrors) {
  auto cmd = [](const std::string& fields) { return R"({"cmd": "spring_pull", "node": 5, )" + fields + "}"; };
  EXPECT_EQ(field_of(cmd(R"("stiffness": 1)")), "target");
  EXPECT_EQ(field_of(cmd(R"("target": [0, 10.5, 0], "stiffness": 1)")), "target[1]");
  EXPECT_EQ(field_of(cmd(R"("target": [0, 0], "stiffness": 1)")), "target");
  EXPECT_EQ(field_of(cmd(R"("target": [0, 0, 0])")), "stiffness");
  EXPECT_EQ(field_of(cmd(R"("target": [0, 0, 0], "stiffness": -1)")), "stiffness");
  EXPECT_EQ(parse_as<SpringPullCommand>(cmd(R"("target": [0, 0, 0], "stiffness": 1e4)")).stiffness, kMaxStiffness);
  EXPECT_EQ(field_of(cmd(R"("target": [0, 0, 0], "stiffness": 10001)")), "stiffness");
  EXPECT_EQ(field_of(cmd(R"("target": [0, 0, 0], "stiffness": 1, "damping": -0.1)")), "damping");
  EXPECT_EQ(field_of(cmd(R"("target": [0, 0, 0], "stiffness": 1, "damping": 1001)")), "damping");
  EXPECT_EQ(field_of(cmd(R"("target": [0, 0, 0], "stiffness": 1, "damping": null)")), "damping");
}

TEST(SessionCommand, SetPlantErrors) {
  EXPECT_EQ(field_of(R"({"cmd": "set_plant"})"), "overrides");
  EXPECT_EQ(field_of(R"({"cmd": "set_plant", "overrides": 1})"), "overrides");
  EXPECT_EQ(field_of(R"({"cmd": "set_plant", "overrides": {"E_scale": 0}})"), "overrides.E_scale");
  EXPECT_EQ(field_of(R"({"cmd": "set_plant", "overrides": {"E_scale": "1"}})"), "overrides.E_scale");
  EXPECT_EQ(field_of(R"({"cmd": "set_plant", "overrides": {"rho_scale": -1}})"), "overrides.rho_scale");
  EXPECT_EQ(field_of(R"({"cmd": "set_plant", "overrides": {"length_scale": 1e9}})"), "overrides.length_scale");
  EXPECT_EQ(field_of(R"({"cmd": "set_plant", "overrides": {"zero_gravity": 1}})"), "overrides.zero_gravity");
  EXPECT_EQ(field_of(R"({"cmd": "set_plant", "overrides": {"stiff": 1}})"), "overrides.stiff");
  EXPECT_EQ(field_of(R"({"cmd": "set_plant", "overrides": {"a: b": 1}})"), "overrides.a: b");
  const CommandError mesh = error_of(R"({"id": 4, "cmd": "set_plant", "overrides": {"elements_per_beam": 4}})");
  EXPECT_EQ(mesh.field, "overrides.elements_per_beam");
  EXPECT_EQ(mesh.id, 4);
  EXPECT_NE(mesh.detail.find("mesh"), std::string::npos);
  // The detail is the message without the path.
  EXPECT_EQ(error_of(R"({"cmd": "set_plant", "overrides": {"E_scale": 0}})").detail.find("overrides"),
            std::string::npos);
}

TEST(SessionCommand, PresetErrors) {
  EXPECT_EQ(field_of(R"({"cmd": "preset"})"), "name");
  EXPECT_EQ(field_of(R"({"cmd": "preset", "name": ""})"), "name");
  EXPECT_EQ(field_of(R"({"cmd": "preset", "name": "../etc/passwd"})"), "name");
  EXPECT_EQ(field_of(R"({"cmd": "preset", "name": "a b"})"), "name");
  EXPECT_EQ(field_of(R"({"cmd": "preset", "name": "fig\u00e9"})"), "name");
  EXPECT_EQ(field_of(R"({"cmd": "preset", "name": ")" + std::string(65, 'a') + R"("})"), "name");
  EXPECT_EQ(field_of(R"({"cmd": "preset", "name": 3})"), "name");
  EXPECT_EQ(field_of(R"({"cmd": "preset", "name": "x", "run": ""})"), "run");
  EXPECT_EQ(field_of(R"({"cmd": "preset", "name": "x", "run": "a/b"})"), "run");
  EXPECT_EQ(field_of(R"({"cmd": "preset", "name": "x", "run": null})"), "run");
}

TEST(SessionCommand, StepSpeedDisplayErrors) {
  for (const char* bad : {"0", "-1", "1000001", "2.5", "\"2\"", "true", "1e19", "null"}) {
    EXPECT_EQ(field_of(R"({"cmd": "step", "count": )" + std::string(bad) + "}"), "count") << bad;
  }
  EXPECT_EQ(parse_as<StepCommand>(R"({"cmd": "step", "count": 2.0})").count, 2);
  EXPECT_EQ(field_of(R"({"cmd": "speed"})"), "value");
  for (const char* bad : {"0.0999", "10.01", "0", "-1", "true", "\"1\""}) {
    EXPECT_EQ(field_of(R"({"cmd": "speed", "value": )" + std::string(bad) + "}"), "value") << bad;
  }
  EXPECT_EQ(field_of(R"({"cmd": "display"})"), "rate");
  for (const char* bad : {"0.5", "121", "false", "[30]"}) {
    EXPECT_EQ(field_of(R"({"cmd": "display", "rate": )" + std::string(bad) + "}"), "rate") << bad;
  }
}

TEST(SessionCommand, IdEchoedInEveryErrorAfterIt) {
  for (const std::string body : {R"("cmd": "nope")", R"("cmd": "pause", "x": 1)", R"("cmd": "speed", "value": 99)",
                                 R"("cmd": "set_plant", "overrides": {"E_scale": -1})",
                                 R"("cmd": "set_reference", "value": [1, 2])"}) {
    const CommandError e = error_of(R"({"id": 42, )" + body + "}");
    ASSERT_TRUE(e.id) << body;
    EXPECT_EQ(*e.id, 42) << body;
  }
  // No id before the object is read.
  EXPECT_FALSE(error_of(R"({"id": 42, "cmd": )").id);
}

}  // namespace test_session_command
