// FramePoses builder: the three sets of node poses a frame carries (server/protocol.h)
// for a mechanism's state x = [u̇, q̇, u, q]:
//   poses        the state as it is;
//   rigid        the same q with u = 0 (the ERLS ghost);
//   equilibrium  the same q with u = u_e(q), the static deflection under the plant's
//                gravity (model/equilibrium.h), about which the page exaggerates the
//                deformation, so ×200 shows the vibration and not the sag.
// u_e is solved again only when q has moved more than kEquilibriumRetolerance [rad]
// since the last solve or the mechanism changed (a plant override); a mechanism whose
// K(q) is singular draws about its rigid pose. No allocation once sized, except a solve.
#pragma once

#include <Eigen/Dense>
#include <memory>
#include <vector>

#include "model/mechanism.h"
#include "model/node_poses.h"
#include "server/protocol.h"

namespace flexlab {

inline constexpr double kEquilibriumRetolerance = 1e-3;  // [rad]

class FramePoseBuilder {
 public:
  /// Fills the three sets for state x of m (x.size() == 2·m.num_coords()); with no
  /// mechanism, or a state of another size, all three are empty.
  void build(const std::shared_ptr<const Mechanism>& m, const Eigen::VectorXd& x);
  FramePoses sets() const { return {poses_, rigid_, equilibrium_}; }

 private:
  void solve_equilibrium(const Mechanism& m, const Eigen::VectorXd& q);

  std::vector<NodePose> poses_, rigid_, equilibrium_;
  Eigen::VectorXd work_;  // a state with u replaced
  NodePoseWorkspace ws_;
  std::shared_ptr<const Mechanism> solved_for_;  // the mechanism u_e_ belongs to (kept alive: no reuse of its address)
  Eigen::VectorXd solved_q_, u_e_;
};

}  // namespace flexlab
