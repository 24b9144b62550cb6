#include "model/linear_plant.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <unsupported/Eigen/MatrixFunctions>

namespace flexlab {

LinearPlant::LinearPlant(LinearModel model, int tip_node)
    : model_(std::move(model)),
      num_joints_(static_cast<int>(model_.equilibrium.q.size())),
      tip_node_(tip_node) {
  x_ = model_.equilibrium.x;
  dx_ = Eigen::VectorXd::Zero(x_.size());
  dv_ = Eigen::VectorXd::Zero(model_.G.cols());
}

void LinearPlant::reset(double t0, const Eigen::VectorXd& x0) {
  if (x0.size() != num_states()) {
    throw std::invalid_argument("x0: expected " + std::to_string(num_states()) + " states");
  }
  if (!x0.allFinite()) throw std::invalid_argument("x0: must be finite");
  t_ = t0;
  x_ = x0;
  dx_ = x0 - model_.equilibrium.x;
  dv_.setZero();
  dv_.head(num_joints_) = -model_.input_e.head(num_joints_);
}

void LinearPlant::set_input(const Eigen::VectorXd& torque, const std::vector<NodalLoad>& loads) {
  if (torque.size() != num_joints_) {
    throw std::invalid_argument("torque: expected " + std::to_string(num_joints_) + " values");
  }
  if (!torque.allFinite()) throw std::invalid_argument("torque: must be finite");
  Eigen::VectorXd v = Eigen::VectorXd::Zero(dv_.size());
  v.head(num_joints_) = torque;
  for (size_t i = 0; i < loads.size(); ++i) {
    const std::string p = "loads[" + std::to_string(i) + "]";
    if (loads[i].node != tip_node_) {
      throw std::invalid_argument(p + ".node: the linear model only has a tip force input (node " +
                                  std::to_string(tip_node_) + ")");
    }
    if (!loads[i].force.allFinite()) throw std::invalid_argument(p + ".force: must be finite");
    if (loads[i].moment.squaredNorm() > 0) {
      throw std::invalid_argument(p + ".moment: the linear model has no moment input");
    }
    v.tail(3) += loads[i].force;
  }
  dv_ = v - model_.input_e;
}

void LinearPlant::discretize(double h) {
  const int n = num_states(), m = static_cast<int>(model_.G.cols());
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n + m, n + m);
  A.topLeftCorner(n, n) = model_.F * h;
  A.topRightCorner(n, m) = model_.G * h;
  const Eigen::MatrixXd E = A.exp();
  Phi_ = E.topLeftCorner(n, n);
  Gamma_ = E.topRightCorner(n, m);
  h_cached_ = h;
  ++discretizations_;
}

void LinearPlant::advance_to(double t) {
  if (t < t_) throw std::invalid_argument("advance_to: t is before the plant time");
  const double h = t - t_;
  if (h == 0) return;
  // The same step up to the rounding of t (h = t_{k+1} − t_k carries ~ulp(t) of error,
  // relatively 4e-12 at t = 20 s, Ts = 1 ms: a fixed relative tolerance re-did the
  // exponential nearly every period of a long run).
  const double rounding = 16 * std::numeric_limits<double>::epsilon() * std::max(std::abs(t), std::abs(t_));
  if (std::abs(h - h_cached_) > 1e-12 * h + rounding) discretize(h);
  dx_ = Phi_ * dx_ + Gamma_ * dv_;
  if (!dx_.allFinite()) throw DivergenceError("linear plant: state is not finite at t = " +
                                              std::to_string(t));
  t_ = t;
  x_ = model_.equilibrium.x + dx_;
}

}  // namespace flexlab
