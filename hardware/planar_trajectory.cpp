// PlanarTrajectory: evaluation of the planar reference [x, y, θ, vx, vy, ω, ax, ay, α]
// (cubic, trapezoid, circle and hold segments in x–y, a sinusoid in θ), its
// validation and its JSON form, with errors that name the field.
#include "hardware/planar_trajectory.h"

#include <cmath>
#include <initializer_list>
#include <numbers>
#include <stdexcept>

#include "model/json_fields.h"

namespace flexlab {

using nlohmann::json;

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

std::string idx(const std::string& path, std::size_t i) { return path + "[" + std::to_string(i) + "]"; }

const char* kind_name(PathSegment::Kind k) {
  switch (k) {
    case PathSegment::Kind::cubic: return "cubic";
    case PathSegment::Kind::trapezoid: return "trapezoid";
    case PathSegment::Kind::circle: return "circle";
    case PathSegment::Kind::hold: return "hold";
  }
  return "unknown";
}

// ---- motion profiles --------------------------------------------------------

// A scalar profile σ(τ) with its first two time derivatives.
struct Profile {
  double s = 0, ds = 0, dds = 0;
};

// s(u) = 3u² − 2u³, u = τ / D: from 0 to 1 at rest at both ends.
Profile cubic_profile(double tau, double D) {
  const double u = tau / D;
  return {u * u * (3.0 - 2.0 * u), 6.0 * u * (1.0 - u) / D, (6.0 - 12.0 * u) / (D * D)};
}

// Trapezoidal speed from 0 to 1: acceleration a for t_a = f·D, cruise at the peak speed
// v = 1 / (D (1 − f)), deceleration −a for the last t_a (a = v / t_a).
Profile trapezoid_profile(double tau, double D, double f) {
  const double ta = f * D, v = 1.0 / (D - ta), a = v / ta;
  if (tau < ta) return {0.5 * a * tau * tau, a * tau, a};
  if (tau <= D - ta) return {0.5 * a * ta * ta + v * (tau - ta), v, 0.0};
  const double rest = D - tau;
  return {1.0 - 0.5 * a * rest * rest, a * rest, -a};
}

// ---- one segment ------------------------------------------------------------

struct PathPoint {
  Eigen::Vector2d p, v, a;
};

// The segment at time τ ∈ [0, D] after its start, beginning at p0.
PathPoint segment_point(const PathSegment& seg, const Eigen::Vector2d& p0, double tau) {
  const double D = seg.duration;
  switch (seg.kind) {
    case PathSegment::Kind::cubic:
    case PathSegment::Kind::trapezoid: {
      const Profile s = seg.kind == PathSegment::Kind::cubic ? cubic_profile(tau, D)
                                                             : trapezoid_profile(tau, D, seg.accel_fraction);
      const Eigen::Vector2d d = seg.to - p0;
      return {p0 + s.s * d, s.ds * d, s.dds * d};
    }
    case PathSegment::Kind::circle: {
      // The radius vector from the centre turned by φ = 2π·turns·s(u).
      const Profile s = cubic_profile(tau, D);
      const double phi = kTwoPi * seg.turns * s.s, dphi = kTwoPi * seg.turns * s.ds,
                   ddphi = kTwoPi * seg.turns * s.dds;
      const Eigen::Vector2d r0 = p0 - seg.center;
      const double c = std::cos(phi), sn = std::sin(phi);
      const Eigen::Vector2d r(c * r0.x() - sn * r0.y(), sn * r0.x() + c * r0.y());
      const Eigen::Vector2d perp(-r.y(), r.x());  // dr/dφ
      return {seg.center + r, dphi * perp, ddphi * perp - dphi * dphi * r};
    }
    case PathSegment::Kind::hold:
      break;
  }
  return {p0, Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
}

Eigen::Vector2d segment_end(const PathSegment& seg, const Eigen::Vector2d& p0) {
  switch (seg.kind) {
    case PathSegment::Kind::cubic:
    case PathSegment::Kind::trapezoid: return seg.to;
    case PathSegment::Kind::circle: return segment_point(seg, p0, seg.duration).p;
    case PathSegment::Kind::hold: break;
  }
  return p0;
}

// ---- value checks -----------------------------------------------------------

void check_point(const Eigen::Vector2d& p, const std::string& path) {
  for (int i = 0; i < 2; ++i) json_check_finite(p[i], idx(path, static_cast<std::size_t>(i)));
}

// ---- JSON reading -----------------------------------------------------------

Eigen::Vector2d to_point(const json& j, const std::string& path) {
  if (!j.is_array()) json_error(path, std::string("must be an array [x, y], got ") + j.type_name());
  if (j.size() != 2) json_error(path, "must have 2 entries (x, y), got " + std::to_string(j.size()));
  return {json_to_number(j[0], idx(path, 0)), json_to_number(j[1], idx(path, 1))};
}

PathSegment segment_from_json(const json& j, const std::string& p) {
  if (!j.is_object()) json_error(p, std::string("must be an object, got ") + j.type_name());
  const json& kind = json_require(j, "kind", p);
  if (!kind.is_string()) json_error(p + ".kind", std::string("must be a string, got ") + kind.type_name());
  const std::string k = kind.get<std::string>();
  PathSegment s;
  if (k == "cubic") {
    s.kind = PathSegment::Kind::cubic;
    json_check_keys(j, p, {"kind", "to", "duration"}, " for a cubic segment");
    s.to = to_point(json_require(j, "to", p), p + ".to");
  } else if (k == "trapezoid") {
    s.kind = PathSegment::Kind::trapezoid;
    json_check_keys(j, p, {"kind", "to", "duration", "accel_fraction"}, " for a trapezoid segment");
    s.to = to_point(json_require(j, "to", p), p + ".to");
    s.accel_fraction = json_number_or(j, "accel_fraction", p, s.accel_fraction);
  } else if (k == "circle") {
    s.kind = PathSegment::Kind::circle;
    json_check_keys(j, p, {"kind", "center", "turns", "duration"}, " for a circle segment");
    s.center = to_point(json_require(j, "center", p), p + ".center");
    s.turns = json_number_or(j, "turns", p, s.turns);
  } else if (k == "hold") {
    s.kind = PathSegment::Kind::hold;
    json_check_keys(j, p, {"kind", "duration"}, " for a hold segment");
  } else {
    json_error(p + ".kind", "unknown kind \"" + k + "\" (expected one of: cubic, trapezoid, circle, hold)");
  }
  s.duration = json_to_number(json_require(j, "duration", p), p + ".duration");
  return s;
}

json point_json(const Eigen::Vector2d& p) { return json::array({p.x(), p.y()}); }

}  // namespace

const std::vector<std::string>& planar_reference_labels() {
  static const std::vector<std::string> labels{"x", "y", "theta", "vx", "vy", "omega", "ax", "ay", "alpha"};
  return labels;
}

const std::vector<std::string>& planar_reference_units() {
  static const std::vector<std::string> units{"m", "m", "rad", "m/s", "m/s", "rad/s", "m/s²", "m/s²", "rad/s²"};
  return units;
}

// Field names in errors are those of the JSON form (theta.period, not theta_period).
void validate(const PlanarTrajectory& t, const std::string& path) {
  check_point(t.start, path + ".start");
  Eigen::Vector2d p = t.start;  // where each segment begins
  for (std::size_t i = 0; i < t.segments.size(); ++i) {
    const PathSegment& s = t.segments[i];
    const std::string sp = idx(path + ".segments", i);
    json_check_positive(s.duration, sp + ".duration");
    switch (s.kind) {
      case PathSegment::Kind::cubic:
        check_point(s.to, sp + ".to");
        break;
      case PathSegment::Kind::trapezoid:
        check_point(s.to, sp + ".to");
        json_check_finite(s.accel_fraction, sp + ".accel_fraction");
        if (!(s.accel_fraction > 0.0 && s.accel_fraction <= 0.5)) {
          json_error(sp + ".accel_fraction", "must be in (0, 0.5], got " + json_number_text(s.accel_fraction));
        }
        break;
      case PathSegment::Kind::circle: {
        check_point(s.center, sp + ".center");
        json_check_finite(s.turns, sp + ".turns");
        if (s.turns == 0.0) json_error(sp + ".turns", "must be != 0 (> 0 counter-clockwise), got 0");
        const double radius = (p - s.center).norm();
        if (!(radius > 0.0)) {
          json_error(sp + ".center", "is the point where the circle starts (" + json_number_text(p.x()) + ", " +
                                         json_number_text(p.y()) + "): the radius would be 0");
        }
        break;
      }
      case PathSegment::Kind::hold:
        break;
    }
    p = segment_end(s, p);
  }
  if (t.repeat) {
    if (t.segments.empty()) json_error(path + ".repeat", "a path without segments has nothing to repeat");
    if ((p - t.start).norm() > 1e-9) {
      json_error(path + ".repeat", "the path ends at (" + json_number_text(p.x()) + ", " + json_number_text(p.y()) +
                                       "), not at its start: it cannot repeat");
    }
  }
  json_check_finite(t.theta0, path + ".theta.offset");
  json_check_finite(t.theta_amplitude, path + ".theta.amplitude");
  json_check_positive(t.theta_period, path + ".theta.period");
  json_check_finite(t.theta_phase, path + ".theta.phase");
}

double path_duration(const PlanarTrajectory& t) {
  double d = 0.0;
  for (const PathSegment& s : t.segments) d += s.duration;
  return d;
}

void planar_reference_at(const PlanarTrajectory& t, double tau, Eigen::VectorXd& out) {
  if (std::isnan(tau)) throw std::invalid_argument("tau: must be a number, got nan");
  if (tau < 0.0) tau = 0.0;  // before the run: the reference at its start
  out.resize(kPlanarReferenceSize);
  const double tau_path = t.repeat ? std::fmod(tau, path_duration(t)) : tau;  // θ runs on

  // Walk to the segment holding τ: segment i covers [t_i, t_i + D_i).
  PathPoint point{t.start, Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
  double t0 = 0.0;
  for (const PathSegment& s : t.segments) {
    if (tau_path < t0 + s.duration) {
      point = segment_point(s, point.p, tau_path - t0);
      break;
    }
    point.p = segment_end(s, point.p);
    t0 += s.duration;
  }

  const double w = kTwoPi / t.theta_period, arg = w * tau + t.theta_phase;
  const double sn = std::sin(arg), c = std::cos(arg);
  out << point.p.x(), point.p.y(), t.theta0 + t.theta_amplitude * sn,  //
      point.v.x(), point.v.y(), t.theta_amplitude * w * c,                //
      point.a.x(), point.a.y(), -t.theta_amplitude * w * w * sn;
}

Eigen::VectorXd planar_reference_at(const PlanarTrajectory& t, double tau) {
  Eigen::VectorXd out(kPlanarReferenceSize);
  planar_reference_at(t, tau, out);
  return out;
}

PlanarTrajectory planar_trajectory_from_json(const json& j, const std::string& path) {
  json_check_keys(j, path, {"start", "segments", "theta", "repeat"});
  PlanarTrajectory t;
  if (const json* s = json_member(j, "start")) t.start = to_point(*s, path + ".start");
  const json& segs = json_require(j, "segments", path);
  if (!segs.is_array()) json_error(path + ".segments", std::string("must be an array, got ") + segs.type_name());
  for (std::size_t i = 0; i < segs.size(); ++i) {
    t.segments.push_back(segment_from_json(segs[i], idx(path + ".segments", i)));
  }
  if (const json* r = json_member(j, "repeat")) {
    if (!r->is_boolean()) json_error(path + ".repeat", std::string("must be true or false, got ") + r->type_name());
    t.repeat = r->get<bool>();
  }
  if (const json* th = json_member(j, "theta")) {
    const std::string tp = path + ".theta";
    json_check_keys(*th, tp, {"offset", "amplitude", "period", "phase"});
    t.theta0 = json_number_or(*th, "offset", tp, t.theta0);
    t.theta_amplitude = json_number_or(*th, "amplitude", tp, t.theta_amplitude);
    t.theta_period = json_number_or(*th, "period", tp, t.theta_period);
    t.theta_phase = json_number_or(*th, "phase", tp, t.theta_phase);
  }
  validate(t, path);
  return t;
}

json planar_trajectory_to_json(const PlanarTrajectory& t) {
  json segs = json::array();
  for (const PathSegment& s : t.segments) {
    json e = {{"kind", kind_name(s.kind)}};
    switch (s.kind) {
      case PathSegment::Kind::cubic:
        e["to"] = point_json(s.to);
        break;
      case PathSegment::Kind::trapezoid:
        e["to"] = point_json(s.to);
        e["accel_fraction"] = s.accel_fraction;
        break;
      case PathSegment::Kind::circle:
        e["center"] = point_json(s.center);
        e["turns"] = s.turns;
        break;
      case PathSegment::Kind::hold:
        break;
    }
    e["duration"] = s.duration;
    segs.push_back(std::move(e));
  }
  return {{"start", point_json(t.start)},
          {"segments", std::move(segs)},
          {"repeat", t.repeat},
          {"theta",
           {{"offset", t.theta0}, {"amplitude", t.theta_amplitude}, {"period", t.theta_period},
            {"phase", t.theta_phase}}}};
}

}  // namespace flexlab
