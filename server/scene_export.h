// Scene export: the static description a browser needs to draw a mechanism in 3D —
// nodes at q = 0, beam elements with their sections and frames, joints, bodies,
// named points, gravity. The WebSocket "hello" message and
// GET /api/mechanisms/{name}/scene carry it; the moving part (node poses per frame)
// comes from model/node_poses.h.
//
// Node numbers are 1-based here (node n carries u_{6(n−1)+1} … u_{6(n−1)+6}, as a
// person sees them); body and joint indices are 0-based indices into "bodies" and
// "joints". SI units: m; R0 is the element frame at q = 0 (columns: local x along
// the element, y along the section width, z along the thickness), as rows:
// R0[i][j] = R0(i, j).
//
//   { "name", "nodes": [{ "id", "position0": [x,y,z], "body", "fixed" }],
//     "elements": [{ "nodes": [a, b], "body", "length", "width", "thickness", "R0" }],
//     "joints": [{ "name", "axis0", "point0", "parent_body" (null: ground), "child_body" }],
//     "bodies": [names], "tip_node": id or null, "gravity": [gx,gy,gz],
//     "point_nodes": { point name: id } }
#pragma once

#include <nlohmann/json.hpp>

#include "hardware/planar_trajectory.h"
#include "model/cable_robot.h"
#include "model/mechanism.h"

namespace flexlab {

/// The scene of mechanism m as above. "fixed" is true when all six DOFs of the
/// node are removed.
nlohmann::json scene_json(const Mechanism& m);

/// The static description of a cable robot for the dashboard (a cable session's
/// layout.cable), SI units, positions in the robot's plane:
///   { "name", "radius", "pulley_radius", "pulleys": [[x, y] …], "rim_side": [±1 …],
///     "frame_min": [x, y], "frame_max": [x, y], "tension_min", "tension_max", "home": [x, y, θ],
///     "path": [[x, y] …] }   path: the trajectory's x–y path sampled at `path_points`
///                            times over its duration (empty without a trajectory)
nlohmann::json cable_scene_json(const CableRobot& robot, const PlanarTrajectory* trajectory, int path_points = 400);

}  // namespace flexlab
