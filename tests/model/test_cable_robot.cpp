// The cable robot's kinematics (model/cable_robot.h) against oracles that do not
// use the code under test's own derivatives: the structure matrix against central
// difference quotients of the cable lengths (S = −(∂ℓ/∂p)ᵀ, by virtual work), the
// tangent construction against its defining properties (tangent points on the two
// circles, the cable perpendicular to both radii, the moment arm s·r), a rotation in
// place winding exactly r·δ on the rim, the thesis's eq. 7-3 with r = r_p (cable
// ∥ c − p), and forward kinematics recovering the pose whose motor angles it is given.
// Besides the Feriba-3 (r = r_p) two robots with r ≠ r_p exercise the general
// external tangent.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <random>
#include <stdexcept>
#include <string>

#include "model/cable_robot.h"
#include "model/json_fields.h"
#include "test_support.h"

using namespace flexlab;
using flexlab::test::config_path;

namespace test_cable_robot {

CableRobot feriba() { return load_cable_robot(config_path("robots/feriba3.json")); }

// The Feriba-3 frame with a rim and a pulley of different radii.
CableRobot unequal(double r, double rp) {
  CableRobot robot = feriba();
  robot.radius = r;
  robot.pulley_radius = rp;
  return robot;
}

std::vector<CableRobot> robots() { return {feriba(), unequal(0.03, 0.012), unequal(0.02, 0.05)}; }

// Poses in the thesis's workspace: |x|, |y| ≤ 0.15 m, |θ| ≤ 0.35 rad.
std::vector<Eigen::Vector3d> random_poses(int n, unsigned seed = 7) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> xy(-0.15, 0.15), th(-0.35, 0.35);
  std::vector<Eigen::Vector3d> poses = {Eigen::Vector3d::Zero()};
  for (int k = 1; k < n; ++k) poses.emplace_back(xy(gen), xy(gen), th(gen));
  return poses;
}

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

nlohmann::json feriba_json() { return json_load_file(config_path("robots/feriba3.json")); }

// The message of the std::invalid_argument that parsing j throws ("" if none).
std::string parse_error(const nlohmann::json& j) {
  try {
    cable_robot_from_json(j);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(CableRobotConfig, LoadsTheFeriba3) {
  const CableRobot r = feriba();
  EXPECT_EQ(r.name, "feriba3");
  EXPECT_FALSE(r.description.empty());
  EXPECT_EQ(r.num_cables(), 4);
  EXPECT_DOUBLE_EQ(r.mass, 0.1);
  EXPECT_DOUBLE_EQ(r.inertia, 4.5e-5);
  EXPECT_DOUBLE_EQ(r.radius, 0.03);
  EXPECT_DOUBLE_EQ(r.pulley_radius, 0.03);
  EXPECT_EQ(r.rim_side, (std::vector<int>{1, -1, 1, -1}));
  EXPECT_DOUBLE_EQ(r.tension_min, 0.5);
  EXPECT_DOUBLE_EQ(r.tension_max, 3.5);
  EXPECT_DOUBLE_EQ(r.torque_limit, 0.105);
  EXPECT_DOUBLE_EQ(r.cable_EA, 5000);
  // The thesis's moves (a 0.1 m circle about the centre, a 0.1 m square, θ up to
  // ±0.35 rad) and the whole ±0.15 m test grid lie inside the frame.
  EXPECT_TRUE(inside_frame(r, r.home));
  for (double a = 0; a < 2 * M_PI; a += 0.1) {
    EXPECT_TRUE(inside_frame(r, Eigen::Vector3d(0.1 * std::cos(a), 0.1 * std::sin(a), 0.35)));
  }
  for (double x : {-0.15, 0.15}) {
    for (double y : {-0.15, 0.15}) EXPECT_TRUE(inside_frame(r, Eigen::Vector3d(x, y, -0.35)));
  }
  // The disc (r = 0.03) touches the inner edge at 0.27.
  EXPECT_TRUE(inside_frame(r, Eigen::Vector3d(0.269, 0, 0)));
  EXPECT_FALSE(inside_frame(r, Eigen::Vector3d(0.271, 0, 0)));
  EXPECT_FALSE(inside_frame(r, Eigen::Vector3d(0, -0.271, 0)));
}

TEST(CableRobotConfig, ErrorsNameTheField) {
  auto contains = [](const std::string& msg, const std::string& what) {
    return msg.find(what) != std::string::npos;
  };
  EXPECT_EQ(parse_error(feriba_json()), "");

  nlohmann::json j = feriba_json();
  j.erase("mass");
  EXPECT_TRUE(contains(parse_error(j), "robot.mass: missing")) << parse_error(j);

  j = feriba_json();
  j["mass"] = "heavy";
  EXPECT_TRUE(contains(parse_error(j), "robot.mass: expected a number")) << parse_error(j);

  j = feriba_json();
  j["inertia"] = -1;
  EXPECT_TRUE(contains(parse_error(j), "robot.inertia: must be > 0")) << parse_error(j);

  j = feriba_json();
  j["rim_side"] = {1, -1, 1};
  EXPECT_TRUE(contains(parse_error(j), "robot.rim_side: expected 4 entries")) << parse_error(j);

  j = feriba_json();
  j["rim_side"][1] = 2;
  EXPECT_TRUE(contains(parse_error(j), "robot.rim_side[1]: must be +1 or -1")) << parse_error(j);

  j = feriba_json();
  j["pulleys"][2] = {0.3};
  EXPECT_TRUE(contains(parse_error(j), "robot.pulleys[2]: expected 2 numbers")) << parse_error(j);

  j = feriba_json();
  j["pulleys"][1] = {0.04, 0.02};  // 0.045 m from the centre < r + r_p = 0.06
  EXPECT_TRUE(contains(parse_error(j), "robot.pulleys[1]: overlaps the disc")) << parse_error(j);

  j = feriba_json();
  j["pulleys"] = {{0.35, 0.35}, {-0.35, 0.35}};
  EXPECT_TRUE(contains(parse_error(j), "robot.pulleys: expected an array of at least 3")) << parse_error(j);

  j = feriba_json();
  j["cable_ea"] = 5000;
  EXPECT_TRUE(contains(parse_error(j), "robot.cable_ea: unknown field")) << parse_error(j);

  j = feriba_json();
  j["frame_max"] = {0.3, -0.5};
  EXPECT_TRUE(contains(parse_error(j), "robot.frame_max")) << parse_error(j);

  j = feriba_json();
  j["tension_max"] = 0.2;
  EXPECT_TRUE(contains(parse_error(j), "robot.tension_max")) << parse_error(j);

  j = feriba_json();
  j["home"] = {0.29, 0, 0};
  EXPECT_TRUE(contains(parse_error(j), "robot.home")) << parse_error(j);

  EXPECT_THROW(load_cable_robot(config_path("robots/no_such_robot.json")), std::invalid_argument);
}

// Where each cable touches the two circles: the rim point on the rim, the pulley
// point on the pulley, the straight part perpendicular to both radii (a tangent of
// both circles), of length free_length along u, with the moment (a − p) × u = s r;
// and both tangent points on the same side of the cable (an external tangent).
TEST(CableGeometry, TangentPointsAreOnBothCirclesAndTangent) {
  double worst = 0;
  for (const CableRobot& robot : robots()) {
    for (const Eigen::Vector3d& pose : random_poses(60)) {
      const CableGeometry g = cable_geometry(robot, pose);
      const Eigen::Vector2d p = pose.head<2>();
      for (int i = 0; i < robot.num_cables(); ++i) {
        const Eigen::Vector2d a = g.rim_point.col(i), b = g.pulley_point.col(i), u = g.direction.col(i);
        const Eigen::Vector2d ra = a - p, rb = b - robot.pulleys[i];
        const double errs[] = {
            std::abs(u.norm() - 1),
            std::abs(ra.norm() - robot.radius),
            std::abs(rb.norm() - robot.pulley_radius),
            std::abs(ra.dot(u)),
            std::abs(rb.dot(u)),
            (b - a - g.free_length[i] * u).norm(),
            std::abs(cross2(ra, u) - robot.rim_side[i] * robot.radius),
            std::abs(cross2(rb, u) - robot.rim_side[i] * robot.pulley_radius),  // same side
        };
        for (double e : errs) worst = std::max(worst, e);
        EXPECT_GT(g.free_length[i], 0);
        EXPECT_GT(g.length[i], g.free_length[i]);  // plus the wraps
      }
    }
  }
  EXPECT_LT(worst, 1e-14);
}

// Virtual work: the tensions' wrench is S T with S = −(∂ℓ/∂p)ᵀ. Central differences
// (h = 1e-6 m or rad: truncation ~h² ℓ''' ≈ 1e-11, rounding ~1e-16/h = 1e-10).
TEST(CableGeometry, StructureMatrixIsMinusTheTransposedLengthJacobian) {
  const double h = 1e-6;
  for (const CableRobot& robot : robots()) {
    double worst = 0;
    for (const Eigen::Vector3d& pose : random_poses(200)) {
      const Eigen::MatrixXd S = structure_matrix(robot, pose);
      ASSERT_EQ(S.rows(), 3);
      ASSERT_EQ(S.cols(), 4);
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d dp = h * Eigen::Vector3d::Unit(k);
        const Eigen::VectorXd dl =
            (cable_lengths(robot, pose + dp) - cable_lengths(robot, pose - dp)) / (2 * h);
        worst = std::max(worst, (S.row(k).transpose() + dl).cwiseAbs().maxCoeff());
      }
    }
    std::printf("S vs -(dl/dp)^T, r = %.3f m, r_p = %.3f m: max difference %.2e over 200 poses\n", robot.radius,
                robot.pulley_radius, worst);
    EXPECT_LT(worst, 1e-8) << "r = " << robot.radius << ", r_p = " << robot.pulley_radius;
  }
}

// Turning the disc in place by δ winds (s = +1) or unwinds exactly r δ of cable on
// its rim and changes nothing else, whatever r_p: Δℓ = −s r δ, for finite δ.
TEST(CableGeometry, RotationInPlaceWindsTheRim) {
  for (const CableRobot& robot : robots()) {
    for (const Eigen::Vector3d& pose : random_poses(30)) {
      const double delta = 0.3;
      const Eigen::VectorXd dl =
          cable_lengths(robot, pose + Eigen::Vector3d(0, 0, delta)) - cable_lengths(robot, pose);
      for (int i = 0; i < robot.num_cables(); ++i) {
        EXPECT_NEAR(dl[i], -robot.rim_side[i] * robot.radius * delta, 1e-15);
      }
    }
  }
}

// With r = r_p the cable is parallel to c − p (the thesis's remark), and S is eq. 7-3:
// columns [cos η_i; sin η_i; ±r] with η_i the angle of c_i − p.
TEST(CableGeometry, EqualRadiiGiveTheThesisStructureMatrix) {
  const CableRobot robot = feriba();
  for (const Eigen::Vector3d& pose : random_poses(100)) {
    const Eigen::MatrixXd S = structure_matrix(robot, pose);
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector2d d = robot.pulleys[i] - pose.head<2>();
      const double eta = std::atan2(d.y(), d.x());
      EXPECT_NEAR(S(0, i), std::cos(eta), 1e-15);
      EXPECT_NEAR(S(1, i), std::sin(eta), 1e-15);
      EXPECT_DOUBLE_EQ(S(2, i), robot.rim_side[i] * robot.radius);
    }
  }
  const double signs[] = {1, -1, 1, -1};  // eq. 7-3's third row r, −r, r, −r
  const Eigen::MatrixXd S = structure_matrix(robot, robot.home);
  for (int i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(S(2, i), signs[i] * 0.03);
}

// Force closure at home: S has rank 3 and its kernel is positive (all tensions can be
// raised together without moving the disc); for our square frame it is ∝ [1, 1, 1, 1].
TEST(CableGeometry, HomeKernelIsPositive) {
  for (const CableRobot& robot : robots()) {
    const Eigen::MatrixXd S = structure_matrix(robot, robot.home);
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(S, Eigen::ComputeFullV);
    EXPECT_GT(svd.singularValues()[2], 1e-2);
    Eigen::Vector4d N = svd.matrixV().col(3);
    if (N.sum() < 0) N = -N;
    EXPECT_GT(N.minCoeff(), 0.4);
    EXPECT_LT((N - Eigen::Vector4d::Constant(0.5)).norm(), 1e-12);
    EXPECT_LT((S * N).norm(), 1e-15);
  }
}

TEST(CableGeometry, PulleyOverlappingTheDiscThrows) {
  const CableRobot robot = feriba();
  // The disc 0.055 m from pulley 1's centre (< r + r_p = 0.06).
  const Eigen::Vector3d pose(0.35 - 0.055 / std::sqrt(2.0), 0.35 - 0.055 / std::sqrt(2.0), 0);
  EXPECT_THROW(cable_geometry(robot, pose), CableKinematicsError);
  EXPECT_THROW(motor_angles(robot, pose), CableKinematicsError);
  EXPECT_NO_THROW(cable_geometry(robot, Eigen::Vector3d(0.25, 0.25, 0)));  // 0.14 m away
}

// φ = (ℓ(home) − ℓ(p)) / r_p: zero at home; a rotation δ in place turns motor i by
// s_i r δ / r_p (the rim winds r δ, the motor takes it up).
TEST(CableKinematics, MotorAnglesFollowTheRim) {
  for (const CableRobot& robot : robots()) {
    EXPECT_LT(motor_angles(robot, robot.home).cwiseAbs().maxCoeff(), 1e-15);
    const Eigen::VectorXd phi = motor_angles(robot, Eigen::Vector3d(0, 0, 0.2));
    for (int i = 0; i < 4; ++i) {
      EXPECT_NEAR(phi[i], robot.rim_side[i] * robot.radius * 0.2 / robot.pulley_radius, 1e-13);
    }
  }
  // Moving the disc straight towards pulley 1 by s shortens cable 1 by s (r = r_p:
  // the cable is the line between the centres shifted sideways by r).
  const CableRobot robot = feriba();
  const double s = 0.1;
  const Eigen::Vector3d towards_1(s / std::sqrt(2.0), s / std::sqrt(2.0), 0);
  EXPECT_NEAR(motor_angles(robot, towards_1)[0], s / robot.pulley_radius, 1e-12);
}

// forward_kinematics(motor_angles(p)) = p over the workspace grid, from home and from a
// guess a few mm and 10 mrad off.
TEST(CableKinematics, ForwardKinematicsRecoversThePose) {
  for (const CableRobot& robot : robots()) {
    double worst_xy = 0, worst_theta = 0, worst_residual = 0;
    int worst_iterations = 0, n = 0;
    for (double x = -0.15; x <= 0.15 + 1e-9; x += 0.0375) {
      for (double y = -0.15; y <= 0.15 + 1e-9; y += 0.0375) {
        for (double th = -0.35; th <= 0.35 + 1e-9; th += 0.0875) {
          const Eigen::Vector3d p(x, y, th);
          const Eigen::VectorXd phi = motor_angles(robot, p);
          for (const Eigen::Vector3d& guess : {robot.home, Eigen::Vector3d(p + Eigen::Vector3d(0.004, -0.003, 0.01))}) {
            const ForwardKinematics fk = forward_kinematics(robot, phi, guess);
            worst_xy = std::max(worst_xy, (fk.pose - p).head<2>().norm());
            worst_theta = std::max(worst_theta, std::abs(fk.pose.z() - p.z()));
            worst_residual = std::max(worst_residual, fk.residual);
            worst_iterations = std::max(worst_iterations, fk.iterations);
            ++n;
          }
        }
      }
    }
    std::printf("FK, r = %.3f m, r_p = %.3f m, %d solves: max |dp| %.2e m, |dtheta| %.2e rad, residual %.2e m, "
                "<= %d iterations\n",
                robot.radius, robot.pulley_radius, n, worst_xy, worst_theta, worst_residual, worst_iterations);
    EXPECT_LT(worst_xy, 1e-9);
    EXPECT_LT(worst_theta, 1e-9);
    EXPECT_LT(worst_residual, 1e-12);
    EXPECT_LE(worst_iterations, 20);
  }
}

TEST(CableKinematics, ForwardKinematicsRejectsImpossibleLengths) {
  const CableRobot robot = feriba();
  const Eigen::Vector3d p(0.05, -0.03, 0.1);
  Eigen::VectorXd phi = motor_angles(robot, p);
  phi[0] -= 0.05 / robot.pulley_radius;  // cable 1 5 cm too long: no pose has these lengths
  EXPECT_THROW(forward_kinematics(robot, phi, robot.home), CableKinematicsError);
  EXPECT_THROW(forward_kinematics(robot, phi, p), CableKinematicsError);
  // 0.1 mm too long: still more than max_residual = 1e-6 m off every pose.
  phi = motor_angles(robot, p);
  phi[2] += 1e-4 / robot.pulley_radius;
  EXPECT_THROW(forward_kinematics(robot, phi, p), CableKinematicsError);
  // ...but accepted with a looser bound, near p.
  const ForwardKinematics loose = forward_kinematics(robot, phi, p, 1e-3);
  EXPECT_LT((loose.pose - p).head<2>().norm(), 2e-4);
  EXPECT_GT(loose.residual, 1e-6);

  // A pose outside the frame (the disc past the inner edge at x = 0.27).
  const Eigen::Vector3d outside(0.285, 0.01, 0.05);
  EXPECT_FALSE(inside_frame(robot, outside));
  EXPECT_THROW(forward_kinematics(robot, motor_angles(robot, outside), robot.home), CableKinematicsError);
  EXPECT_THROW(forward_kinematics(robot, Eigen::VectorXd::Zero(3), robot.home), std::invalid_argument);
}

TEST(CableKinematics, ASlackCableLeftOutGivesThePoseFromTheOtherThree) {
  // A slack cable is spooled longer than the pose makes it: its encoder says nothing
  // of the pose. Lengthen cable i by 5 mm: all four fit no pose, the other three give it.
  const CableRobot r = feriba();
  const Eigen::Vector3d p(0.07, -0.04, 0.15);
  for (int i = 0; i < r.num_cables(); ++i) {
    Eigen::VectorXd phi = motor_angles(r, p);
    phi[i] -= 0.005 / r.pulley_radius;  // 5 mm more cable paid out
    EXPECT_THROW(forward_kinematics(r, phi, r.home, 1e-3), CableKinematicsError) << "cable " << i;
    const ForwardKinematics fk = forward_kinematics(r, phi, r.home, 1e-6, i);
    EXPECT_LT((fk.pose - p).head<2>().norm(), 1e-9) << "cable " << i;
    EXPECT_NEAR(fk.pose.z(), p.z(), 1e-9) << "cable " << i;
  }
  EXPECT_THROW(forward_kinematics(r, motor_angles(r, p), r.home, 1e-6, 4), std::invalid_argument);
}

}  // namespace test_cable_robot
