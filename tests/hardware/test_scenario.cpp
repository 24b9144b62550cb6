// Scenario: the sampling convention, the reference schedule, pulses and loads,
// and JSON parsing with errors that name the field.
#include "hardware/scenario.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

namespace flexlab {
namespace test_scenario {

using nlohmann::json;

// Expects scenario_from_json(j) to throw std::invalid_argument whose message
// starts with `field` + ":".
void expect_field_error(const json& j, const std::string& field) {
  try {
    scenario_from_json(j);
    ADD_FAILURE() << "no error for " << j.dump() << ", expected one on " << field;
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind(field + ":", 0), 0u) << "message: " << msg << "\nexpected field: " << field;
  }
}

json base() { return json{{"duration", 1.0}, {"Ts", 0.01}}; }

TEST(Scenario, SampleCountIsDurationOverTs) {
  Scenario s{.duration = 1.0, .Ts = 0.01};
  EXPECT_EQ(sample_count(s), 100);
  s.duration = 0.2;  // 0.2 / 0.01 = 20.000000000000004
  EXPECT_EQ(sample_count(s), 20);
  s.duration = 0.33;
  s.Ts = 0.03;  // 11.000000000000002
  EXPECT_EQ(sample_count(s), 11);
  s.duration = 0.105;  // not a multiple: periods starting at 0 … 0.10 are in [0, 0.105)
  s.Ts = 0.01;
  EXPECT_EQ(sample_count(s), 11);
}

TEST(Scenario, PulseIsHalfOpenAndExactOnPeriodBoundaries) {
  // 11 * 0.03 = 0.32999999999999996 < 0.33, 14 * 0.03 = 0.42 vs 0.33 + 0.09: without
  // the tolerance this pulse would start one period late and end one period late.
  const double Ts = 0.03;
  int first = -1, count = 0;
  for (int k = 0; k < 40; ++k) {
    if (pulse_active(0.33, 0.09, k * Ts, Ts)) {
      if (first < 0) first = k;
      ++count;
    }
  }
  EXPECT_EQ(first, 11);
  EXPECT_EQ(count, 3);
  // Many boundaries at once: every pulse of m periods starting at period j.
  for (double ts : {0.001, 0.01, 0.03, 0.1, 0.007}) {
    for (int j = 0; j < 60; ++j) {
      for (int m = 1; m < 7; ++m) {
        const double t_start = std::stod(std::to_string(j * ts));  // a decimal, not j*ts
        int c = 0, f = -1;
        for (int k = 0; k < 80; ++k) {
          if (pulse_active(t_start, m * ts, k * ts, ts)) {
            c += 1;
            if (f < 0) f = k;
          }
        }
        ASSERT_EQ(c, m) << "Ts=" << ts << " j=" << j << " m=" << m;
        ASSERT_EQ(f, j) << "Ts=" << ts << " j=" << j << " m=" << m;
      }
    }
  }
  // Between samples: a pulse shorter than a period that contains no sample start is never seen.
  EXPECT_FALSE(pulse_active(0.011, 0.005, 0.01, 0.01));
  EXPECT_FALSE(pulse_active(0.011, 0.005, 0.02, 0.01));
}

TEST(Scenario, PulseToleranceScalesForLongRuns) {
  const double Ts = 1e-3;
  const long k = 50'000'000;  // 50 000 s at 1 kHz
  const double t_start = 50000.0;
  EXPECT_TRUE(pulse_active(t_start, 2e-3, static_cast<double>(k) * Ts, Ts));
  EXPECT_TRUE(pulse_active(t_start, 2e-3, static_cast<double>(k + 1) * Ts, Ts));
  EXPECT_FALSE(pulse_active(t_start, 2e-3, static_cast<double>(k + 2) * Ts, Ts));
  EXPECT_FALSE(pulse_active(t_start, 2e-3, static_cast<double>(k - 1) * Ts, Ts));
}

TEST(Scenario, ReferenceStepsAndRamps) {
  Scenario s{.duration = 3.0, .Ts = 0.01};
  s.reference_initial = Eigen::VectorXd::Constant(1, 1.0);
  s.reference.push_back({0.5, Eigen::VectorXd::Constant(1, 2.0), 0.0});
  s.reference.push_back({1.0, Eigen::VectorXd::Constant(1, 4.0), 0.5});
  validate(s);
  EXPECT_EQ(reference_size(s), 1);
  EXPECT_DOUBLE_EQ(reference_at(s, 0.0)[0], 1.0);
  EXPECT_DOUBLE_EQ(reference_at(s, 0.49)[0], 1.0);
  EXPECT_DOUBLE_EQ(reference_at(s, 50 * 0.01)[0], 2.0);
  EXPECT_DOUBLE_EQ(reference_at(s, 1.0)[0], 2.0);
  EXPECT_NEAR(reference_at(s, 1.25)[0], 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(reference_at(s, 1.5)[0], 4.0);
  EXPECT_DOUBLE_EQ(reference_at(s, 2.5)[0], 4.0);

  Scenario none{.duration = 1.0, .Ts = 0.1};
  EXPECT_EQ(reference_at(none, 0.5).size(), 0);
  Scenario zeros{.duration = 1.0, .Ts = 0.1};
  zeros.reference.push_back({0.5, Eigen::Vector2d(1.0, -1.0), 0.0});
  EXPECT_EQ(reference_at(zeros, 0.0), Eigen::Vector2d::Zero());
  EXPECT_EQ(reference_at(zeros, 0.5), Eigen::Vector2d(1.0, -1.0));
}

TEST(Scenario, OverlappingTorquePulsesAddAndLoadsMergeByNode) {
  Scenario s{.duration = 1.0, .Ts = 0.1};
  s.torque_pulses.push_back({0.0, 0.3, Eigen::Vector2d(1.0, 0.0)});
  s.torque_pulses.push_back({0.2, 0.3, Eigen::Vector2d(0.5, 2.0)});
  EXPECT_EQ(disturbance_torque_at(s, 0.1, 2), Eigen::Vector2d(1.0, 0.0));
  EXPECT_EQ(disturbance_torque_at(s, 0.2, 2), Eigen::Vector2d(1.5, 2.0));
  EXPECT_EQ(disturbance_torque_at(s, 0.3, 2), Eigen::Vector2d(0.5, 2.0));
  EXPECT_EQ(disturbance_torque_at(s, 0.5, 2), Eigen::Vector2d::Zero());
  EXPECT_THROW(disturbance_torque_at(s, 0.0, 1), std::invalid_argument);

  NodalLoad a{5, Eigen::Vector3d(1, 0, 0), Eigen::Vector3d::Zero()};
  NodalLoad b{3, Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0, 0, 1)};
  NodalLoad c{5, Eigen::Vector3d(0, 0, 2), Eigen::Vector3d(1, 0, 0)};
  s.load_pulses = {{0.0, 0.5, a}, {0.1, 0.2, b}, {0.2, 0.1, c}};
  EXPECT_EQ(loads_at(s, 0.6).size(), 0u);
  const auto at2 = loads_at(s, 0.2);
  ASSERT_EQ(at2.size(), 2u);
  EXPECT_EQ(at2[0].node, 5);
  EXPECT_EQ(at2[0].force, Eigen::Vector3d(1, 0, 2));
  EXPECT_EQ(at2[0].moment, Eigen::Vector3d(1, 0, 0));
  EXPECT_EQ(at2[1].node, 3);
  EXPECT_EQ(loads_at(s, 0.3).size(), 1u);  // b ends at 0.3 (half-open), c too
}

TEST(ScenarioJson, ParsesEverythingAndRoundTrips) {
  const json j = json::parse(R"({
    "name": "tip tap", "description": "a tap on the tip",
    "duration": 2.0, "Ts": 0.001,
    "reference": {"initial": [1.5], "changes": [{"t": 0.5, "value": [1.6]},
                                                 {"t": 1.0, "value": 1.7, "ramp": 0.5}]},
    "torque_pulses": [{"t_start": 0.1, "duration": 0.01, "torque": [1.0]}],
    "load_pulses": [{"t_start": 0.2, "duration": 0.05, "node": 5, "force": [0, 0, 1]}],
    "measurement_pulses": [{"t_start": 1.5, "duration": 0.25, "measurement": "q", "value": 0.03}]
  })");
  const Scenario s = scenario_from_json(j);
  EXPECT_EQ(s.name, "tip tap");
  EXPECT_EQ(s.description, "a tap on the tip");
  EXPECT_EQ(s.duration, 2.0);
  EXPECT_EQ(s.Ts, 0.001);
  ASSERT_EQ(s.reference.size(), 2u);
  EXPECT_EQ(s.reference[1].value[0], 1.7);
  EXPECT_EQ(s.reference[1].ramp, 0.5);
  ASSERT_EQ(s.torque_pulses.size(), 1u);
  EXPECT_EQ(s.torque_pulses[0].torque[0], 1.0);
  ASSERT_EQ(s.load_pulses.size(), 1u);
  EXPECT_EQ(s.load_pulses[0].load.node, 5);
  EXPECT_EQ(s.load_pulses[0].load.force, Eigen::Vector3d(0, 0, 1));
  EXPECT_EQ(s.load_pulses[0].load.moment, Eigen::Vector3d::Zero());
  ASSERT_EQ(s.measurement_pulses.size(), 1u);
  EXPECT_EQ(s.measurement_pulses[0].measurement, "q");
  EXPECT_EQ(s.measurement_pulses[0].value, 0.03);
  const std::vector<int> at = measurement_pulse_indices(s, {"u19", "q"});
  ASSERT_EQ(at, std::vector<int>{1});
  Eigen::VectorXd y = Eigen::Vector2d(1, 2);
  add_measurement_pulses(s, 1.6, at, y);
  EXPECT_EQ(y, Eigen::Vector2d(1, 2.03));
  add_measurement_pulses(s, 1.75, at, y);  // half-open: ended
  EXPECT_EQ(y, Eigen::Vector2d(1, 2.03));

  const Scenario back = scenario_from_json(scenario_to_json(s));
  EXPECT_EQ(scenario_to_json(back), scenario_to_json(s));
  EXPECT_EQ(back.reference[0].t, 0.5);
}

TEST(ScenarioJson, ErrorsNameTheField) {
  expect_field_error(json::array(), "scenario");
  expect_field_error(json{{"Ts", 0.01}}, "scenario.duration");
  expect_field_error(json{{"duration", 1.0}}, "scenario.Ts");
  expect_field_error(json{{"duration", "1"}, {"Ts", 0.01}}, "scenario.duration");
  expect_field_error(json{{"duration", 1.0}, {"Ts", 0.0}}, "scenario.Ts");
  expect_field_error(json{{"duration", 1.0}, {"Ts", -0.01}}, "scenario.Ts");
  expect_field_error(json{{"duration", -1.0}, {"Ts", 0.01}}, "scenario.duration");
  expect_field_error(json{{"duration", std::numeric_limits<double>::quiet_NaN()}, {"Ts", 0.01}},
                     "scenario.duration");
  expect_field_error(json{{"duration", 1e6}, {"Ts", 1e-3}}, "scenario.duration");  // 1e9 samples
  expect_field_error(json{{"duration", 1.0}, {"Ts", 0.01}, {"durations", 2}}, "scenario.durations");

  json j = base();
  j["torque_pulses"] = json::array({{{"t_start", 0.1}, {"duration", -0.01}, {"torque", {1.0}}}});
  expect_field_error(j, "scenario.torque_pulses[0].duration");
  j["torque_pulses"][0]["duration"] = std::numeric_limits<double>::quiet_NaN();
  expect_field_error(j, "scenario.torque_pulses[0].duration");
  j["torque_pulses"][0].erase("duration");
  expect_field_error(j, "scenario.torque_pulses[0].duration");
  j["torque_pulses"][0]["duration"] = 0.0;
  expect_field_error(j, "scenario.torque_pulses[0].duration");
  j["torque_pulses"][0]["duration"] = 0.01;
  j["torque_pulses"][0]["t_start"] = -1.0;
  expect_field_error(j, "scenario.torque_pulses[0].t_start");
  j["torque_pulses"][0]["t_start"] = 0.1;
  j["torque_pulses"][0]["torque"] = {1.0, "x"};
  expect_field_error(j, "scenario.torque_pulses[0].torque[1]");
  j["torque_pulses"][0]["torque"] = json::array();
  expect_field_error(j, "scenario.torque_pulses[0].torque");
  j["torque_pulses"][0]["torque"] = {1.0};
  j["torque_pulses"].push_back({{"t_start", 0.0}, {"duration", 0.1}, {"torque", {1.0, 2.0}}});
  expect_field_error(j, "scenario.torque_pulses[1].torque");
  j["torque_pulses"] = "none";
  expect_field_error(j, "scenario.torque_pulses");

  j = base();
  j["measurement_pulses"] = json::array({{{"t_start", 15}, {"duration", 5}, {"measurement", "q"}, {"value", 0.03}}});
  EXPECT_NO_THROW(scenario_from_json(j));
  j["measurement_pulses"][0]["value"] = "big";
  expect_field_error(j, "scenario.measurement_pulses[0].value");
  j["measurement_pulses"][0]["value"] = 0.03;
  j["measurement_pulses"][0]["measurement"] = 3;
  expect_field_error(j, "scenario.measurement_pulses[0].measurement");
  j["measurement_pulses"][0]["measurement"] = "";
  expect_field_error(j, "scenario.measurement_pulses[0].measurement");
  j["measurement_pulses"][0]["measurement"] = "q";
  j["measurement_pulses"][0]["duration"] = 0;
  expect_field_error(j, "scenario.measurement_pulses[0].duration");
  j["measurement_pulses"][0]["duration"] = 5;
  j["measurement_pulses"][0]["sensor"] = "q";
  expect_field_error(j, "scenario.measurement_pulses[0].sensor");

  j = base();
  j["load_pulses"] = json::array({{{"t_start", 0.1}, {"duration", 0.1}, {"node", 2.5},
                                   {"force", {0, 0, 1}}}});
  expect_field_error(j, "scenario.load_pulses[0].node");
  j["load_pulses"][0]["node"] = 0;
  expect_field_error(j, "scenario.load_pulses[0].node");
  j["load_pulses"][0]["node"] = 5;
  j["load_pulses"][0]["force"] = {0, 1};
  expect_field_error(j, "scenario.load_pulses[0].force");
  j["load_pulses"][0].erase("force");
  expect_field_error(j, "scenario.load_pulses[0]");
  j["load_pulses"][0]["moment"] = {0, 0, 1};
  EXPECT_NO_THROW(scenario_from_json(j));

  j = base();
  j["reference"] = {{"changes", {{{"t", 0.5}, {"value", {1.0}}}, {{"t", 0.4}, {"value", {2.0}}}}}};
  expect_field_error(j, "scenario.reference.changes[1].t");
  j["reference"]["changes"][1]["t"] = 0.6;
  j["reference"]["changes"][0]["ramp"] = 0.2;  // ends at 0.7, after the next change
  expect_field_error(j, "scenario.reference.changes[1].t");
  j["reference"]["changes"][0]["ramp"] = -0.2;
  expect_field_error(j, "scenario.reference.changes[0].ramp");
  j["reference"]["changes"][0]["ramp"] = 0.1;
  j["reference"]["changes"][1]["value"] = {1.0, 2.0};
  expect_field_error(j, "scenario.reference.changes[1].value");
  j["reference"]["changes"][1].erase("value");
  expect_field_error(j, "scenario.reference.changes[1].value");
  j["reference"]["changes"][1]["value"] = {1.0};
  j["reference"]["initial"] = {0.0, 0.0};
  expect_field_error(j, "scenario.reference.changes[0].value");
  j["reference"]["initial"] = {0.0};
  j["reference"]["typo"] = 1;
  expect_field_error(j, "scenario.reference.typo");
  j["reference"].erase("typo");
  EXPECT_NO_THROW(scenario_from_json(j));
}

TEST(ScenarioJson, ExampleMessage) {
  json j = base();
  j["torque_pulses"] = json::array({{{"t_start", 0.1}, {"duration", -0.01}, {"torque", 1.0}}});
  try {
    scenario_from_json(j);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "scenario.torque_pulses[0].duration: must be > 0, got -0.01");
  }
}

}  // namespace test_scenario
}  // namespace flexlab
