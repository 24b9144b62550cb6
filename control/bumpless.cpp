#include "control/bumpless.h"

#include <cmath>

namespace flexlab {

Eigen::VectorXd BumplessTransfer::start(double t, const Eigen::VectorXd& u_prev,
                                        const Eigen::VectorXd& u_new) {
  t_switch = t;
  active = T > 0 && u_prev.size() == u_new.size() && u_prev.allFinite();
  if (!active) return u_new;
  offset = u_prev - u_new;
  return u_prev;
}

Eigen::VectorXd BumplessTransfer::apply(double t, const Eigen::VectorXd& u_new) {
  if (!active) return u_new;
  const double decay = std::exp(-(t - t_switch) / T);
  if (decay < 1e-12) {
    active = false;
    return u_new;
  }
  return u_new + decay * offset;
}

}  // namespace flexlab
