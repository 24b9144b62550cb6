// CableRobot from JSON and its kinematics (cable_robot.h).
//
// Tangent construction. Cable i leaves the rim at a = p − s r u⊥ and the pulley
// at b = c − s r_p u⊥ (s = rim_side_i, u⊥ = u turned by +90°): both tangent points
// lie on the same side of the cable (an external common tangent), and the moment
// of T u at a about p is (a − p) × u T = s r T. With d = c − p, D = |d| and
// δ = s (r_p − r), b − a = d − δ u⊥ = L u gives
//     L = √(D² − δ²),   u = (L d − δ d⊥) / D²        (d⊥ = d turned by +90°).
// Wraps. The normal of both tangent points is −s u⊥, so both turn with u's angle α.
// The rim wrap (attachment → tangent point) is half a turn at home (our choice: the
// tangent point sits at angle α − s π/2, so the attachment is at body angle
// β_i = α_i(home) + s_i π/2 − θ_home; the disc may turn by at least π − |Δα| either
// way before a cable unwinds), and the pulley's reference ray lies a quarter turn past the home
// tangent point:
//     rim wrap    w_r = π + s (Δα − (θ − θ_home)),   Δα = α(p) − α(home) ∈ (−π, π]
//     pulley wrap w_p = π/2 − s Δα
//     ℓ = L + r w_r + r_p w_p = L + (r + r_p/2) π + s (r − r_p) Δα − s r (θ − θ_home).
// Then ∂ℓ/∂(x, y) = −u and ∂ℓ/∂θ = −s r: S = −(∂ℓ/∂p)ᵀ column i = [u_i; s_i r].
// A rim wrap below zero (the cable unwound past its attachment) has no valid
// configuration and throws, as does a pulley that overlaps the disc.
#include "model/cable_robot.h"

#include <cmath>
#include <numbers>

#include "model/json_fields.h"

namespace flexlab {

namespace {

using nlohmann::json;

constexpr double kHomeRimWrap = std::numbers::pi;      // [rad]
constexpr double kHomePulleyWrap = std::numbers::pi / 2;  // [rad]

Eigen::Vector2d perp(const Eigen::Vector2d& v) { return {-v.y(), v.x()}; }

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

// The external-tangent direction u (rim → pulley) and the straight length L for a
// disc at p and the pulley at c; throws if they overlap.
void tangent_direction(const CableRobot& robot, int i, const Eigen::Vector2d& p, Eigen::Vector2d& u,
                       double& L) {
  const Eigen::Vector2d d = robot.pulleys[i] - p;
  const double D2 = d.squaredNorm();
  const double reach = robot.radius + robot.pulley_radius;
  if (!(D2 > reach * reach)) {
    throw CableKinematicsError("cable " + std::to_string(i + 1) + ": pulley " + std::to_string(i + 1) +
                               " overlaps the disc (centre distance " + std::to_string(std::sqrt(D2)) +
                               " m <= r + r_p = " + std::to_string(reach) + " m)");
  }
  const double delta = robot.rim_side[i] * (robot.pulley_radius - robot.radius);
  L = std::sqrt(D2 - delta * delta);
  u = (L * d - delta * perp(d)) / D2;
}

Eigen::Vector2d json_vector2(const json& a, const std::string& p) {
  if (!a.is_array() || a.size() != 2) json_error(p, "expected 2 numbers");
  Eigen::Vector2d v;
  for (int k = 0; k < 2; ++k) {
    if (!a[k].is_number() || !std::isfinite(a[k].get<double>())) json_error(p, "expected 2 finite numbers");
    v[k] = a[k].get<double>();
  }
  return v;
}

// A member read by json_number and checked.
double json_positive(const json& j, const std::string& key, const std::string& path, double fallback) {
  const double v = json_number(j, key, path, fallback);
  json_check_positive(v, path + "." + key);
  return v;
}

double json_non_negative(const json& j, const std::string& key, const std::string& path, double fallback) {
  const double v = json_number(j, key, path, fallback);
  json_check_non_negative(v, path + "." + key);
  return v;
}

}  // namespace

CableRobot cable_robot_from_json(const json& c, const std::string& P) {
  json_check_keys(c, P,
                  {"name", "description", "mass", "inertia", "radius", "pulley_radius", "pulleys", "rim_side",
                   "frame_min", "frame_max", "home", "cable_EA", "cable_damping", "motor_inertia", "motor_damping",
                   "torque_limit", "tension_min", "tension_max"});
  CableRobot r;
  r.name = json_string(c, "name", P, "cable robot");
  r.description = json_string(c, "description", P, "");
  r.mass = json_positive(c, "mass", P, NAN);
  r.inertia = json_positive(c, "inertia", P, NAN);
  r.radius = json_positive(c, "radius", P, NAN);
  r.pulley_radius = json_positive(c, "pulley_radius", P, NAN);

  const json& pulleys = json_require(c, "pulleys", P);
  if (!pulleys.is_array() || pulleys.size() < 3) {
    json_error(P + ".pulleys", "expected an array of at least 3 pulley centres [x, y]");
  }
  for (size_t i = 0; i < pulleys.size(); ++i) {
    r.pulleys.push_back(json_vector2(pulleys[i], P + ".pulleys[" + std::to_string(i) + "]"));
  }
  const json& sides = json_require(c, "rim_side", P);
  if (!sides.is_array() || sides.size() != pulleys.size()) {
    json_error(P + ".rim_side", "expected " + std::to_string(pulleys.size()) +
                                    " entries (one per pulley), got " +
                                    (sides.is_array() ? std::to_string(sides.size()) : std::string(sides.type_name())));
  }
  for (size_t i = 0; i < sides.size(); ++i) {
    const json& s = sides[i];
    if (!s.is_number_integer() || (s.get<long>() != 1 && s.get<long>() != -1)) {
      json_error(P + ".rim_side[" + std::to_string(i) + "]", "must be +1 or -1");
    }
    r.rim_side.push_back(static_cast<int>(s.get<long>()));
  }

  r.frame_min = json_vector2(json_require(c, "frame_min", P), P + ".frame_min");
  r.frame_max = json_vector2(json_require(c, "frame_max", P), P + ".frame_max");
  if (!(r.frame_max.array() > r.frame_min.array()).all()) {
    json_error(P + ".frame_max", "must exceed frame_min in x and y");
  }
  if (c.contains("home")) r.home = json_vector3(c, "home", P);
  if (!inside_frame(r, r.home)) json_error(P + ".home", "the disc at home is not inside the frame");
  for (size_t i = 0; i < r.pulleys.size(); ++i) {
    const double D = (r.pulleys[i] - r.home.head<2>()).norm();
    if (!(D > r.radius + r.pulley_radius)) {
      json_error(P + ".pulleys[" + std::to_string(i) + "]",
                 "overlaps the disc at home (centre distance " + std::to_string(D) + " m <= r + r_p)");
    }
  }

  r.cable_EA = json_positive(c, "cable_EA", P, r.cable_EA);
  r.cable_damping = json_non_negative(c, "cable_damping", P, r.cable_damping);
  r.motor_inertia = json_positive(c, "motor_inertia", P, r.motor_inertia);
  r.motor_damping = json_non_negative(c, "motor_damping", P, r.motor_damping);
  r.torque_limit = json_positive(c, "torque_limit", P, r.torque_limit);
  r.tension_min = json_non_negative(c, "tension_min", P, r.tension_min);
  r.tension_max = json_number(c, "tension_max", P, r.tension_max);
  if (!(r.tension_max > r.tension_min)) json_error(P + ".tension_max", "must exceed tension_min");
  return r;
}

CableRobot load_cable_robot(const std::string& file) { return cable_robot_from_json(json_load_file(file)); }

void cable_geometry(const CableRobot& robot, const Eigen::Vector3d& pose, CableGeometry& g) {
  const int m = robot.num_cables();
  if (static_cast<int>(robot.rim_side.size()) != m) {
    throw std::invalid_argument("robot.rim_side: expected " + std::to_string(m) + " entries (one per pulley)");
  }
  if (!pose.allFinite()) throw CableKinematicsError("cable geometry: the pose is not finite");
  g.rim_point.resize(2, m);
  g.pulley_point.resize(2, m);
  g.direction.resize(2, m);
  g.free_length.resize(m);
  g.length.resize(m);
  g.S.resize(3, m);
  const Eigen::Vector2d p = pose.head<2>(), p_home = robot.home.head<2>();
  const double r = robot.radius, rp = robot.pulley_radius;
  for (int i = 0; i < m; ++i) {
    const double s = robot.rim_side[i];
    Eigen::Vector2d u, u_home;
    double L, L_home;
    tangent_direction(robot, i, p, u, L);
    tangent_direction(robot, i, p_home, u_home, L_home);
    const double d_alpha = std::atan2(cross2(u_home, u), u_home.dot(u));
    const double rim_wrap = kHomeRimWrap + s * (d_alpha - (pose.z() - robot.home.z()));
    if (rim_wrap < 0) {
      throw CableKinematicsError("cable " + std::to_string(i + 1) +
                                 ": unwound past its rim attachment (rim wrap " + std::to_string(rim_wrap) +
                                 " rad)");
    }
    const double pulley_wrap = kHomePulleyWrap - s * d_alpha;
    const Eigen::Vector2d n = -s * perp(u);  // outward normal at both tangent points
    g.rim_point.col(i) = p + r * n;
    g.pulley_point.col(i) = robot.pulleys[i] + rp * n;
    g.direction.col(i) = u;
    g.free_length[i] = L;
    g.length[i] = L + r * rim_wrap + rp * pulley_wrap;
    g.S.block<2, 1>(0, i) = u;
    g.S(2, i) = s * r;
  }
}

CableGeometry cable_geometry(const CableRobot& robot, const Eigen::Vector3d& pose) {
  CableGeometry g;
  cable_geometry(robot, pose, g);
  return g;
}

Eigen::VectorXd cable_lengths(const CableRobot& robot, const Eigen::Vector3d& pose) {
  return cable_geometry(robot, pose).length;
}

Eigen::MatrixXd structure_matrix(const CableRobot& robot, const Eigen::Vector3d& pose) {
  return cable_geometry(robot, pose).S;
}

Eigen::VectorXd motor_angles(const CableRobot& robot, const Eigen::Vector3d& pose) {
  return (cable_lengths(robot, robot.home) - cable_lengths(robot, pose)) / robot.pulley_radius;
}

bool inside_frame(const CableRobot& robot, const Eigen::Vector3d& pose) {
  if (!pose.allFinite()) return false;
  const Eigen::Array2d lo = pose.head<2>().array() - robot.radius;
  const Eigen::Array2d hi = pose.head<2>().array() + robot.radius;
  return (lo >= robot.frame_min.array()).all() && (hi <= robot.frame_max.array()).all();
}

ForwardKinematics forward_kinematics(const CableRobot& robot, const Eigen::VectorXd& phi,
                                     const Eigen::Vector3d& guess, double max_residual, int skip_cable) {
  const int m = robot.num_cables();
  if (skip_cable < -1 || skip_cable >= m || (skip_cable >= 0 && m - 1 < 3)) {
    throw std::invalid_argument("skip_cable: expected -1 or a cable index 0 … " + std::to_string(m - 1) +
                                " leaving at least 3 cables");
  }
  // The cables used: weight 1, the skipped one 0.
  Eigen::VectorXd w = Eigen::VectorXd::Ones(m);
  if (skip_cable >= 0) w[skip_cable] = 0.0;
  if (phi.size() != m) {
    throw std::invalid_argument("phi: expected " + std::to_string(m) + " motor angles, got " +
                                std::to_string(phi.size()));
  }
  if (!phi.allFinite()) throw std::invalid_argument("phi: must be finite");
  if (!guess.allFinite()) throw std::invalid_argument("guess: must be finite");
  const Eigen::VectorXd target = cable_lengths(robot, robot.home) - robot.pulley_radius * phi;

  // Gauss–Newton on ‖ℓ(p) − target‖², J = ∂ℓ/∂p = −Sᵀ: the step Δ = (S Sᵀ)⁻¹ S (ℓ − target),
  // halved while it does not reduce the residual (or leaves the valid configurations).
  constexpr int kMaxIterations = 50;
  constexpr double kTolerance = 1e-12;  // [m]; θ counted as r θ (its arc on the rim)
  ForwardKinematics fk;
  fk.pose = guess;
  CableGeometry g = cable_geometry(robot, fk.pose);
  Eigen::VectorXd res = (g.length - target).cwiseProduct(w);
  double f = res.norm();
  bool converged = false;
  for (int it = 1; it <= kMaxIterations && !converged; ++it) {
    fk.iterations = it;
    const Eigen::Matrix3d A = g.S * w.asDiagonal() * g.S.transpose();
    const Eigen::Vector3d step = A.ldlt().solve(g.S * res);
    if (!step.allFinite()) break;
    const double size = std::hypot(step.x(), step.y(), robot.radius * step.z());
    // Lengths no pose has exactly (quantised encoders, stretched cables) leave a
    // residual; Gauss–Newton then converges linearly and its steps stall at rounding
    // level, so there 1e-10 m is converged.
    if (size < kTolerance || (f > 1e-9 && size < 1e-10)) {
      fk.pose += step;
      g = cable_geometry(robot, fk.pose);
      res = (g.length - target).cwiseProduct(w);
      f = res.norm();
      converged = true;
      break;
    }
    double a = 1.0;
    bool accepted = false;
    for (int k = 0; k < 30 && !accepted; ++k, a *= 0.5) {
      const Eigen::Vector3d trial = fk.pose + a * step;
      try {
        CableGeometry gt = cable_geometry(robot, trial);
        const Eigen::VectorXd rt = (gt.length - target).cwiseProduct(w);
        if (rt.norm() <= f) {
          fk.pose = trial;
          g = std::move(gt);
          res = rt;
          f = res.norm();
          accepted = true;
        }
      } catch (const CableKinematicsError&) {
        // an invalid trial pose: shorten the step
      }
    }
    if (!accepted) {
      // No decrease along the step: a (least-squares) stationary point at rounding level.
      converged = size < 1e-9;
      break;
    }
  }
  fk.residual = f;
  auto pose_text = [&] {
    return "(" + std::to_string(fk.pose.x()) + " m, " + std::to_string(fk.pose.y()) + " m, " +
           std::to_string(fk.pose.z()) + " rad)";
  };
  if (!converged) {
    throw CableKinematicsError("forward kinematics: no convergence in " + std::to_string(fk.iterations) +
                               " iterations (at " + pose_text() + ", residual " + std::to_string(f) + " m)");
  }
  if (f > max_residual) {
    throw CableKinematicsError("forward kinematics: no pose has these cable lengths (least-squares residual " +
                               std::to_string(f) + " m > " + std::to_string(max_residual) + " m)");
  }
  if (!inside_frame(robot, fk.pose)) {
    throw CableKinematicsError("forward kinematics: the pose " + pose_text() + " is outside the frame");
  }
  return fk;
}

}  // namespace flexlab
