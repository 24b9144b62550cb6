#include "server/frame_poses.h"

#include <stdexcept>

#include "model/equilibrium.h"

namespace flexlab {

void FramePoseBuilder::solve_equilibrium(const Mechanism& m, const Eigen::VectorXd& q) {
  solved_q_ = q;
  try {
    u_e_ = static_equilibrium(m, q).u;
  } catch (const std::exception&) {  // a singular K (a free body): draw about the rigid pose
    u_e_ = Eigen::VectorXd::Zero(m.num_free());
  }
}

void FramePoseBuilder::build(const std::shared_ptr<const Mechanism>& m, const Eigen::VectorXd& x) {
  if (!m || x.size() != 2 * m->num_coords()) {
    poses_.clear();
    rigid_.clear();
    equilibrium_.clear();
    return;
  }
  const int nf = m->num_free(), nc = m->num_coords();
  node_poses(*m, x, ws_, poses_);
  // The rigid pose: the same q and q̇, every elastic DOF (and its rate) zero.
  work_ = x;
  work_.head(nf).setZero();
  work_.segment(nc, nf).setZero();
  node_poses(*m, work_, ws_, rigid_);
  const auto q = x.tail(nc - nf);
  if (m != solved_for_ || solved_q_.size() != q.size() || (q - solved_q_).cwiseAbs().maxCoeff() > kEquilibriumRetolerance) {
    solved_for_ = m;
    solve_equilibrium(*m, q);
  }
  work_.segment(nc, nf) = u_e_;
  node_poses(*m, work_, ws_, equilibrium_);
}

}  // namespace flexlab
