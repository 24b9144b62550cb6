#include "server/scene_export.h"

namespace flexlab {

namespace {

using nlohmann::json;

json vec3(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

json rows(const Eigen::Matrix3d& R) {
  json out = json::array();
  for (int i = 0; i < 3; ++i) out.push_back(json::array({R(i, 0), R(i, 1), R(i, 2)}));
  return out;
}

}  // namespace

nlohmann::json scene_json(const Mechanism& m) {
  json nodes = json::array();
  for (int n = 0; n < m.num_nodes(); ++n) {
    bool fixed = true;
    for (int k = 0; k < 6; ++k) fixed = fixed && m.dof_to_free[6 * n + k] < 0;
    nodes.push_back({{"id", n + 1},
                     {"position0", vec3(m.node_position0[n])},
                     {"body", m.node_body[n]},
                     {"fixed", fixed}});
  }
  json elements = json::array();
  for (const MechanismElement& el : m.elements) {
    elements.push_back({{"nodes", json::array({el.node[0] + 1, el.node[1] + 1})},
                        {"body", el.body},
                        {"length", el.mat.length},
                        {"width", el.section.width},
                        {"thickness", el.section.thickness},
                        {"R0", rows(el.R0)}});
  }
  json joints = json::array();
  for (const MechanismJoint& j : m.joints) {
    joints.push_back({{"name", j.name},
                      {"axis0", vec3(j.axis0)},
                      {"point0", vec3(j.point0)},
                      {"parent_body", j.parent_body >= 0 ? json(j.parent_body) : json(nullptr)},
                      {"child_body", j.child_body}});
  }
  json bodies = json::array();
  for (const MechanismBody& b : m.bodies) bodies.push_back(b.name);
  json points = json::object();
  for (const auto& [name, node] : m.point_node) points[name] = node + 1;
  return {{"name", m.name},
          {"nodes", std::move(nodes)},
          {"elements", std::move(elements)},
          {"joints", std::move(joints)},
          {"bodies", std::move(bodies)},
          {"tip_node", m.tip_node >= 0 ? json(m.tip_node + 1) : json(nullptr)},
          {"gravity", vec3(m.gravity)},
          {"point_nodes", std::move(points)}};
}

nlohmann::json cable_scene_json(const CableRobot& robot, const PlanarTrajectory* trajectory, int path_points) {
  nlohmann::json pulleys = nlohmann::json::array();
  for (const Eigen::Vector2d& c : robot.pulleys) pulleys.push_back({c.x(), c.y()});
  nlohmann::json path = nlohmann::json::array();
  if (trajectory && path_points >= 2) {
    const double d = path_duration(*trajectory);
    for (int i = 0; i < path_points; ++i) {
      const Eigen::VectorXd r = planar_reference_at(*trajectory, d * i / (path_points - 1));
      path.push_back({r[0], r[1]});
    }
  }
  return {{"name", robot.name},
          {"radius", robot.radius},
          {"pulley_radius", robot.pulley_radius},
          {"pulleys", std::move(pulleys)},
          {"rim_side", robot.rim_side},
          {"frame_min", {robot.frame_min.x(), robot.frame_min.y()}},
          {"frame_max", {robot.frame_max.x(), robot.frame_max.y()}},
          {"tension_min", robot.tension_min},
          {"tension_max", robot.tension_max},
          {"home", {robot.home.x(), robot.home.y(), robot.home.z()}},
          {"path", std::move(path)}};
}

}  // namespace flexlab
