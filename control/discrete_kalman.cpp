#include "control/discrete_kalman.h"

#include <stdexcept>

#include "control/matrix_checks.h"
#include "control/riccati.h"

namespace flexlab {

DiscreteKalmanFilter::DiscreteKalmanFilter(DiscreteKalmanParams p) : p_(std::move(p)) {
  const char* w = "discrete_kalman";
  require_square(w, "A", p_.A);
  const Eigen::Index n = p_.A.rows(), m = p_.B.cols(), q = p_.C.rows();
  require_shape(w, "B", p_.B, n, m, "one row per state");
  require_shape(w, "C", p_.C, q, n, "one column per state");
  require_shape(w, "Qd", p_.Qd, n, n, "process noise covariance");
  require_shape(w, "Rd", p_.Rd, q, q, "measurement noise covariance");
  require_size(w, "x_e", p_.x_e, n, "operating point");
  require_size(w, "u_e", p_.u_e, m, "operating point");
  require_size(w, "y_e", p_.y_e, q, "operating point");
  for (const auto* M : {&p_.A, &p_.B, &p_.C, &p_.Qd, &p_.Rd}) require_finite(w, "model", *M);
  if (!(p_.Ts > 0)) throw std::invalid_argument("discrete_kalman.Ts: must be > 0");
  require_symmetric_psd(w, "Qd", p_.Qd);
  require_symmetric_pd(w, "Rd", p_.Rd);
  const RiccatiSolution s = solve_riccati(RiccatiKind::discrete, p_.A.transpose(), p_.C.transpose(),
                                          p_.Qd, p_.Rd, Eigen::MatrixXd());
  P_ = s.X;
  const Eigen::MatrixXd S = p_.C * P_ * p_.C.transpose() + p_.Rd;
  M_ = P_ * p_.C.transpose() * S.ldlt().solve(Eigen::MatrixXd::Identity(q, q));
  x_pred_ = p_.x_e;
  x_filt_ = p_.x_e;
  innov_.resize(q);
  du_.resize(m);
}

void DiscreteKalmanFilter::reset(double, const Eigen::VectorXd& x0_hat) {
  if (x0_hat.size() != p_.A.rows()) throw std::invalid_argument("discrete_kalman.x0_hat: wrong size");
  x_pred_ = x0_hat;
  x_filt_ = x0_hat;
  t_filtered_ = -1e300;
}

const Eigen::VectorXd& DiscreteKalmanFilter::filtered(double t, const Eigen::VectorXd& y) {
  if (y.size() != p_.C.rows() || !y.allFinite()) {
    throw std::invalid_argument("discrete_kalman: measurement has " + std::to_string(y.size()) +
                                " entries or is not finite, expected " + std::to_string(p_.C.rows()));
  }
  innov_ = y - p_.y_e;
  x_filt_ = x_pred_ - p_.x_e;
  innov_.noalias() -= p_.C * x_filt_;
  x_filt_ = x_pred_;
  x_filt_.noalias() += M_ * innov_;
  t_filtered_ = t;
  return x_filt_;
}

void DiscreteKalmanFilter::update(double t, const Eigen::VectorXd& y, const Eigen::VectorXd& u) {
  if (t != t_filtered_) filtered(t, y);
  if (u.size() != p_.B.cols() || !u.allFinite()) throw std::invalid_argument("discrete_kalman: bad input u");
  x_filt_ -= p_.x_e;
  x_pred_ = p_.x_e;
  x_pred_.noalias() += p_.A * x_filt_;
  du_ = u - p_.u_e;  // a plain vector: a product with an expression would allocate its temporary
  x_pred_.noalias() += p_.B * du_;
  x_filt_ += p_.x_e;
}

std::vector<std::string> DiscreteKalmanFilter::labels() const {
  if (!p_.state_labels.empty()) return p_.state_labels;
  std::vector<std::string> out;
  for (Eigen::Index i = 0; i < p_.A.rows(); ++i) out.push_back("x_hat[" + std::to_string(i) + "]");
  return out;
}

}  // namespace flexlab
