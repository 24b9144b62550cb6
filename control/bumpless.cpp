#include "control/bumpless.h"

#include <cmath>

namespace flexlab {

void BumplessTransfer::start(double t, const Eigen::VectorXd& u_prev, Eigen::VectorXd& u) {
  t_switch = t;
  active = T > 0 && u_prev.size() == u.size() && u_prev.allFinite();
  if (!active) return;
  offset = u_prev - u;
  u = u_prev;
}

void BumplessTransfer::apply(double t, Eigen::VectorXd& u) {
  if (!active) return;
  const double decay = std::exp(-(t - t_switch) / T);
  if (decay < 1e-12) {
    active = false;
    return;
  }
  u += decay * offset;
}

}  // namespace flexlab
