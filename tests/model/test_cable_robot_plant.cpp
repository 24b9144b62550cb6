// The cable robot plants (model/cable_robot_plant.h) against closed-form motions
// and hand-derived linear models, never against the code's own geometry:
//   rigid:   a pure moment (tensions solved here from the thesis's eq. 7-3) spins
//            the disc in place, θ = θ0 + ½ (M/I) t²; a nodal force with slack
//            cables, p = p0 + ½ (F/m) t²; a cable cannot push;
//   elastic: a rest state stays at rest only with tensions in the kernel of S; the
//            x-mode frequency with locked motors and the θ-mode frequency with the
//            real motor inertia match the linear models derived below; a torque
//            above the limit is saturated;
//   both:    RK4 is fourth order (halving max_step divides the change by ~16).
// Every robot here has r = r_p, so the thesis's S (columns [cos η; sin η; ±r],
// η the angle of c_i − p) is exact and gives the tests' own tensions and stiffnesses.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <stdexcept>
#include <string>

#include "model/cable_robot_plant.h"
#include "test_support.h"

using namespace flexlab;
using flexlab::test::config_path;

namespace test_cable_robot_plant {

CableRobot feriba() { return load_cable_robot(config_path("robots/feriba3.json")); }

// Eq. 7-3 at p (valid for r = r_p: the cable is parallel to c_i − p).
Eigen::Matrix<double, 3, 4> thesis_S(const CableRobot& r, const Eigen::Vector3d& p) {
  Eigen::Matrix<double, 3, 4> S;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector2d d = (r.pulleys[i] - p.head<2>()).normalized();
    S.col(i) << d.x(), d.y(), r.rim_side[i] * r.radius;
  }
  return S;
}

// The positive unit kernel vector of eq. 7-3 at p.
Eigen::Vector4d thesis_kernel(const CableRobot& r, const Eigen::Vector3d& p) {
  Eigen::JacobiSVD<Eigen::Matrix<double, 3, 4>> svd(thesis_S(r, p), Eigen::ComputeFullV);
  Eigen::Vector4d N = svd.matrixV().col(3);
  return N.sum() < 0 ? Eigen::Vector4d(-N) : N;
}

// Times where v (sampled at t) crosses zero, by linear interpolation.
std::vector<double> zero_crossings(const std::vector<double>& t, const std::vector<double>& v) {
  std::vector<double> out;
  for (size_t k = 1; k < v.size(); ++k) {
    if ((v[k - 1] < 0) != (v[k] < 0)) out.push_back(t[k - 1] + (t[k] - t[k - 1]) * v[k - 1] / (v[k - 1] - v[k]));
  }
  return out;
}

// The angular frequency [rad/s] of the free response of state `index` (a velocity,
// zero mean) over `duration`, from its zero crossings.
double measured_frequency(Plant& plant, int index, double duration, double dt) {
  std::vector<double> t, v;
  for (double s = dt; s <= duration + 1e-12; s += dt) {
    plant.advance_to(s);
    t.push_back(plant.time());
    v.push_back(plant.state()[index]);
  }
  const std::vector<double> z = zero_crossings(t, v);
  EXPECT_GE(z.size(), 10u);
  return M_PI * static_cast<double>(z.size() - 1) / (z.back() - z.front());
}

Eigen::VectorXd zeros(int n) { return Eigen::VectorXd::Zero(n); }

TEST(CablePlant, LayoutAndLabels) {
  const CableRobot robot = feriba();
  RigidCablePlant rigid(robot);
  ElasticCablePlant elastic(robot);
  const std::vector<std::string> labels = {"x",    "y",    "theta", "vx",    "vy",    "omega", "phi1",
                                           "phi2", "phi3", "phi4",  "dphi1", "dphi2", "dphi3", "dphi4"};
  for (Plant* p : {static_cast<Plant*>(&rigid), static_cast<Plant*>(&elastic)}) {
    EXPECT_EQ(p->num_states(), 14);
    EXPECT_EQ(p->num_actuators(), 4);
    EXPECT_EQ(p->state_labels(), labels);
    EXPECT_EQ(p->state().size(), 14);
    EXPECT_LT(p->state().norm(), 1e-15);  // home at rest, φ = 0
  }
  EXPECT_EQ(cable_state_labels(robot), labels);
}

// Tensions with S T = [0, 0, M] (a 4 × 4 solve: eq. 7-3 plus Σ T = 4 N) spin the disc
// in place: the force is zero, so p stays, and with r = r_p the cable directions do not
// depend on θ, so the moment stays M: θ = θ0 + ½ (M/I) t² (RK4 is exact for it).
// The rigid motors follow: φ̇_i = s_i ω (the rim winds s_i r ω, the pulley r_p φ̇).
TEST(RigidCablePlant, PureMomentSpinsTheDiscInPlace) {
  const CableRobot robot = feriba();
  const Eigen::Vector3d p0(0.04, -0.06, 0.1);
  const double M = 0.01;  // [N·m]: α = M/I = 222 rad/s²
  Eigen::Matrix4d A;
  A.topRows<3>() = thesis_S(robot, p0);
  A.row(3).setOnes();
  const Eigen::Vector4d T = A.partialPivLu().solve(Eigen::Vector4d(0, 0, M, 4.0));
  ASSERT_GT(T.minCoeff(), 0.1);

  RigidCablePlant plant(robot);
  Eigen::VectorXd x0 = zeros(14);
  x0.head<3>() = p0;
  plant.reset(0, x0);
  plant.set_input(robot.pulley_radius * T, {});
  EXPECT_LT((plant.tensions() - T).norm(), 1e-15);
  const Eigen::VectorXd phi0 = plant.state().segment(6, 4);
  for (double t : {0.01, 0.02, 0.04}) {
    plant.advance_to(t);
    const Eigen::VectorXd& x = plant.state();
    EXPECT_LT((x.head<2>() - p0.head<2>()).norm(), 1e-13) << t;
    EXPECT_NEAR(x[2], p0.z() + 0.5 * M / robot.inertia * t * t, 1e-11) << t;
    EXPECT_NEAR(x[5], M / robot.inertia * t, 1e-10) << t;
    for (int i = 0; i < 4; ++i) {
      EXPECT_NEAR(x[6 + i] - phi0[i], robot.rim_side[i] * (x[2] - p0.z()), 1e-11) << t;
      EXPECT_NEAR(x[10 + i], robot.rim_side[i] * x[5], 1e-9) << t;
    }
  }
}

// Zero torques: every cable slack (T = 0), so a load on node 1 moves the disc freely:
// p = p0 + ½ (F/m) t², θ = θ0 + ½ (M/I) t² (the plant's m and I, scaled by the options).
TEST(RigidCablePlant, NodalLoadWithSlackCables) {
  const CableRobot robot = feriba();
  CablePlantOptions opt;
  opt.mass_scale = 1.5;
  opt.inertia_scale = 2.0;
  RigidCablePlant plant(robot, opt);
  const Eigen::Vector3d p0(-0.02, 0.03, -0.1);
  Eigen::VectorXd x0 = zeros(14);
  x0.head<3>() = p0;
  plant.reset(1.0, x0);
  NodalLoad load;
  load.node = 1;
  load.force = Eigen::Vector3d(0.3, -0.2, 5.0);    // force.z acts out of the plane: ignored
  load.moment = Eigen::Vector3d(1.0, 2.0, 1e-4);   // only moment.z acts
  plant.set_input(zeros(4), {load});
  EXPECT_LT(plant.tensions().norm(), 1e-300);
  const double m = 0.15, I = 9e-5, t = 0.1;
  plant.advance_to(1.0 + t);
  const Eigen::VectorXd& x = plant.state();
  EXPECT_NEAR(x[0], p0.x() + 0.5 * 0.3 / m * t * t, 1e-14);
  EXPECT_NEAR(x[1], p0.y() - 0.5 * 0.2 / m * t * t, 1e-14);
  EXPECT_NEAR(x[2], p0.z() + 0.5 * 1e-4 / I * t * t, 1e-13);
  EXPECT_NEAR(x[3], 0.3 / m * t, 1e-13);
  EXPECT_NEAR(x[4], -0.2 / m * t, 1e-13);
  EXPECT_NEAR(x[5], 1e-4 / I * t, 1e-12);
  EXPECT_DOUBLE_EQ(plant.time(), 1.1);
}

TEST(RigidCablePlant, NegativeTorqueLetsTheCableGoSlack) {
  const CableRobot robot = feriba();
  RigidCablePlant plant(robot);
  Eigen::VectorXd tau(4);
  tau << -0.01, 0.02, -0.03, 0.0;
  plant.set_input(tau, {});
  EXPECT_DOUBLE_EQ(plant.tensions()[0], 0.0);
  EXPECT_NEAR(plant.tensions()[1], 0.02 / 0.03, 1e-15);
  EXPECT_DOUBLE_EQ(plant.tensions()[2], 0.0);
  EXPECT_DOUBLE_EQ(plant.tensions()[3], 0.0);
  // Only cable 2 pulls: the disc accelerates along u_2 = (c_2 − p)/|c_2 − p| at first.
  plant.advance_to(1e-3);
  const Eigen::Vector2d u2 = (robot.pulleys[1] - robot.home.head<2>()).normalized();
  const Eigen::Vector2d v = plant.state().segment<2>(3);
  EXPECT_NEAR(v.normalized().dot(u2), 1.0, 1e-9);
  EXPECT_NEAR(v.norm(), 0.02 / 0.03 / robot.mass * 1e-3, 1e-9);
  EXPECT_LT(plant.state()[5], 0);  // cable 2's moment arm is −r
}

TEST(RigidCablePlant, RefusesOtherNodesAndBadInputs) {
  const CableRobot robot = feriba();
  RigidCablePlant rigid(robot);
  ElasticCablePlant elastic(robot);
  for (Plant* p : {static_cast<Plant*>(&rigid), static_cast<Plant*>(&elastic)}) {
    NodalLoad load;
    load.node = 2;
    try {
      p->set_input(zeros(4), {load});
      ADD_FAILURE() << "node 2 accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("node 2"), std::string::npos) << e.what();
    }
    EXPECT_THROW(p->set_input(zeros(3), {}), std::invalid_argument);
    EXPECT_THROW(p->set_input(Eigen::VectorXd::Constant(4, NAN), {}), std::invalid_argument);
    load.node = 1;
    load.force.x() = INFINITY;
    EXPECT_THROW(p->set_input(zeros(4), {load}), std::invalid_argument);
    EXPECT_THROW(p->reset(0, zeros(13)), std::invalid_argument);
    p->advance_to(0.01);
    EXPECT_THROW(p->advance_to(0.005), std::invalid_argument);
  }
}

// reset() recomputes the rigid plant's φ, φ̇ from x0's pose and velocity, whatever x0
// holds there: a pose rotated by δ has φ_i = s_i δ (r = r_p), a spin ω has φ̇_i = s_i ω.
TEST(RigidCablePlant, ResetRecomputesTheMotorAngles) {
  const CableRobot robot = feriba();
  RigidCablePlant plant(robot);
  Eigen::VectorXd x0 = Eigen::VectorXd::Constant(14, 7.0);
  x0.head<6>() << 0, 0, 0.2, 0, 0, 3.0;
  plant.reset(0, x0);
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(plant.state()[6 + i], robot.rim_side[i] * 0.2, 1e-14);
    EXPECT_NEAR(plant.state()[10 + i], robot.rim_side[i] * 3.0, 1e-14);
  }
}

// Pushed into pulley 1 by a load, the disc reaches the pulley: DivergenceError, and the
// state stays at the last good step.
TEST(RigidCablePlant, HittingAPulleyIsADivergence) {
  RigidCablePlant plant(feriba());
  NodalLoad load;
  load.node = 1;
  load.force = Eigen::Vector3d(100, 100, 0);
  plant.set_input(zeros(4), {load});
  EXPECT_THROW(plant.advance_to(1.0), DivergenceError);
  EXPECT_LT(plant.time(), 1.0);
  EXPECT_TRUE(plant.state().allFinite());
  EXPECT_GT(plant.state()[0], 0.2);
}

// A rest state (cable_rest_state) with the drives holding τ_i = r_p T_i is an
// equilibrium exactly when S T = 0: with T in the kernel (here from the thesis's S)
// nothing moves over 0.5 s; with T off the kernel the disc moves.
TEST(ElasticCablePlant, RestStateHoldsOnlyWithTensionsInTheKernel) {
  const CableRobot robot = feriba();
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.08, -0.05, 0.2)}) {
    const Eigen::Vector4d N = thesis_kernel(robot, p);
    ASSERT_GT(N.minCoeff(), 0);
    const Eigen::VectorXd T = N * (0.5 / N.minCoeff()) * 2.0;  // the slackest at 1 N
    ElasticCablePlant plant(robot);
    plant.reset(0, cable_rest_state(robot, p, T));
    EXPECT_LT((plant.tensions() - T).norm(), 1e-12);
    plant.set_input(robot.pulley_radius * T, {});
    plant.advance_to(0.5);
    const Eigen::VectorXd& x = plant.state();
    std::printf("elastic rest state at (%.2f, %.2f, %.2f), T = [%.3f %.3f %.3f %.3f] N: drift over 0.5 s %.2e m, "
                "%.2e rad\n", p.x(), p.y(), p.z(), T[0], T[1], T[2], T[3], (x.head<2>() - p.head<2>()).norm(),
                std::abs(x[2] - p.z()));
    EXPECT_LT((x.head<2>() - p.head<2>()).norm(), 1e-9);
    EXPECT_LT(std::abs(x[2] - p.z()), 1e-8);
    EXPECT_LT((plant.tensions() - T).norm(), 1e-6);

    Eigen::VectorXd off = T;
    off[1] += 0.2;
    plant.reset(0, cable_rest_state(robot, p, off));
    plant.set_input(robot.pulley_radius * off, {});
    plant.advance_to(0.05);
    EXPECT_GT((plant.state().head<2>() - p.head<2>()).norm(), 1e-4);
  }
  EXPECT_THROW(cable_rest_state(robot, robot.home, -Eigen::VectorXd::Ones(4)), std::invalid_argument);
  EXPECT_THROW(cable_rest_state(robot, robot.home, Eigen::VectorXd::Ones(3)), std::invalid_argument);
}

// The x-mode at p = (0.1, 0, 0) with the motors locked (J_m = 1e3 kg·m²: their own
// frequency r_p √(k/J_m) ≈ 0.1 rad/s, so they do not move), no damping. The
// configuration is mirror-symmetric about the x-axis (cable 1 ↔ 4, 2 ↔ 3, s flips
// with the moment), so an x displacement moves x alone. Linear model, r = r_p:
// D_i = |c_i − p| is the straight length, u_i = (c_i − p)/D_i = (cos η_i, sin η_i),
// k_i = EA/D_i, and the force law T_i = EA e_i / D_i (D_i the present length) with
// ∂e_i/∂x = ∂ℓ_i/∂x = −cos η_i and ∂D_i/∂x = −cos η_i gives
//     ∂T_i/∂x = −(k_i − T_i/D_i) cos η_i,    ∂(u_i)_x/∂x = −sin² η_i / D_i,
//     k_xx = −∂(Σ T_i cos η_i)/∂x = Σ (k_i − T_i/D_i) cos² η_i + (T_i/D_i) sin² η_i,
//     ω_x = √(k_xx / m).
// The tension terms (T/D, the geometric stiffness and the stiffness's own variation)
// are ~1e-4 of k_xx with these 3 N preloads; the measurement resolves them.
TEST(ElasticCablePlant, XModeFrequencyWithLockedMotors) {
  CableRobot robot = feriba();
  robot.motor_inertia = 1e3;
  robot.cable_damping = 0;
  robot.motor_damping = 0;
  const Eigen::Vector3d p(0.1, 0, 0);
  const Eigen::Vector4d N = thesis_kernel(robot, p);
  const Eigen::Vector4d T = N * (3.0 / N.maxCoeff());
  ASSERT_GT(T.minCoeff(), 0.5);
  double k_xx = 0, k_cables = 0;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector2d d = robot.pulleys[i] - p.head<2>();
    const double D = d.norm(), c = d.x() / D, s = d.y() / D, k = robot.cable_EA / D;
    k_xx += (k - T[i] / D) * c * c + T[i] / D * s * s;
    k_cables += k * c * c;
  }
  const double w_analytic = std::sqrt(k_xx / robot.mass);
  const double w_cables_only = std::sqrt(k_cables / robot.mass);

  CablePlantOptions opt;
  opt.max_step = 2e-5;
  ElasticCablePlant plant(robot, opt);
  Eigen::VectorXd x0 = cable_rest_state(robot, p, T);
  x0[0] += 1e-5;  // 10 µm: ΔT ≈ 0.1 N, far from slack
  plant.reset(0, x0);
  plant.set_input(robot.pulley_radius * T, {});
  const double w = measured_frequency(plant, 3, 0.3, 2e-5);
  std::printf("elastic x-mode at (0.1, 0, 0), motors locked: measured %.6f rad/s (%.4f Hz), analytic %.6f rad/s, "
              "cable stiffness alone %.6f rad/s; relative error %.2e (tension terms %.2e)\n",
              w, w / (2 * M_PI), w_analytic, w_cables_only, w / w_analytic - 1, w_analytic / w_cables_only - 1);
  EXPECT_NEAR(w / w_analytic, 1.0, 5e-6);
  EXPECT_GT(std::abs(w_analytic / w_cables_only - 1), 5e-5);  // the tension terms are resolved
  EXPECT_LT(std::abs(plant.state()[1]), 1e-12);                // symmetric: y and θ stay
  EXPECT_LT(std::abs(plant.state()[2]), 1e-10);
}

// The θ-mode at home with the real motor inertia, no damping. At home (r = r_p, all
// D_i = D, k_i = k = EA/D) a rotation does not change any cable direction or straight
// length, and by symmetry the motors answer as φ_i = s_i ψ. With the stretch
// e_i = s_i z, z = r_p ψ − r θ (perturbations from the rest state):
//     I θ̈ = Σ s_i r k e_i = 4 r k z,     J_m ψ̈ = −r_p k z,
// so z̈ = −k (4 r²/I + r_p²/J_m) z: ω_θ² = k (4 r²/I + r_p²/J_m) (the other mode turns
// disc and motors together, cables unchanged, at zero frequency). θ̇ = (4 r k/I) ∫ z
// oscillates about zero at ω_θ.
TEST(ElasticCablePlant, ThetaModeWithTheMotorInertia) {
  CableRobot robot = feriba();
  robot.cable_damping = 0;
  robot.motor_damping = 0;
  const double D = robot.pulleys[0].norm(), k = robot.cable_EA / D, r = robot.radius, rp = robot.pulley_radius;
  const double w_analytic = std::sqrt(k * (4 * r * r / robot.inertia + rp * rp / robot.motor_inertia));
  const Eigen::VectorXd T = Eigen::VectorXd::Ones(4);
  CablePlantOptions opt;
  opt.max_step = 1e-5;
  ElasticCablePlant plant(robot, opt);
  Eigen::VectorXd x0 = cable_rest_state(robot, robot.home, T);
  x0[2] += 1e-4;  // ΔT ≈ k r 1e-4 = 0.03 N
  plant.reset(0, x0);
  plant.set_input(rp * T, {});
  const double w = measured_frequency(plant, 5, 0.05, 1e-5);
  std::printf("elastic theta-mode at home (J_m = %.1e): measured %.4f rad/s (%.3f Hz), analytic %.4f rad/s; "
              "relative error %.2e\n",
              robot.motor_inertia, w, w / (2 * M_PI), w_analytic, w / w_analytic - 1);
  EXPECT_NEAR(w / w_analytic, 1.0, 1e-5);
  EXPECT_LT(plant.state().head<2>().norm(), 1e-12);
}

// A command above the torque limit is saturated: with cable 1 slack (φ_1 0.01 rad short
// of taut) its drive spins up freely, J_m φ̈ = sat(τ) − b_m φ̇, so
// φ̇_1(t) = (τ_max/b_m)(1 − e^{−b_m t/J_m}); likewise −τ_max for a large negative one.
TEST(ElasticCablePlant, MotorTorqueIsSaturated) {
  const CableRobot robot = feriba();
  ElasticCablePlant plant(robot);
  Eigen::VectorXd x0 = zeros(14);
  x0[6] = -0.01;
  x0[7] = -0.01;
  plant.reset(0, x0);
  Eigen::VectorXd tau = zeros(4);
  tau << 1.0, -1.0, 0, 0;
  plant.set_input(tau, {});
  const double t = 4e-4, b = robot.motor_damping, J = robot.motor_inertia, tmax = robot.torque_limit;
  plant.advance_to(t);
  const double expected = tmax / b * (1 - std::exp(-b * t / J));
  EXPECT_LT(plant.state()[6], 0);  // still slack
  EXPECT_NEAR(plant.state()[10], expected, 1e-9 * expected);
  EXPECT_NEAR(plant.state()[11], -expected, 1e-9 * expected);
  EXPECT_LT(plant.tensions().norm(), 1e-300);
  EXPECT_LT(plant.state().head<6>().norm(), 1e-300);  // nothing pulls the disc
}

// Fourth order: the state at a fixed time changes by ~1/16 as much when max_step is
// halved again (a smooth case: cables taut throughout, no kink of max(0, ·); the
// elastic one undamped, so that its ~2300 rad/s modes are still there at the end).
TEST(CablePlant, Rk4IsFourthOrder) {
  CableRobot robot = feriba();
  robot.cable_damping = 0;
  robot.motor_damping = 0;
  auto elastic_run = [&](double h) {
    CablePlantOptions opt;
    opt.max_step = h;
    ElasticCablePlant plant(robot, opt);
    const Eigen::VectorXd T = Eigen::VectorXd::Constant(4, 2.0);
    Eigen::VectorXd x0 = cable_rest_state(robot, robot.home, T);
    x0[0] += 5e-5;
    x0[2] += 2e-4;
    plant.reset(0, x0);
    plant.set_input(robot.pulley_radius * T, {});
    plant.advance_to(0.01);
    return Eigen::VectorXd(plant.state());
  };
  auto rigid_run = [&](double h) {
    CablePlantOptions opt;
    opt.max_step = h;
    RigidCablePlant plant(robot, opt);
    Eigen::VectorXd tau(4);
    tau << 1.5, 1.5, 0.5, 0.6;
    plant.set_input(robot.pulley_radius * tau, {});
    plant.advance_to(0.1);
    return Eigen::VectorXd(plant.state());
  };
  struct Case {
    const char* name;
    std::function<Eigen::VectorXd(double)> run;
    double h;
  };
  for (const Case& c : {Case{"elastic", elastic_run, 1e-4}, Case{"rigid", rigid_run, 1e-2}}) {
    const Eigen::VectorXd a = c.run(c.h), b = c.run(c.h / 2), d = c.run(c.h / 4);
    const double d1 = (a - b).head<3>().norm(), d2 = (b - d).head<3>().norm();
    std::printf("RK4 %s: |x(h) - x(h/2)| = %.3e, |x(h/2) - x(h/4)| = %.3e, ratio %.2f (4th order: 16)\n", c.name, d1,
                d2, d1 / d2);
    EXPECT_GT(d1 / d2, 14.0) << c.name;
    EXPECT_LT(d1 / d2, 18.0) << c.name;
  }
}

}  // namespace test_cable_robot_plant
