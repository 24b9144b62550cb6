// PlanarTrajectory: velocities and accelerations against central differences of the
// positions and velocities; continuity and rest at every segment boundary; the circle
// on its circle, starting where the path is, a whole turn closing, clockwise turns;
// the trapezoid's peak speed d / (D (1 − f)) and constant ramps; hold; holding after
// the end; the θ sinusoid; validation and JSON errors naming the field; JSON round trip.
#include "hardware/planar_trajectory.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

namespace flexlab {
namespace test_planar_trajectory {

using Eigen::Vector2d;
using Eigen::VectorXd;
using nlohmann::json;

constexpr double kPi = std::numbers::pi;

PathSegment cubic(Vector2d to, double duration) {
  PathSegment s;
  s.kind = PathSegment::Kind::cubic;
  s.to = to;
  s.duration = duration;
  return s;
}

PathSegment trapezoid(Vector2d to, double duration, double accel_fraction) {
  PathSegment s;
  s.kind = PathSegment::Kind::trapezoid;
  s.to = to;
  s.duration = duration;
  s.accel_fraction = accel_fraction;
  return s;
}

PathSegment circle(Vector2d center, double turns, double duration) {
  PathSegment s;
  s.kind = PathSegment::Kind::circle;
  s.center = center;
  s.turns = turns;
  s.duration = duration;
  return s;
}

PathSegment hold(double duration) {
  PathSegment s;
  s.kind = PathSegment::Kind::hold;
  s.duration = duration;
  return s;
}

/// Thesis ch. 7 trajectory 1: cubic out to (0.1, 0), one counter-clockwise turn about
/// the origin, cubic back, hold; θ a sinusoid.
PlanarTrajectory circle_trajectory() {
  PlanarTrajectory t;
  t.segments = {cubic({0.1, 0}, 2), circle({0, 0}, 1, 8), cubic({0, 0}, 2), hold(1)};
  t.theta0 = 0.05;
  t.theta_amplitude = 0.2;
  t.theta_period = 4;
  t.theta_phase = 0.3;
  return t;
}

/// Thesis ch. 7 trajectory 2: four trapezoidal straight moves round a square.
PlanarTrajectory trapezoid_trajectory() {
  PlanarTrajectory t;
  t.segments = {trapezoid({0.1, 0}, 3, 0.25), trapezoid({0.1, 0.1}, 3, 0.5),
                trapezoid({0, 0.1}, 3, 0.1), trapezoid({0, 0}, 3, 0.25)};
  t.theta_amplitude = 0.15;
  t.theta_period = 6;
  return t;
}

/// Times where the reference's acceleration may jump: segment boundaries and the
/// trapezoids' ramp ends (written here from the definitions).
std::vector<double> kinks(const PlanarTrajectory& t) {
  std::vector<double> k{0.0};
  double t0 = 0;
  for (const PathSegment& s : t.segments) {
    if (s.kind == PathSegment::Kind::trapezoid) {
      k.push_back(t0 + s.accel_fraction * s.duration);
      k.push_back(t0 + s.duration - s.accel_fraction * s.duration);
    }
    t0 += s.duration;
    k.push_back(t0);
  }
  return k;
}

bool near_a_kink(const PlanarTrajectory& t, double tau, double distance) {
  for (double k : kinks(t))
    if (std::abs(tau - k) <= distance) return true;
  return false;
}

Vector2d position(const VectorXd& r) { return r.head<2>(); }
Vector2d velocity(const VectorXd& r) { return r.segment<2>(3); }
Vector2d acceleration(const VectorXd& r) { return r.segment<2>(6); }

void expect_field_error(const json& j, const std::string& field) {
  try {
    planar_trajectory_from_json(j);
    ADD_FAILURE() << "no error for " << j.dump() << ", expected one on " << field;
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind(field + ":", 0), 0u) << "message: " << msg << "\nexpected field: " << field;
  }
}

/// The JSON example of planar_trajectory.h.
json header_example() {
  return json::parse(R"({ "start": [0, 0],
    "segments": [ {"kind": "cubic", "to": [0.1, 0], "duration": 2},
                  {"kind": "circle", "center": [0, 0], "turns": 1, "duration": 8},
                  {"kind": "trapezoid", "to": [0, 0], "duration": 2, "accel_fraction": 0.25},
                  {"kind": "hold", "duration": 1} ],
    "theta": {"offset": 0, "amplitude": 0.2, "period": 4, "phase": 0} })");
}

TEST(PlanarTrajectory, LabelsNameTheNineEntries) {
  EXPECT_EQ(kPlanarReferenceSize, 9);
  EXPECT_EQ(planar_reference_labels(),
            (std::vector<std::string>{"x", "y", "theta", "vx", "vy", "omega", "ax", "ay", "alpha"}));
}

TEST(PlanarTrajectory, RatesAreCentralDifferencesOfThePositions) {
  const double h = 1e-4;
  for (const PlanarTrajectory& t : {circle_trajectory(), trapezoid_trajectory()}) {
    validate(t);
    int checked = 0;
    const double end = path_duration(t) + 1.0;  // and a second after the end
    for (double tau = 0.0; tau < end; tau += 0.00731) {
      if (near_a_kink(t, tau, 3 * h)) continue;
      ++checked;
      const VectorXd r = planar_reference_at(t, tau);
      const VectorXd plus = planar_reference_at(t, tau + h), minus = planar_reference_at(t, tau - h);
      const VectorXd d = (plus - minus) / (2 * h);
      for (int i = 0; i < 3; ++i) {
        EXPECT_NEAR(r[3 + i], d[i], 1e-8) << "rate of entry " << i << " at t = " << tau;
        EXPECT_NEAR(r[6 + i], d[3 + i], 1e-8) << "rate of entry " << 3 + i << " at t = " << tau;
      }
    }
    EXPECT_GT(checked, 1500);
  }
}

TEST(PlanarTrajectory, SegmentsMeetAtRestAtEveryBoundary) {
  for (const PlanarTrajectory& t : {circle_trajectory(), trapezoid_trajectory()}) {
    Vector2d expected = t.start;
    double tb = 0;
    for (const PathSegment& s : t.segments) {
      tb += s.duration;
      if (s.kind != PathSegment::Kind::hold && s.kind != PathSegment::Kind::circle) expected = s.to;
      const VectorXd before = planar_reference_at(t, tb - 1e-9), at = planar_reference_at(t, tb),
                     after = planar_reference_at(t, tb + 1e-9);
      EXPECT_LT((position(at) - expected).norm(), 1e-12) << "t = " << tb;
      EXPECT_LT((position(before) - position(at)).norm(), 1e-12) << "t = " << tb;
      EXPECT_LT((position(after) - position(at)).norm(), 1e-12) << "t = " << tb;
      EXPECT_LT(velocity(before).norm(), 1e-8) << "t = " << tb;
      EXPECT_LT(velocity(at).norm(), 1e-8) << "t = " << tb;
      EXPECT_LT(velocity(after).norm(), 1e-8) << "t = " << tb;
    }
  }
}

TEST(PlanarTrajectory, CubicIsTheThirdOrderPolynomial) {
  const PlanarTrajectory t = circle_trajectory();
  // s(u) = 3u² − 2u³ over 2 s from (0, 0) to (0.1, 0).
  for (double u = 0.0; u < 1.0; u += 0.01) {
    const VectorXd r = planar_reference_at(t, 2.0 * u);
    EXPECT_NEAR(r[0], 0.1 * (3 * u * u - 2 * u * u * u), 1e-15);
    EXPECT_NEAR(r[3], 0.1 * (6 * u - 6 * u * u) / 2.0, 1e-15);
    EXPECT_NEAR(r[6], 0.1 * (6 - 12 * u) / 4.0, 1e-15);
    EXPECT_EQ(r[1], 0.0);
  }
  EXPECT_NEAR(planar_reference_at(t, 1.0)[3], 1.5 * 0.1 / 2.0, 1e-15);  // peak speed 1.5 d / D
}

TEST(PlanarTrajectory, CircleStartsWhereThePathIsAndStaysOnItsCircle) {
  const PlanarTrajectory t = circle_trajectory();
  // The circle begins at t = 2 at (0.1, 0): radius 0.1 about the origin.
  EXPECT_LT((position(planar_reference_at(t, 2.0)) - Vector2d(0.1, 0)).norm(), 1e-15);
  for (double tau = 2.0; tau <= 10.0; tau += 0.01) {
    const VectorXd r = planar_reference_at(t, tau);
    EXPECT_NEAR(position(r).norm(), 0.1, 1e-12) << "t = " << tau;
    EXPECT_NEAR(position(r).dot(velocity(r)), 0.0, 1e-12);  // tangent
    // Speed r φ̇ with φ = 2π s(u), u = (t − 2) / 8.
    const double u = (tau - 2.0) / 8.0;
    EXPECT_NEAR(velocity(r).norm(), 0.1 * 2 * kPi * 6 * u * (1 - u) / 8.0, 1e-14);
    if (u > 0.01 && u < 0.99) {
      EXPECT_GT(position(r).x() * r[4] - position(r).y() * r[3], 0.0);  // counter-clockwise
    }
  }
  // Half-way (s = 1/2) it is opposite its start; after the turn back at the start.
  EXPECT_LT((position(planar_reference_at(t, 6.0)) - Vector2d(-0.1, 0)).norm(), 1e-12);
  EXPECT_LT((position(planar_reference_at(t, 10.0)) - Vector2d(0.1, 0)).norm(), 1e-12);

  // Off-origin centre, clockwise half turn: the next segment begins at the far side.
  PlanarTrajectory u;
  u.start = {0.2, 0.1};
  u.segments = {hold(1), circle({0.2, 0.3}, -0.5, 4), cubic({0, 0}, 2)};
  validate(u);
  for (double tau = 1.0; tau <= 5.0; tau += 0.01) {
    EXPECT_NEAR((position(planar_reference_at(u, tau)) - Vector2d(0.2, 0.3)).norm(), 0.2, 1e-12);
  }
  EXPECT_LT(planar_reference_at(u, 1.5).x(), 0.2);  // clockwise from the bottom: to the left
  EXPECT_LT((position(planar_reference_at(u, 5.0)) - Vector2d(0.2, 0.5)).norm(), 1e-12);
  EXPECT_LT((position(planar_reference_at(u, 6.0)) - Vector2d(0.1, 0.25)).norm(), 1e-12);
}

TEST(PlanarTrajectory, TrapezoidHasItsAnalyticPeakSpeedAndConstantRamps) {
  PlanarTrajectory t;
  t.start = {0.1, -0.2};
  const Vector2d to(0.4, 0.2);  // distance 0.5
  const double D = 2.0, f = 0.25, d = 0.5, ta = f * D;
  t.segments = {trapezoid(to, D, f), trapezoid(t.start, D, 0.5)};
  validate(t);
  const double peak = d / (D * (1 - f));  // 1/3 m/s
  const double accel = peak / ta;
  const Vector2d e = (to - t.start) / d;
  for (double tau = 0.001; tau < D; tau += 0.001) {
    const VectorXd r = planar_reference_at(t, tau);
    const Vector2d along = position(r) - t.start;
    EXPECT_NEAR(along.x() * e.y() - along.y() * e.x(), 0.0, 1e-15);  // on the straight line
    if (tau < ta - 1e-9) {
      EXPECT_LT((acceleration(r) - accel * e).norm(), 1e-13);
      EXPECT_NEAR(along.norm(), 0.5 * accel * tau * tau, 1e-14);
    } else if (tau > ta + 1e-9 && tau < D - ta - 1e-9) {
      EXPECT_NEAR(velocity(r).norm(), peak, 1e-14);
      EXPECT_LT(acceleration(r).norm(), 1e-15);
    } else if (tau > D - ta + 1e-9) {
      EXPECT_LT((acceleration(r) + accel * e).norm(), 1e-13);
    }
  }
  EXPECT_NEAR((position(planar_reference_at(t, ta)) - t.start).norm(), 0.5 * accel * ta * ta, 1e-14);
  EXPECT_LT((position(planar_reference_at(t, D)) - to).norm(), 1e-15);
  // accel_fraction 0.5: a triangle, peak 2 d / D at mid-way.
  EXPECT_NEAR(velocity(planar_reference_at(t, D + D / 2)).norm(), 2 * d / D, 1e-14);
  EXPECT_LT((position(planar_reference_at(t, 2 * D)) - t.start).norm(), 1e-15);
}

TEST(PlanarTrajectory, HoldKeepsThePositionAndTheEndIsHeld) {
  const PlanarTrajectory t = circle_trajectory();  // hold over [12, 13], then the end
  for (double tau : {12.0, 12.3, 12.999, 13.0, 14.0, 100.0, 1e6}) {
    const VectorXd r = planar_reference_at(t, tau);
    EXPECT_LT(position(r).norm(), 1e-15) << "t = " << tau;
    EXPECT_EQ(velocity(r), Vector2d::Zero()) << "t = " << tau;
    EXPECT_EQ(acceleration(r), Vector2d::Zero()) << "t = " << tau;
  }
  PlanarTrajectory h;
  h.start = {0.03, -0.04};
  h.segments = {hold(2)};
  for (double tau : {0.0, 1.0, 2.0, 5.0}) {
    const VectorXd r = planar_reference_at(h, tau);
    EXPECT_EQ(position(r), h.start);
    EXPECT_EQ(velocity(r), Vector2d::Zero());
  }
  EXPECT_DOUBLE_EQ(path_duration(t), 13.0);
  EXPECT_EQ(path_duration(PlanarTrajectory{}), 0.0);
  // No segments: the start, held.
  EXPECT_EQ(position(planar_reference_at(PlanarTrajectory{}, 3.0)), Vector2d::Zero());
}

TEST(PlanarTrajectory, ThetaIsTheSinusoidWithItsDerivatives) {
  const PlanarTrajectory t = circle_trajectory();
  const double w = 2 * kPi / 4.0;
  for (double tau = 0.0; tau < 20.0; tau += 0.0371) {  // also after the path's end
    const VectorXd r = planar_reference_at(t, tau);
    EXPECT_NEAR(r[2], 0.05 + 0.2 * std::sin(w * tau + 0.3), 1e-15);
    EXPECT_NEAR(r[5], 0.2 * w * std::cos(w * tau + 0.3), 1e-15);
    EXPECT_NEAR(r[8], -0.2 * w * w * std::sin(w * tau + 0.3), 1e-14);
  }
  PlanarTrajectory c;
  c.theta0 = -0.4;
  for (double tau : {0.0, 0.7, 3.0}) {
    const VectorXd r = planar_reference_at(c, tau);
    EXPECT_EQ(r[2], -0.4);
    EXPECT_EQ(r[5], 0.0);
    EXPECT_EQ(r[8], 0.0);
  }
}

TEST(PlanarTrajectory, BeforeTheStartIsTheStart) {
  const PlanarTrajectory t = circle_trajectory();
  EXPECT_EQ(planar_reference_at(t, -1.0), planar_reference_at(t, 0.0));
  EXPECT_EQ(planar_reference_at(t, -1e9), planar_reference_at(t, 0.0));
  EXPECT_THROW(planar_reference_at(t, std::nan("")), std::invalid_argument);
}

TEST(PlanarTrajectory, OutParameterIsSizedOnceAndReused) {
  const PlanarTrajectory t = trapezoid_trajectory();
  VectorXd out;
  planar_reference_at(t, 0.5, out);
  ASSERT_EQ(out.size(), kPlanarReferenceSize);
  const double* data = out.data();
  for (double tau = 0; tau < 14; tau += 0.1) {
    planar_reference_at(t, tau, out);
    EXPECT_EQ(out.data(), data);
    EXPECT_EQ(out, planar_reference_at(t, tau));
  }
}

TEST(PlanarTrajectory, ValidationErrorsNameTheField) {
  json j = header_example();
  j["segments"][1]["duration"] = -1;
  expect_field_error(j, "trajectory.segments[1].duration");
  try {
    planar_trajectory_from_json(j);
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "trajectory.segments[1].duration: must be > 0, got -1");
  }
  j = header_example();
  j["segments"][0]["duration"] = 0;
  expect_field_error(j, "trajectory.segments[0].duration");

  j = header_example();
  j["segments"][2]["accel_fraction"] = 0.7;
  try {
    planar_trajectory_from_json(j);
    ADD_FAILURE() << "accel_fraction 0.7 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "trajectory.segments[2].accel_fraction: must be in (0, 0.5], got 0.7");
  }
  j["segments"][2]["accel_fraction"] = 0.0;
  expect_field_error(j, "trajectory.segments[2].accel_fraction");
  j["segments"][2]["accel_fraction"] = 0.5;  // the triangle is allowed
  EXPECT_NO_THROW(planar_trajectory_from_json(j));

  j = header_example();
  j["segments"][1]["turns"] = 0;
  expect_field_error(j, "trajectory.segments[1].turns");
  j["segments"][1]["turns"] = -2;  // clockwise is fine
  EXPECT_NO_THROW(planar_trajectory_from_json(j));
  j["segments"][1]["center"] = {0.1, 0};  // the point where the circle starts: radius 0
  expect_field_error(j, "trajectory.segments[1].center");

  for (double period : {0.0, -4.0}) {
    j = header_example();
    j["theta"]["period"] = period;
    expect_field_error(j, "trajectory.theta.period");
  }

  // Unknown fields, at every level and per kind.
  j = header_example();
  j["speed"] = 1;
  expect_field_error(j, "trajectory.speed");
  j = header_example();
  j["segments"][1]["radius"] = 0.1;
  expect_field_error(j, "trajectory.segments[1].radius");
  j = header_example();
  j["segments"][0]["accel_fraction"] = 0.25;  // not a cubic's
  expect_field_error(j, "trajectory.segments[0].accel_fraction");
  j = header_example();
  j["segments"][3]["to"] = {0, 0};  // not a hold's
  expect_field_error(j, "trajectory.segments[3].to");
  j = header_example();
  j["theta"]["frequency"] = 1;
  expect_field_error(j, "trajectory.theta.frequency");

  // Kinds, types and shapes.
  j = header_example();
  j["segments"][2]["kind"] = "spiral";
  expect_field_error(j, "trajectory.segments[2].kind");
  j["segments"][2].erase("kind");
  expect_field_error(j, "trajectory.segments[2].kind");
  j = header_example();
  j["segments"][0].erase("to");
  expect_field_error(j, "trajectory.segments[0].to");
  j = header_example();
  j["segments"][0]["to"] = {0.1, 0, 0};
  expect_field_error(j, "trajectory.segments[0].to");
  j["segments"][0]["to"] = json::array({0.1, "0"});
  expect_field_error(j, "trajectory.segments[0].to[1]");
  j = header_example();
  j["segments"][3].erase("duration");
  expect_field_error(j, "trajectory.segments[3].duration");
  j = header_example();
  j["segments"][3]["duration"] = "1";
  expect_field_error(j, "trajectory.segments[3].duration");
  j = header_example();
  j["start"] = "origin";
  expect_field_error(j, "trajectory.start");
  j = header_example();
  j["segments"] = json::object();
  expect_field_error(j, "trajectory.segments");
  j.erase("segments");
  expect_field_error(j, "trajectory.segments");
  expect_field_error(json::array(), "trajectory");

  // validate() on the struct, under the caller's path.
  PlanarTrajectory t = circle_trajectory();
  t.segments[2].to.y() = std::nan("");
  try {
    validate(t, "scenario.trajectory");
    ADD_FAILURE() << "NaN accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("scenario.trajectory.segments[2].to[1]:", 0), 0u) << e.what();
  }
  t = circle_trajectory();
  t.theta_phase = HUGE_VAL;
  EXPECT_THROW(validate(t), std::invalid_argument);
}

TEST(PlanarTrajectory, HeaderExampleParses) {
  const PlanarTrajectory t = planar_trajectory_from_json(header_example());
  ASSERT_EQ(t.segments.size(), 4u);
  EXPECT_EQ(t.segments[1].kind, PathSegment::Kind::circle);
  EXPECT_EQ(t.segments[2].kind, PathSegment::Kind::trapezoid);
  EXPECT_DOUBLE_EQ(path_duration(t), 13.0);
  EXPECT_EQ(t.theta_amplitude, 0.2);
  EXPECT_EQ(t.theta_period, 4.0);
  // Defaults: turns 1, accel_fraction 0.25, start (0, 0), θ constant 0.
  const PlanarTrajectory d = planar_trajectory_from_json(json::parse(
      R"({"segments": [{"kind": "circle", "center": [0, 0.1], "duration": 3},
                       {"kind": "trapezoid", "to": [0, 0.2], "duration": 1}]})"));
  EXPECT_EQ(d.segments[0].turns, 1.0);
  EXPECT_EQ(d.segments[1].accel_fraction, 0.25);
  EXPECT_EQ(d.start, Vector2d::Zero());
  EXPECT_EQ(d.theta_amplitude, 0.0);
}

TEST(PlanarTrajectory, JsonRoundTripGivesTheSameReference) {
  PlanarTrajectory t;
  t.start = {0.012345678901234, -0.1 / 3};
  t.segments = {cubic({0.1, 0.0}, 2.0), circle({0.0, 0.01}, 1.25, 7.3), trapezoid({-0.05, 0.07}, 2.2, 0.3),
                hold(0.7), circle({-0.05, 0.0}, -0.5, 3.1)};
  t.theta0 = 0.1;
  t.theta_amplitude = 0.2 / 7;
  t.theta_period = 3.3;
  t.theta_phase = -0.4;
  validate(t);
  const json text = json::parse(planar_trajectory_to_json(t).dump());
  const PlanarTrajectory back = planar_trajectory_from_json(text);
  ASSERT_EQ(back.segments.size(), t.segments.size());
  EXPECT_EQ(planar_trajectory_to_json(back), planar_trajectory_to_json(t));
  for (double tau = -0.5; tau < path_duration(t) + 2; tau += 0.0173) {
    EXPECT_EQ(planar_reference_at(back, tau), planar_reference_at(t, tau)) << "t = " << tau;
  }
}

TEST(PlanarTrajectory, ARepeatingPathStartsOverAndMustEndAtItsStart) {
  PlanarTrajectory t;
  t.start = Vector2d(0.0, 0.0);
  t.segments = {cubic(Vector2d(0.1, 0.0), 2.0), circle(Vector2d(0.0, 0.0), 1.0, 4.0), cubic(Vector2d(0.0, 0.0), 2.0)};
  t.theta_amplitude = 0.2;
  t.theta_period = 3.0;
  t.repeat = true;
  validate(t);
  const double D = path_duration(t);
  for (double tau : {0.3, 1.7, 2.5, 5.9, 7.2}) {
    const Eigen::VectorXd a = planar_reference_at(t, tau), b = planar_reference_at(t, tau + 3 * D);
    for (int k : {0, 1, 3, 4, 6, 7}) EXPECT_NEAR(a[k], b[k], 1e-12) << "tau " << tau << " entry " << k;
    // θ runs on its own clock: at τ + 3D (24 s, 8 periods of 3 s) it is the same, at τ + D not.
    EXPECT_NEAR(a[2], b[2], 1e-12);
    EXPECT_GT(std::abs(a[2] - planar_reference_at(t, tau + D)[2]), 1e-3);
  }
  t.segments.pop_back();  // now it ends on the circle, not at its start
  try {
    validate(t);
    FAIL() << "a path that does not close was allowed to repeat";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("trajectory.repeat:", 0), 0u) << e.what();
  }
}

}  // namespace test_planar_trajectory
}  // namespace flexlab
