// The wrench-feasible workspace map against a brute-force oracle: at sampled cells,
// a wrench box is feasible iff for each of its corners some λ on a fine scan of the
// solution line T_p + Nλ meets every limit — computed here from S alone (its SVD),
// not through the tension calculation. Also the frame's mirror symmetry and the
// shrinking of the workspace with a larger wrench box.
#include <gtest/gtest.h>

#include <cmath>

#include "hardware/experiment/cable/cable_workspace.h"
#include "model/cable_robot.h"

using namespace flexlab;

namespace test_cable_workspace {

const std::string kConfig = FLEXLAB_CONFIG_DIR;

// Feasible by scanning λ: T = S⁺F + n λ with n the right singular vector of the zero
// singular value.
bool feasible_by_scan(const Eigen::MatrixXd& S, const Eigen::Vector3d& F, double t_min, double t_max) {
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(S, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::VectorXd Tp = svd.solve(F);
  const Eigen::VectorXd n = svd.matrixV().col(3);
  for (double lam = -40; lam <= 40; lam += 1e-3) {
    const Eigen::VectorXd T = Tp + lam * n;
    if (T.minCoeff() >= t_min && T.maxCoeff() <= t_max) return true;
  }
  return false;
}

TEST(CableWorkspace, CellsAgreeWithABruteForceScanOfTheSolutionLine) {
  const CableRobot robot = load_cable_robot(kConfig + "/robots/feriba3.json");
  WorkspaceGrid g;
  g.lo = robot.frame_min;
  g.hi = robot.frame_max;
  g.nx = g.ny = 13;
  g.theta = 0.2;
  const Eigen::Vector3d w(1.5, 1.0, 0.02);
  const TensionLimits lim{robot.tension_min, robot.tension_max};
  const WorkspaceMap map = wrench_feasible_workspace(robot, g, w, lim);
  int checked = 0, feasible = 0, infeasible = 0;
  for (int j = 0; j < g.ny; j += 2) {
    for (int i = 0; i < g.nx; i += 2) {
      const double x = g.lo.x() + (g.hi.x() - g.lo.x()) * i / (g.nx - 1);
      const double y = g.lo.y() + (g.hi.y() - g.lo.y()) * j / (g.ny - 1);
      const Eigen::Vector3d pose(x, y, g.theta);
      if (!inside_frame(robot, pose)) {
        EXPECT_TRUE(std::isnan(map.margin(j, i))) << x << ", " << y;
        continue;
      }
      const Eigen::MatrixXd S = structure_matrix(robot, pose);
      bool all = true;
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d F((c & 1 ? 1 : -1) * w[0], (c & 2 ? 1 : -1) * w[1], (c & 4 ? 1 : -1) * w[2]);
        all = all && feasible_by_scan(S, F, lim.t_min, lim.t_max);
      }
      // The scan's step (1e-3 N) can miss a margin thinner than that: skip the edge.
      if (std::abs(map.margin(j, i)) < 2e-3) continue;
      EXPECT_EQ(map.margin(j, i) >= 0, all) << "cell (" << x << ", " << y << ") margin " << map.margin(j, i);
      ++checked;
      (all ? feasible : infeasible)++;
    }
  }
  std::printf("workspace: %d cells checked, %d feasible, %d not; %ld of %d feasible in the map\n", checked, feasible,
              infeasible, map.feasible_cells, g.nx * g.ny);
  EXPECT_GT(feasible, 3);
  EXPECT_GT(infeasible, 3);
}

TEST(CableWorkspace, MirrorSymmetricAndShrinkingWithTheWrench) {
  // The frame is mirror-symmetric about x = 0 (with the moment's sign flipped, which
  // the symmetric box does not see), so at θ = 0 the map is too.
  const CableRobot robot = load_cable_robot(kConfig + "/robots/feriba3.json");
  WorkspaceGrid g;
  g.lo = robot.frame_min;
  g.hi = robot.frame_max;
  g.nx = g.ny = 21;
  const TensionLimits lim{robot.tension_min, robot.tension_max};
  const WorkspaceMap small = wrench_feasible_workspace(robot, g, Eigen::Vector3d(0.5, 0.5, 0.005), lim);
  const WorkspaceMap large = wrench_feasible_workspace(robot, g, Eigen::Vector3d(2.0, 2.0, 0.02), lim);
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      const double a = small.margin(j, i), b = small.margin(j, g.nx - 1 - i);
      if (std::isnan(a) || std::isnan(b)) {
        EXPECT_EQ(std::isnan(a), std::isnan(b));
        continue;
      }
      EXPECT_NEAR(a, b, 1e-9) << i << ", " << j;
      EXPECT_LE(large.margin(j, i), a + 1e-12);
    }
  }
  EXPECT_GT(small.feasible_cells, large.feasible_cells);
  EXPECT_GT(large.feasible_cells, 0);
}

TEST(CableWorkspace, BadGridNamesTheField) {
  const CableRobot robot = load_cable_robot(kConfig + "/robots/feriba3.json");
  WorkspaceGrid g;
  g.lo = robot.frame_min;
  g.hi = robot.frame_max;
  g.nx = 1;
  try {
    wrench_feasible_workspace(robot, g, Eigen::Vector3d::Ones(), {});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("grid.nx:", 0), 0u) << e.what();
  }
  g.nx = 5;
  try {
    wrench_feasible_workspace(robot, g, Eigen::Vector3d(1, -1, 0), {});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("wrench:", 0), 0u) << e.what();
  }
}

}  // namespace test_cable_workspace
