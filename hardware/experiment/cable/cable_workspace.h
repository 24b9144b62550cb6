// The wrench-feasible workspace of a cable robot: the poses where every wrench of a
// given set can be made with all tensions in [t_min, t_max].
//
// The wrench set is a box |Fx| ≤ w_x, |Fy| ≤ w_y, |M| ≤ w_M ([N], [N], [N·m]). At a
// pose the wrenches the tensions can make form a convex set (the image of the box
// of tensions under S), so the whole box is feasible iff its 8 corners are. Each
// cell of a grid over x–y at a fixed θ gets the smallest tension margin over the
// corners (control/cable_tension.h, max_margin: the most any λ can give) — ≥ 0 when
// feasible, negative by the missing tension otherwise — or NaN where the pose is
// not valid (the disc outside the frame, a pulley overlapping it).
#pragma once

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "control/cable_tension.h"
#include "model/cable_robot.h"

namespace flexlab {

struct WorkspaceGrid {
  Eigen::Vector2d lo, hi;   // the grid's corners [m]
  int nx = 41, ny = 41;     // cells per axis (≥ 2, ≤ 401)
  double theta = 0;         // the disc's orientation [rad]
};

struct WorkspaceMap {
  WorkspaceGrid grid;
  Eigen::Vector3d wrench;   // the box's half-widths
  Eigen::MatrixXd margin;   // ny × nx [N]: row j is y_j, column i is x_i; NaN: no valid pose
  long feasible_cells = 0;
};

/// std::invalid_argument naming the field for a bad grid ("grid.nx: …") or wrench.
WorkspaceMap wrench_feasible_workspace(const CableRobot& robot, const WorkspaceGrid& grid,
                                       const Eigen::Vector3d& wrench, const TensionLimits& limits);

/// {"x": [...], "y": [...], "theta", "wrench", "t_min", "t_max", "margin": [[row y0], …]
///  (null where no valid pose), "feasible_cells"}.
nlohmann::json workspace_to_json(const WorkspaceMap& map, const TensionLimits& limits);

}  // namespace flexlab
