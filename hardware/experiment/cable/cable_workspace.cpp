// Wrench-feasible workspace: the worst tension margin over the wrench box's corners.
#include "hardware/experiment/cable/cable_workspace.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace flexlab {

namespace {

double coordinate(double lo, double hi, int n, int i) { return lo + (hi - lo) * i / (n - 1); }

}  // namespace

WorkspaceMap wrench_feasible_workspace(const CableRobot& robot, const WorkspaceGrid& g,
                                       const Eigen::Vector3d& wrench, const TensionLimits& limits) {
  if (g.nx < 2 || g.nx > 401) throw std::invalid_argument("grid.nx: must be in [2, 401], got " + std::to_string(g.nx));
  if (g.ny < 2 || g.ny > 401) throw std::invalid_argument("grid.ny: must be in [2, 401], got " + std::to_string(g.ny));
  if (!g.lo.allFinite() || !g.hi.allFinite() || !(g.hi.array() > g.lo.array()).all()) {
    throw std::invalid_argument("grid.hi: must exceed grid.lo in x and y (finite)");
  }
  if (!std::isfinite(g.theta)) throw std::invalid_argument("grid.theta: must be finite");
  if (!wrench.allFinite() || (wrench.array() < 0).any()) {
    throw std::invalid_argument("wrench: the half-widths must be finite and >= 0");
  }
  WorkspaceMap map;
  map.grid = g;
  map.wrench = wrench;
  map.margin.setConstant(g.ny, g.nx, std::numeric_limits<double>::quiet_NaN());
  CableTensions ct;
  Eigen::VectorXd F(3);
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      const Eigen::Vector3d pose(coordinate(g.lo.x(), g.hi.x(), g.nx, i), coordinate(g.lo.y(), g.hi.y(), g.ny, j),
                                 g.theta);
      if (!inside_frame(robot, pose)) continue;
      Eigen::MatrixXd S;
      try {
        S = structure_matrix(robot, pose);
      } catch (const CableKinematicsError&) {
        continue;
      }
      double worst = std::numeric_limits<double>::infinity();
      for (int corner = 0; corner < 8; ++corner) {
        for (int a = 0; a < 3; ++a) F[a] = ((corner >> a) & 1 ? 1.0 : -1.0) * wrench[a];
        cable_tensions(S, F, limits, TensionMethod::max_margin, ct);
        worst = std::min(worst, ct.margin);
      }
      map.margin(j, i) = worst;
      if (worst >= 0) ++map.feasible_cells;
    }
  }
  return map;
}

nlohmann::json workspace_to_json(const WorkspaceMap& m, const TensionLimits& limits) {
  nlohmann::json j;
  const WorkspaceGrid& g = m.grid;
  for (int i = 0; i < g.nx; ++i) j["x"].push_back(coordinate(g.lo.x(), g.hi.x(), g.nx, i));
  for (int k = 0; k < g.ny; ++k) j["y"].push_back(coordinate(g.lo.y(), g.hi.y(), g.ny, k));
  j["theta"] = g.theta;
  j["wrench"] = {m.wrench[0], m.wrench[1], m.wrench[2]};
  j["t_min"] = limits.t_min;
  j["t_max"] = limits.t_max;
  nlohmann::json rows = nlohmann::json::array();
  for (int k = 0; k < g.ny; ++k) {
    nlohmann::json row = nlohmann::json::array();
    for (int i = 0; i < g.nx; ++i) {
      const double v = m.margin(k, i);
      row.push_back(std::isnan(v) ? nlohmann::json(nullptr) : nlohmann::json(v));
    }
    rows.push_back(std::move(row));
  }
  j["margin"] = std::move(rows);
  j["feasible_cells"] = m.feasible_cells;
  return j;
}

}  // namespace flexlab
