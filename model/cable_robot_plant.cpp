// The rigid and the elastic cable robot plants (cable_robot_plant.h): classical RK4
// over substeps of at most max_step, the geometry of each stage evaluated into a
// workspace the plant owns (no allocation per step).
#include "model/cable_robot_plant.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace flexlab {

namespace {

constexpr double kDivergenceBound = 1e6;  // |x_k| above this is a blow-up

void validate_robot(const CableRobot& r) {
  const int m = r.num_cables();
  if (m < 1) throw std::invalid_argument("robot.pulleys: the robot has no cables");
  if (static_cast<int>(r.rim_side.size()) != m) {
    throw std::invalid_argument("robot.rim_side: expected " + std::to_string(m) + " entries (one per pulley)");
  }
  for (int s : r.rim_side) {
    if (s != 1 && s != -1) throw std::invalid_argument("robot.rim_side: entries must be +1 or -1");
  }
  if (!(r.mass > 0) || !(r.inertia > 0) || !(r.radius > 0) || !(r.pulley_radius > 0)) {
    throw std::invalid_argument("robot: mass, inertia, radius and pulley_radius must be > 0");
  }
}

void validate_options(const CablePlantOptions& o) {
  if (!(o.mass_scale > 0) || !(o.inertia_scale > 0)) {
    throw std::invalid_argument("options: mass_scale and inertia_scale must be > 0");
  }
  if (!(o.max_step > 0) || !std::isfinite(o.max_step)) throw std::invalid_argument("options.max_step: must be > 0");
}

// Checks the torques and the loads; the loads on node 1 summed into the wrench w [N, N·m].
void read_input(int m, const Eigen::VectorXd& torque, const std::vector<NodalLoad>& loads, Eigen::Vector3d& w) {
  if (torque.size() != m) {
    throw std::invalid_argument("torque: expected " + std::to_string(m) + " values, got " +
                                std::to_string(torque.size()));
  }
  if (!torque.allFinite()) throw std::invalid_argument("torque: must be finite");
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < loads.size(); ++i) {
    const std::string p = "loads[" + std::to_string(i) + "]";
    const NodalLoad& l = loads[i];
    if (l.node != 1) {
      throw std::invalid_argument(p + ".node: no node " + std::to_string(l.node) +
                                  " (the cable robot's end-effector is node 1, its only node)");
    }
    if (!l.force.allFinite()) throw std::invalid_argument(p + ".force: must be finite");
    if (!l.moment.allFinite()) throw std::invalid_argument(p + ".moment: must be finite");
    sum += Eigen::Vector3d(l.force.x(), l.force.y(), l.moment.z());
  }
  w = sum;
}

void check_x0(int n, const Eigen::VectorXd& x0) {
  if (x0.size() != n) {
    throw std::invalid_argument("x0: expected " + std::to_string(n) + " states, got " + std::to_string(x0.size()));
  }
  if (!x0.allFinite()) throw std::invalid_argument("x0: must be finite");
}

// Substeps of at most max_step covering dt (a quotient a rounding above an integer counts as it).
long substeps(double dt, double max_step) {
  return std::max(1L, static_cast<long>(std::ceil(dt / max_step * (1.0 - 1e-12))));
}

template <class V>
bool diverged(const V& x) {
  return !x.allFinite() || x.cwiseAbs().maxCoeff() > kDivergenceBound;
}

[[noreturn]] void throw_divergence(double t, const std::string& what) {
  throw DivergenceError("cable robot plant: " + what + " at t = " + std::to_string(t) + " s");
}

}  // namespace

std::vector<std::string> cable_state_labels(const CableRobot& robot) {
  std::vector<std::string> labels = {"x", "y", "theta", "vx", "vy", "omega"};
  const int m = robot.num_cables();
  for (int i = 1; i <= m; ++i) labels.push_back("phi" + std::to_string(i));
  for (int i = 1; i <= m; ++i) labels.push_back("dphi" + std::to_string(i));
  return labels;
}

std::vector<std::string> cable_state_units(const CableRobot& robot) {
  std::vector<std::string> units = {"m", "m", "rad", "m/s", "m/s", "rad/s"};
  units.insert(units.end(), static_cast<std::size_t>(robot.num_cables()), "rad");
  units.insert(units.end(), static_cast<std::size_t>(robot.num_cables()), "rad/s");
  return units;
}

Eigen::VectorXd cable_rest_state(const CableRobot& robot, const Eigen::Vector3d& pose,
                                 const Eigen::VectorXd& tensions) {
  validate_robot(robot);
  const int m = robot.num_cables();
  if (tensions.size() != m) {
    throw std::invalid_argument("tensions: expected " + std::to_string(m) + " values, got " +
                                std::to_string(tensions.size()));
  }
  if (!tensions.allFinite() || (tensions.array() < 0).any()) {
    throw std::invalid_argument("tensions: must be finite and >= 0");
  }
  const CableGeometry g = cable_geometry(robot, pose);
  const Eigen::VectorXd l_home = cable_lengths(robot, robot.home);
  // T = EA e / ℓ_free at rest: e = T ℓ_free / EA; e = ℓ(p) − ℓ(home) + r_p φ.
  const Eigen::VectorXd stretch = tensions.cwiseProduct(g.free_length) / robot.cable_EA;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(6 + 2 * m);
  x.head<3>() = pose;
  x.segment(6, m) = (stretch - g.length + l_home) / robot.pulley_radius;
  return x;
}

// ---------------------------------------------------------------- CablePlant

CablePlant::CablePlant(CableRobot robot, CablePlantOptions options) : robot_(std::move(robot)), opt_(options) {
  validate_robot(robot_);
  validate_options(opt_);
  const int m = robot_.num_cables();
  mass_ = robot_.mass * opt_.mass_scale;
  inertia_ = robot_.inertia * opt_.inertia_scale;
  length_home_ = cable_lengths(robot_, robot_.home);
  cable_geometry(robot_, robot_.home, geom_);
  x_ = Eigen::VectorXd::Zero(6 + 2 * m);
  x_.head<3>() = robot_.home;
  tau_ = Eigen::VectorXd::Zero(m);
  T_ = Eigen::VectorXd::Zero(m);
}

// ---------------------------------------------------------------- RigidCablePlant

RigidCablePlant::RigidCablePlant(CableRobot robot, CablePlantOptions options)
    : CablePlant(std::move(robot), options) {}

void RigidCablePlant::update_motor_angles() {
  const int m = robot_.num_cables();
  cable_geometry(robot_, x_.head<3>(), geom_);
  const Eigen::Vector3d v = x_.segment<3>(3);
  for (int i = 0; i < m; ++i) {
    x_[6 + i] = (length_home_[i] - geom_.length[i]) / robot_.pulley_radius;  // inverse kinematics
    x_[6 + m + i] = geom_.S.col(i).dot(v) / robot_.pulley_radius;           // φ̇ = Sᵀ v / r_p
  }
}

void RigidCablePlant::reset(double t0, const Eigen::VectorXd& x0) {
  check_x0(num_states(), x0);
  x_ = x0;
  t_ = t0;
  tau_.setZero();
  T_.setZero();
  w_ext_.setZero();
  try {
    update_motor_angles();
  } catch (const CableKinematicsError& e) {
    throw std::invalid_argument(std::string("x0: ") + e.what());
  }
}

void RigidCablePlant::set_input(const Eigen::VectorXd& torque, const std::vector<NodalLoad>& loads) {
  read_input(robot_.num_cables(), torque, loads, w_ext_);
  tau_ = torque;
  T_ = (tau_ / robot_.pulley_radius).cwiseMax(0.0);  // a cable cannot push
}

void RigidCablePlant::keep_last_step(const Vector6d& y) {
  x_.head<6>() = y;
  try {
    update_motor_angles();
  } catch (const CableKinematicsError&) {
    // the last step's pose has no geometry: φ, φ̇ stay as they were
  }
}

RigidCablePlant::Vector6d RigidCablePlant::derivative(const Vector6d& y) {
  cable_geometry(robot_, y.head<3>(), geom_);
  Eigen::Vector3d w = w_ext_;
  for (int i = 0; i < robot_.num_cables(); ++i) w += geom_.S.col(i) * T_[i];
  Vector6d yd;
  yd.head<3>() = y.tail<3>();
  yd.segment<2>(3) = w.head<2>() / mass_;
  yd[5] = w[2] / inertia_;
  return yd;
}

void RigidCablePlant::advance_to(double t) {
  if (!(t >= t_)) throw std::invalid_argument("advance_to: t is before the plant time");
  if (t == t_) return;
  const double t0 = t_;
  const long n = substeps(t - t0, opt_.max_step);
  const double h = (t - t0) / static_cast<double>(n);
  Vector6d y = x_.head<6>();
  for (long k = 0; k < n; ++k) {
    Vector6d y_next;
    try {
      const Vector6d k1 = derivative(y);
      const Vector6d k2 = derivative(y + 0.5 * h * k1);
      const Vector6d k3 = derivative(y + 0.5 * h * k2);
      const Vector6d k4 = derivative(y + h * k3);
      y_next = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    } catch (const CableKinematicsError& e) {
      keep_last_step(y);
      throw_divergence(t_, e.what());
    }
    if (diverged(y_next)) {
      keep_last_step(y);
      throw_divergence(t0 + (k + 1) * h, "the state is not finite or beyond 1e6");
    }
    y = y_next;
    t_ = (k + 1 == n) ? t : t0 + (k + 1) * h;
  }
  x_.head<6>() = y;
  try {
    update_motor_angles();
  } catch (const CableKinematicsError& e) {
    throw_divergence(t_, e.what());
  }
}

// -------------------------------------------------------------- ElasticCablePlant

ElasticCablePlant::ElasticCablePlant(CableRobot robot, CablePlantOptions options)
    : CablePlant(std::move(robot), options) {
  if (!(robot_.cable_EA > 0) || !(robot_.motor_inertia > 0) || !(robot_.cable_damping >= 0) ||
      !(robot_.motor_damping >= 0) || !(robot_.torque_limit > 0)) {
    throw std::invalid_argument(
        "robot: cable_EA, motor_inertia, torque_limit must be > 0; cable_damping, motor_damping >= 0");
  }
  const int m = robot_.num_cables(), n = 6 + 2 * m;
  tau_sat_ = Eigen::VectorXd::Zero(m);
  T_stage_ = Eigen::VectorXd::Zero(m);
  for (Eigen::VectorXd* v : {&k1_, &k2_, &k3_, &k4_, &y_}) *v = Eigen::VectorXd::Zero(n);
}

void ElasticCablePlant::derivative(const Eigen::VectorXd& x, Eigen::VectorXd& xdot, Eigen::VectorXd& T) {
  const int m = robot_.num_cables();
  const double rp = robot_.pulley_radius;
  cable_geometry(robot_, x.head<3>(), geom_);
  const Eigen::Vector3d v = x.segment<3>(3);
  Eigen::Vector3d w = w_ext_;
  for (int i = 0; i < m; ++i) {
    const double phi = x[6 + i], dphi = x[6 + m + i];
    const double e = geom_.length[i] - (length_home_[i] - rp * phi);   // stretch [m]
    const double e_dot = -geom_.S.col(i).dot(v) + rp * dphi;           // dℓ/dt = −Sᵀ v
    // A slack cable (e ≤ 0) carries nothing, its damper included; a taut one cannot push.
    T[i] = e > 0 ? std::max(0.0, (robot_.cable_EA * e + robot_.cable_damping * e_dot) / geom_.free_length[i]) : 0.0;
    w += geom_.S.col(i) * T[i];
    xdot[6 + i] = dphi;
    xdot[6 + m + i] = (tau_sat_[i] - rp * T[i] - robot_.motor_damping * dphi) / robot_.motor_inertia;
  }
  xdot.head<3>() = v;
  xdot.segment<2>(3) = w.head<2>() / mass_;
  xdot[5] = w[2] / inertia_;
}

void ElasticCablePlant::update_tensions_quietly() {
  try {
    derivative(x_, k1_, T_);
  } catch (const CableKinematicsError&) {
    // the state has no geometry: the tensions stay as they were
  }
}

void ElasticCablePlant::reset(double t0, const Eigen::VectorXd& x0) {
  check_x0(num_states(), x0);
  x_ = x0;
  t_ = t0;
  tau_.setZero();
  tau_sat_.setZero();
  w_ext_.setZero();
  try {
    derivative(x_, k1_, T_);
  } catch (const CableKinematicsError& e) {
    throw std::invalid_argument(std::string("x0: ") + e.what());
  }
}

void ElasticCablePlant::set_input(const Eigen::VectorXd& torque, const std::vector<NodalLoad>& loads) {
  read_input(robot_.num_cables(), torque, loads, w_ext_);
  tau_ = torque;
  tau_sat_ = tau_.cwiseMax(-robot_.torque_limit).cwiseMin(robot_.torque_limit);
}

void ElasticCablePlant::advance_to(double t) {
  if (!(t >= t_)) throw std::invalid_argument("advance_to: t is before the plant time");
  if (t == t_) return;
  const double t0 = t_;
  const long n = substeps(t - t0, opt_.max_step);
  const double h = (t - t0) / static_cast<double>(n);
  for (long k = 0; k < n; ++k) {
    try {
      derivative(x_, k1_, T_stage_);
      y_ = x_ + (0.5 * h) * k1_;
      derivative(y_, k2_, T_stage_);
      y_ = x_ + (0.5 * h) * k2_;
      derivative(y_, k3_, T_stage_);
      y_ = x_ + h * k3_;
      derivative(y_, k4_, T_stage_);
      y_ = x_ + (h / 6.0) * (k1_ + 2.0 * k2_ + 2.0 * k3_ + k4_);
    } catch (const CableKinematicsError& e) {
      update_tensions_quietly();
      throw_divergence(t_, e.what());
    }
    if (diverged(y_)) {
      update_tensions_quietly();
      throw_divergence(t0 + (k + 1) * h, "the state is not finite or beyond 1e6");
    }
    x_ = y_;
    t_ = (k + 1 == n) ? t : t0 + (k + 1) * h;
  }
  try {
    derivative(x_, k1_, T_);
  } catch (const CableKinematicsError& e) {
    throw_divergence(t_, e.what());
  }
}

}  // namespace flexlab
