#include "control/modal_kalman.h"

#include <cmath>
#include <stdexcept>

#include "control/discretize.h"
#include "control/matrix_checks.h"
#include "control/modal_realization.h"

namespace flexlab {

ModalKalmanFilter::ModalKalmanFilter(ModalKalmanParams p) : p_(std::move(p)) {
  const char* w = "modal_kalman";
  validate(p_.model, w, "model");
  if (p_.model.Ts != 0) throw std::invalid_argument("modal_kalman.model: expected a continuous model (Ts = 0)");
  const Eigen::Index n = p_.model.A.rows(), m = p_.model.B.cols(), q = p_.model.C.rows();
  require_shape(w, "Qn", p_.Qn, m, m, "input-noise intensity, one row per input");
  require_shape(w, "Rd", p_.Rd, q, q, "measurement covariance, one row per output");
  require_finite(w, "Qn", p_.Qn);
  require_symmetric_psd(w, "Qn", p_.Qn);
  require_size(w, "x_e", p_.x_e, n, "operating point");
  require_size(w, "u_e", p_.u_e, m, "operating point");
  require_size(w, "y_e", p_.y_e, q, "operating point");
  if (!(p_.Ts > 0) || !std::isfinite(p_.Ts)) throw std::invalid_argument("modal_kalman.Ts: must be > 0");
  if (!(p_.modal_noise >= 0) || !std::isfinite(p_.modal_noise)) {
    throw std::invalid_argument("modal_kalman.modal_noise: must be a finite number >= 0");
  }
  const ModalRealization mr = modal_realization(p_.model, p_.tol);
  const Eigen::Index r = mr.sys.A.rows();
  if (r == 0) throw std::runtime_error("modal_kalman: no mode is both reached by the input and seen by the output");
  T_ = mr.T;
  T_inv_ = mr.T_inv;
  dropped_ = mr.dropped;
  // One ZOH of [B_r I]: Bd and Γd together.
  StateSpace ext = mr.sys;
  ext.B.conservativeResize(r, m + r);
  ext.B.rightCols(r).setIdentity();
  ext.D = Eigen::MatrixXd::Zero(q, m + r);
  const StateSpace dt = c2d_zoh(ext, p_.Ts);
  const Eigen::MatrixXd Bd = dt.B.leftCols(m), Gd = dt.B.rightCols(r);
  const double qbar = m > 0 ? p_.Qn.diagonal().mean() : 0.0;
  Eigen::MatrixXd Qd = Bd * (p_.Qn / p_.Ts) * Bd.transpose();
  if (p_.modal_noise > 0) Qd += (p_.modal_noise * qbar / p_.Ts) * Gd * Gd.transpose();
  DiscreteKalmanParams kp;
  kp.A = dt.A;
  kp.B = Bd;
  kp.C = mr.sys.C;
  kp.Qd = 0.5 * (Qd + Qd.transpose());
  kp.Rd = p_.Rd;
  kp.x_e = Eigen::VectorXd::Zero(r);
  kp.u_e = p_.u_e;
  kp.y_e = p_.y_e;
  kp.Ts = p_.Ts;
  kf_ = std::make_unique<DiscreteKalmanFilter>(kp);
  z0_ = Eigen::VectorXd::Zero(r);
  x_pred_ = p_.x_e;
  x_filt_ = p_.x_e;
}

void ModalKalmanFilter::reset(double t0, const Eigen::VectorXd& x0_hat) {
  if (x0_hat.size() != p_.x_e.size()) throw std::invalid_argument("modal_kalman.x0_hat: wrong size");
  z0_ = T_inv_ * (x0_hat - p_.x_e);
  kf_->reset(t0, z0_);
  x_pred_ = p_.x_e;
  x_pred_.noalias() += T_ * z0_;
  x_filt_ = x_pred_;
}

const Eigen::VectorXd& ModalKalmanFilter::filtered(double t, const Eigen::VectorXd& y) {
  const Eigen::VectorXd& zf = kf_->filtered(t, y);
  x_filt_ = p_.x_e;
  x_filt_.noalias() += T_ * zf;
  return x_filt_;
}

void ModalKalmanFilter::update(double t, const Eigen::VectorXd& y, const Eigen::VectorXd& u) {
  kf_->update(t, y, u);
  x_pred_ = p_.x_e;
  x_pred_.noalias() += T_ * kf_->estimate();
}

std::vector<std::string> ModalKalmanFilter::labels() const {
  if (!p_.state_labels.empty()) return p_.state_labels;
  return Estimator::labels();
}

std::optional<Estimator::LinearFilter> ModalKalmanFilter::linear_filter() const {
  const auto f = kf_->linear_filter();
  return LinearFilter{T_ * f->A * T_inv_, T_ * f->B, p_.model.C, T_ * f->M, p_.Ts};
}

}  // namespace flexlab
