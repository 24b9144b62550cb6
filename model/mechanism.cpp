#include "model/mechanism.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

#include "model/config_files.h"
#include "model/field_error.h"
#include "model/json_fields.h"

namespace flexlab {

std::string Mechanism::free_label(int i) const { return "u" + std::to_string(free_to_dof[i] + 1); }

std::vector<std::string> Mechanism::state_labels() const {
  std::vector<std::string> labels;
  labels.reserve(2 * num_coords());
  for (int i = 0; i < num_free(); ++i) labels.push_back("d" + free_label(i));
  for (const auto& j : joints) labels.push_back("d" + j.name);
  for (int i = 0; i < num_free(); ++i) labels.push_back(free_label(i));
  for (const auto& j : joints) labels.push_back(j.name);
  return labels;
}

std::vector<std::string> Mechanism::state_units() const {
  std::vector<std::string> units;
  units.reserve(2 * num_coords());
  for (int i = 0; i < num_free(); ++i) units.push_back(free_to_dof[i] % 6 < 3 ? "m/s" : "rad/s");
  for (std::size_t j = 0; j < joints.size(); ++j) units.push_back("rad/s");
  for (int i = 0; i < num_free(); ++i) units.push_back(free_to_dof[i] % 6 < 3 ? "m" : "rad");
  for (std::size_t j = 0; j < joints.size(); ++j) units.push_back("rad");
  return units;
}

int Mechanism::state_index(const std::string& label) const {
  const auto labels = state_labels();
  auto it = std::find(labels.begin(), labels.end(), label);
  return it == labels.end() ? -1 : static_cast<int>(it - labels.begin());
}

int Mechanism::require_state_index(const std::string& label, const std::string& path) const {
  const int k = state_index(label);
  if (k < 0) throw FieldError(path, "unknown state \"" + label.substr(0, 64) + "\" (use " + state_label_hint() + ")");
  return k;
}

std::string Mechanism::state_label_hint() const {
  const auto range = [&](const std::string& d) {
    if (num_free() == 0) return std::string();
    const std::string first = d + free_label(0), last = d + free_label(num_free() - 1);
    return (num_free() == 1 ? first : first + " … " + last) + ", ";
  };
  std::string out = range("");
  for (const auto& j : joints) out += j.name + ", ";
  out += range("d");
  for (const auto& j : joints) out += "d" + j.name + ", ";
  return out.substr(0, out.size() - 2);
}

namespace {

using nlohmann::json;

Material material_from_json(const json& j, const std::string& p, const MechanismOverrides& o) {
  Material m;
  m.E = json_number(j, "E", p, NAN, 1.0) * o.E_scale;
  m.nu = json_number(j, "nu", p, 0.3, 0.0, 0.4999);
  m.rho = json_number(j, "rho", p, NAN, 1e-6) * o.rho_scale;
  return m;
}

Section section_from_json(const json& j, const std::string& p) {
  const std::string type = json_string(j, "type", p, "rectangle");
  if (type != "rectangle") json_error(p + ".type", "only \"rectangle\" is supported");
  Section s;
  s.width = json_number(j, "width", p, NAN, 1e-6, 10.0);
  s.thickness = json_number(j, "thickness", p, NAN, 1e-6, 10.0);
  return s;
}

// Element frame: x along the beam, y as close to `y_axis` as orthogonality allows.
Eigen::Matrix3d element_frame(const Eigen::Vector3d& from, const Eigen::Vector3d& to,
                              const Eigen::Vector3d& y_hint, const std::string& p) {
  const Eigen::Vector3d x = (to - from).normalized();
  Eigen::Vector3d y = y_hint - y_hint.dot(x) * x;
  if (y.norm() < 1e-6 * y_hint.norm() || y_hint.norm() == 0.0) {
    json_error(p + ".y_axis", "must not be parallel to the beam");
  }
  y.normalize();
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = y;
  R.col(2) = x.cross(y);
  return R;
}

}  // namespace

Mechanism mechanism_from_json(const json& c, const MechanismOverrides& o) {
  const std::string P = "mechanism";
  if (!c.is_object()) json_error(P, "expected an object");
  Mechanism m;
  m.name = json_string(c, "name", P, "mechanism");

  std::map<std::string, Material> materials;
  const json& mats = json_require(c, "materials", P);
  if (!mats.is_object() || mats.empty()) json_error(P + ".materials", "expected a non-empty object");
  for (auto it = mats.begin(); it != mats.end(); ++it) {
    materials[it.key()] = material_from_json(it.value(), P + ".materials." + it.key(), o);
  }
  std::map<std::string, Section> sections;
  const json& secs = json_require(c, "sections", P);
  if (!secs.is_object() || secs.empty()) json_error(P + ".sections", "expected a non-empty object");
  for (auto it = secs.begin(); it != secs.end(); ++it) {
    sections[it.key()] = section_from_json(it.value(), P + ".sections." + it.key());
  }
  std::map<std::string, Eigen::Vector3d> points;
  const json& pts = json_require(c, "points", P);
  if (!pts.is_object()) json_error(P + ".points", "expected an object");
  for (auto it = pts.begin(); it != pts.end(); ++it) {
    points[it.key()] = json_vector3(pts, it.key(), P + ".points") * o.length_scale;
  }
  auto point_ref = [&](const json& j, const std::string& key, const std::string& p) {
    const std::string name = json_string(j, key, p);
    if (!points.count(name)) json_error(p + "." + key, "unknown point \"" + name + "\"");
    return name;
  };
  auto node_of_point = [&](const std::string& name) {
    auto it = m.point_node.find(name);
    if (it != m.point_node.end()) return it->second;
    m.node_position0.push_back(points.at(name));
    m.node_body.push_back(0);
    const int n = m.num_nodes() - 1;
    m.point_node[name] = n;
    return n;
  };

  // Bodies and their beams → nodes and elements.
  const json& bodies = json_require(c, "bodies", P);
  if (!bodies.is_array() || bodies.empty()) json_error(P + ".bodies", "expected a non-empty array");
  std::map<std::string, int> body_index;
  for (size_t b = 0; b < bodies.size(); ++b) {
    const std::string bp = P + ".bodies[" + std::to_string(b) + "]";
    MechanismBody body;
    body.name = json_string(bodies[b], "name", bp);
    if (body_index.count(body.name) || body.name == "ground") {
      json_error(bp + ".name", "duplicate or reserved body name \"" + body.name + "\"");
    }
    body_index[body.name] = static_cast<int>(b);
    m.bodies.push_back(body);
    const json& beams = json_require(bodies[b], "beams", bp);
    if (!beams.is_array() || beams.empty()) json_error(bp + ".beams", "expected a non-empty array");
    for (size_t k = 0; k < beams.size(); ++k) {
      const std::string kp = bp + ".beams[" + std::to_string(k) + "]";
      const json& beam = beams[k];
      const std::string from = point_ref(beam, "from", kp);
      const std::string to = point_ref(beam, "to", kp);
      const Eigen::Vector3d a = points.at(from), e = points.at(to);
      if ((e - a).norm() < 1e-9) json_error(kp, "beam has zero length");
      int ne = static_cast<int>(json_integer(beam, "elements", kp, 2, 1, 1000));
      if (o.elements_per_beam > 0) ne = o.elements_per_beam;
      const std::string mat = json_string(beam, "material", kp);
      if (!materials.count(mat)) json_error(kp + ".material", "unknown material \"" + mat + "\"");
      const std::string sec = json_string(beam, "section", kp);
      if (!sections.count(sec)) json_error(kp + ".section", "unknown section \"" + sec + "\"");
      const Eigen::Matrix3d R0 = element_frame(a, e, json_vector3(beam, "y_axis", kp), kp);
      const BeamElementMatrices mats_e =
          beam_element_matrices((e - a).norm() / ne, sections.at(sec), materials.at(mat));
      int prev = node_of_point(from);
      for (int i = 1; i <= ne; ++i) {
        int next;
        if (i == ne) {
          next = node_of_point(to);
        } else {
          m.node_position0.push_back(a + (e - a) * (double(i) / ne));
          m.node_body.push_back(0);
          next = m.num_nodes() - 1;
        }
        MechanismElement el;
        el.node[0] = prev;
        el.node[1] = next;
        el.body = static_cast<int>(b);
        el.R0 = R0;
        el.mat = mats_e;
        el.section = sections.at(sec);
        el.rho = materials.at(mat).rho;
        m.elements.push_back(el);
        m.node_body[prev] = static_cast<int>(b);
        m.node_body[next] = static_cast<int>(b);
        prev = next;
      }
    }
  }

  // Joints, ordered so that a parent body's joint precedes its children's.
  std::vector<MechanismJoint> joints;
  if (c.contains("joints")) {
    const json& js = c["joints"];
    if (!js.is_array()) json_error(P + ".joints", "expected an array");
    std::set<int> children;
    for (size_t i = 0; i < js.size(); ++i) {
      const std::string jp = P + ".joints[" + std::to_string(i) + "]";
      MechanismJoint j;
      j.name = json_string(js[i], "name", jp);
      const std::string type = json_string(js[i], "type", jp, "revolute");
      if (type != "revolute") json_error(jp + ".type", "only \"revolute\" joints are supported");
      j.point0 = points.at(point_ref(js[i], "point", jp));
      j.axis0 = json_vector3(js[i], "axis", jp);
      if (j.axis0.norm() < 1e-12) json_error(jp + ".axis", "must be non-zero");
      j.axis0.normalize();
      const std::string parent = json_string(js[i], "parent", jp);
      const std::string child = json_string(js[i], "child", jp);
      if (parent == "ground") {
        j.parent_body = -1;
      } else if (body_index.count(parent)) {
        j.parent_body = body_index[parent];
      } else {
        json_error(jp + ".parent", "unknown body \"" + parent + "\"");
      }
      if (!body_index.count(child)) json_error(jp + ".child", "unknown body \"" + child + "\"");
      j.child_body = body_index[child];
      if (children.count(j.child_body)) json_error(jp + ".child", "body already has a joint");
      if (j.child_body == j.parent_body) json_error(jp + ".child", "a joint needs two bodies");
      children.insert(j.child_body);
      j.rotor_inertia = json_number(js[i], "rotor_inertia", jp, 0.0, 0.0);
      joints.push_back(j);
    }
  }
  std::vector<bool> placed(m.bodies.size(), false);
  for (size_t b = 0; b < m.bodies.size(); ++b) {
    bool has_joint = std::any_of(joints.begin(), joints.end(),
                                 [&](const MechanismJoint& j) { return j.child_body == int(b); });
    if (!has_joint) placed[b] = true;  // welded to the ground
  }
  while (m.joints.size() < joints.size()) {
    bool progress = false;
    for (const auto& j : joints) {
      if (placed[j.child_body]) continue;
      if (j.parent_body >= 0 && !placed[j.parent_body]) continue;
      const int ji = static_cast<int>(m.joints.size());
      m.joints.push_back(j);
      m.bodies[j.child_body].chain =
          j.parent_body >= 0 ? m.bodies[j.parent_body].chain : std::vector<int>{};
      m.bodies[j.child_body].chain.push_back(ji);
      placed[j.child_body] = true;
      progress = true;
    }
    if (!progress) json_error(P + ".joints", "joints form a loop; only open chains are supported");
  }

  // Removed DOFs: all six at fixed points.
  std::vector<bool> removed(6 * m.num_nodes(), false);
  const json& fixed = json_require(c, "fixed_points", P);
  if (!fixed.is_array() || fixed.empty()) json_error(P + ".fixed_points", "expected a non-empty array");
  for (size_t i = 0; i < fixed.size(); ++i) {
    const std::string fp = P + ".fixed_points[" + std::to_string(i) + "]";
    if (!fixed[i].is_string() || !m.point_node.count(fixed[i].get<std::string>())) {
      json_error(fp, "expected the name of a point used by a beam");
    }
    const int n = m.point_node.at(fixed[i].get<std::string>());
    for (int d = 0; d < 6; ++d) removed[6 * n + d] = true;
  }
  m.dof_to_free.assign(6 * m.num_nodes(), -1);
  for (int g = 0; g < 6 * m.num_nodes(); ++g) {
    if (!removed[g]) {
      m.dof_to_free[g] = m.num_free();
      m.free_to_dof.push_back(g);
    }
  }

  if (c.contains("lumped_masses")) {
    const json& ls = c["lumped_masses"];
    if (!ls.is_array()) json_error(P + ".lumped_masses", "expected an array");
    for (size_t i = 0; i < ls.size(); ++i) {
      const std::string lp = P + ".lumped_masses[" + std::to_string(i) + "]";
      const std::string pt = point_ref(ls[i], "point", lp);
      if (!m.point_node.count(pt)) json_error(lp + ".point", "point is not on a beam");
      LumpedMass l;
      l.node = m.point_node.at(pt);
      l.body = m.node_body[l.node];
      l.mass = json_number(ls[i], "mass", lp, NAN, 0.0);
      if (ls[i].contains("inertia")) l.inertia = json_vector3(ls[i], "inertia", lp);
      if (l.inertia.minCoeff() < 0) json_error(lp + ".inertia", "must be >= 0");
      if (l.mass > 0 || l.inertia.maxCoeff() > 0) m.lumped.push_back(l);
    }
  }
  if (c.contains("damping")) {
    m.alpha = json_number(c["damping"], "alpha", P + ".damping", 0.0, 0.0);
    m.beta = json_number(c["damping"], "beta", P + ".damping", 0.0, 0.0);
  }
  if (o.rayleigh_alpha >= 0) m.alpha = o.rayleigh_alpha;
  if (o.rayleigh_beta >= 0) m.beta = o.rayleigh_beta;
  m.alpha *= o.damping_scale;
  m.beta *= o.damping_scale;
  if (o.zero_damping) m.alpha = m.beta = 0.0;
  m.gravity = c.contains("gravity") ? json_vector3(c, "gravity", P) : Eigen::Vector3d(0, -9.81, 0);
  if (o.zero_gravity) m.gravity.setZero();
  m.tip_node = m.point_node.count("tip") ? m.point_node.at("tip") : -1;
  return m;
}

Mechanism load_mechanism(const std::string& path, const MechanismOverrides& o) {
  const std::string name = std::filesystem::path(path).filename().string();
  return mechanism_from_json(load_config(path, name, "mechanism"), o);
}

MechanismOverrides mechanism_overrides_from_json(const nlohmann::json& c, const std::string& key,
                                                 const std::string& path, MechanismOverrides o) {
  if (!c.contains(key)) return o;
  const nlohmann::json& j = c[key];
  const std::string p = path + "." + key;
  if (!j.is_object()) json_error(p, "expected an object");
  static const char* known[] = {"E_scale", "rho_scale", "length_scale", "elements_per_beam",
                                "zero_gravity", "zero_damping", "damping_scale", "rayleigh_alpha", "rayleigh_beta"};
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (std::find(std::begin(known), std::end(known), it.key()) == std::end(known)) {
      json_error(p + "." + it.key(), "unknown override");
    }
  }
  o.E_scale = json_number(j, "E_scale", p, o.E_scale, 1e-6, 1e9);
  o.rho_scale = json_number(j, "rho_scale", p, o.rho_scale, 1e-6, 1e6);
  o.length_scale = json_number(j, "length_scale", p, o.length_scale, 1e-3, 1e3);
  o.elements_per_beam = static_cast<int>(json_integer(j, "elements_per_beam", p, o.elements_per_beam, 0, kMaxElementsPerBeam));
  o.zero_gravity = json_bool(j, "zero_gravity", p, o.zero_gravity);
  o.zero_damping = json_bool(j, "zero_damping", p, o.zero_damping);
  o.damping_scale = json_number(j, "damping_scale", p, o.damping_scale, 0.0, 1e3);
  const auto rayleigh = [&](const char* k, double current, double hi) {
    if (!j.contains(k)) return current;
    return j[k].is_null() ? -1.0 : json_number(j, k, p, 0.0, 0.0, hi);
  };
  o.rayleigh_alpha = rayleigh("rayleigh_alpha", o.rayleigh_alpha, 1e3);
  o.rayleigh_beta = rayleigh("rayleigh_beta", o.rayleigh_beta, 1e-3);
  return o;
}

nlohmann::json mechanism_overrides_to_json(const MechanismOverrides& o) {
  return {{"E_scale", o.E_scale},           {"rho_scale", o.rho_scale},       {"length_scale", o.length_scale},
          {"elements_per_beam", o.elements_per_beam}, {"zero_gravity", o.zero_gravity}, {"zero_damping", o.zero_damping},
          {"damping_scale", o.damping_scale},
          {"rayleigh_alpha", o.rayleigh_alpha >= 0 ? nlohmann::json(o.rayleigh_alpha) : nlohmann::json()},
          {"rayleigh_beta", o.rayleigh_beta >= 0 ? nlohmann::json(o.rayleigh_beta) : nlohmann::json()}};
}

}  // namespace flexlab
