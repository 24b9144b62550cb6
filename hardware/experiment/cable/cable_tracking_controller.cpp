// CableTrackingController: FK → estimate → feed-forward + LQR wrench → tensions → torques.
#include "hardware/experiment/cable/cable_tracking_controller.h"

#include <cmath>
#include <stdexcept>

#include "control/discretize.h"
#include "control/riccati.h"
#include "control/state_space.h"

namespace flexlab {

namespace {

[[noreturn]] void fail(const std::string& field, const std::string& what) {
  throw std::invalid_argument(field + ": " + what);
}

void check_weights(const Eigen::VectorXd& v, int n, const std::string& field, bool positive) {
  if (v.size() != n) fail(field, "expected " + std::to_string(n) + " entries, got " + std::to_string(v.size()));
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(v[i]) || v[i] < 0 || (positive && v[i] == 0)) {
      fail(field + "[" + std::to_string(i) + "]",
           std::string("must be finite and ") + (positive ? "> 0" : ">= 0") + ", got " + std::to_string(v[i]));
    }
  }
}

}  // namespace

void cable_rigid_model(const CableRobot& robot, Eigen::MatrixXd& A, Eigen::MatrixXd& B) {
  A = Eigen::MatrixXd::Zero(6, 6);
  A.topRightCorner(3, 3).setIdentity();
  B = Eigen::MatrixXd::Zero(6, 3);
  B(3, 0) = 1.0 / robot.mass;
  B(4, 1) = 1.0 / robot.mass;
  B(5, 2) = 1.0 / robot.inertia;
}

namespace {

StateSpace sampled_model(const CableRobot& robot, double Ts) {
  StateSpace s;
  cable_rigid_model(robot, s.A, s.B);
  s.C = Eigen::MatrixXd::Identity(6, 6);
  s.D = Eigen::MatrixXd::Zero(6, 3);
  return c2d_zoh(s, Ts);
}

}  // namespace

Eigen::MatrixXd cable_lqr_gain(const CableRobot& robot, const Eigen::VectorXd& q, const Eigen::VectorXd& l,
                               double Ts) {
  check_weights(q, 6, "Q", false);
  check_weights(l, 3, "L", true);
  const Eigen::MatrixXd Q = q.asDiagonal().toDenseMatrix(), L = l.asDiagonal().toDenseMatrix();
  if (Ts > 0) {
    const StateSpace d = sampled_model(robot, Ts);
    return dlqr(d.A, d.B, Q, L).K;
  }
  Eigen::MatrixXd A, B;
  cable_rigid_model(robot, A, B);
  return lqr(A, B, Q, L).K;
}

bool cable_sampled_loop_stable(const CableRobot& robot, const Eigen::MatrixXd& K, double Ts) {
  StateSpace d = sampled_model(robot, Ts);
  d.A -= d.B * K;
  return is_stable(d);
}

CableTrackingController::CableTrackingController(CableTrackingParams p) : p_(std::move(p)) {
  const int m = p_.robot.num_cables();
  if (!(p_.Ts > 0) || !std::isfinite(p_.Ts)) fail("Ts", "must be > 0");
  if (static_cast<int>(p_.encoder_index.size()) != m) {
    fail("encoder_index", "expected one measurement per cable (" + std::to_string(m) + "), got " +
                              std::to_string(p_.encoder_index.size()));
  }
  for (std::size_t i = 0; i < p_.encoder_index.size(); ++i) {
    if (p_.encoder_index[i] < 0) fail("encoder_index[" + std::to_string(i) + "]", "must be >= 0");
  }
  if (p_.feedback) {
    if (p_.K.rows() != 3 || p_.K.cols() != 6) fail("K", "expected 3 × 6");
    if (!p_.K.allFinite()) fail("K", "must be finite");
  }
  if (p_.kalman) {
    if (!(p_.accel_std > 0) || !std::isfinite(p_.accel_std)) fail("estimator.accel_std", "must be > 0");
    for (int i = 0; i < 3; ++i) {
      if (!(p_.pose_std[i] > 0) || !std::isfinite(p_.pose_std[i])) {
        fail("estimator.pose_std[" + std::to_string(i) + "]", "must be > 0");
      }
    }
    const double h = p_.Ts;
    DiscreteKalmanParams kp;
    kp.Ts = h;
    const StateSpace d = sampled_model(p_.robot, h);  // the model 7-6 under ZOH, as the LQR's
    kp.A = d.A;
    kp.B = d.B;
    kp.C = Eigen::MatrixXd::Zero(3, 6);
    kp.C.leftCols(3).setIdentity();
    // Piecewise-constant white acceleration over each period, independent per axis.
    const Eigen::Vector3d a_std(p_.accel_std, p_.accel_std, p_.accel_std / p_.robot.radius);
    kp.Qd = Eigen::MatrixXd::Zero(6, 6);
    for (int i = 0; i < 3; ++i) {
      const double g0 = 0.5 * h * h, g1 = h, s2 = a_std[i] * a_std[i];
      kp.Qd(i, i) = g0 * g0 * s2;
      kp.Qd(i, i + 3) = kp.Qd(i + 3, i) = g0 * g1 * s2;
      kp.Qd(i + 3, i + 3) = g1 * g1 * s2;
    }
    kp.Rd = p_.pose_std.cwiseAbs2().asDiagonal().toDenseMatrix();
    kp.x_e = Eigen::VectorXd::Zero(6);
    kp.u_e = Eigen::VectorXd::Zero(3);
    kp.y_e = Eigen::VectorXd::Zero(3);
    kp.state_labels = {"x", "y", "theta", "vx", "vy", "omega"};
    kf_ = std::make_unique<DiscreteKalmanFilter>(kp);
  }
  home_lengths_ = cable_lengths(p_.robot, p_.robot.home);
  phi_.setZero(m);
  x_hat_.setZero(6);
  err_.setZero(6);
  F_.setZero(3);
  F_made_.setZero(3);
  tau_.setZero(m);
  meas_.setZero(3);
  sig_.setZero(static_cast<Eigen::Index>(signal_labels().size()));
  reset(0.0);
}

void CableTrackingController::reset(double t0) {
  have_prev_ = false;
  pose_ = p_.robot.home;
  pose_prev_ = pose_;
  x_hat_.setZero(6);
  x_hat_.head(3) = pose_;
  x_next_ = x_hat_;
  tau_.setZero();
  if (kf_) kf_->reset(t0, x_hat_);
}

void CableTrackingController::take_over(double t, const Eigen::VectorXd& u_prev, const Eigen::VectorXd& x_hat_prev) {
  reset(t);
  if (x_hat_prev.size() != 6 || !x_hat_prev.allFinite()) return;
  x_hat_ = x_next_ = x_hat_prev;
  pose_ = x_hat_prev.head<3>();
  pose_prev_ = pose_ - p_.Ts * x_hat_prev.tail<3>();  // where the last period was
  have_prev_ = true;
  if (kf_) kf_->reset(t, x_hat_);
  if (u_prev.size() == tau_.size()) tau_ = u_prev;
}

const Eigen::VectorXd& CableTrackingController::update(double t, const Eigen::VectorXd& y,
                                                         const Eigen::VectorXd& r) {
  const int m = p_.robot.num_cables();
  if (r.size() < 9) {
    throw std::invalid_argument("reference: the cable controller needs the 9-entry planar reference, got " +
                                std::to_string(r.size()));
  }
  for (int i = 0; i < m; ++i) {
    const int k = p_.encoder_index[static_cast<std::size_t>(i)];
    if (k >= y.size()) throw std::invalid_argument("measurement: no encoder entry " + std::to_string(k));
    phi_[i] = y[k];
  }
  if (p_.stretch_compensation && ct_.T.size() == m) {
    // The cables are longer than the spooled length by the stretch the last tensions made.
    const CableGeometry g = cable_geometry(p_.robot, pose_);
    for (int i = 0; i < m; ++i) {
      phi_[i] -= ct_.T[i] * g.free_length[i] / (p_.robot.cable_EA * p_.robot.pulley_radius);
    }
  }
  ForwardKinematics fk;
  slack_cable_ = 0;
  try {
    fk = forward_kinematics(p_.robot, phi_, pose_, p_.max_fk_residual);
  } catch (const CableKinematicsError&) {
    // A slack cable is longer than the pose makes it: the pose from the other cables,
    // leaving out the one whose omission fits best among those that are longer.
    double best = INFINITY;
    for (int i = 0; i < m; ++i) {
      try {
        const ForwardKinematics f = forward_kinematics(p_.robot, phi_, pose_, p_.max_fk_residual, i);
        const double spooled = home_lengths_[i] - p_.robot.pulley_radius * phi_[i];
        if (spooled > cable_lengths(p_.robot, f.pose)[i] && f.residual < best) {
          best = f.residual;
          fk = f;
          slack_cable_ = i + 1;
        }
      } catch (const CableKinematicsError&) {
      }
    }
    if (slack_cable_ == 0) throw;
  }
  fk_residual_ = fk.residual;
  pose_ = fk.pose;
  if (!have_prev_) {
    // The first period: start the estimate at the measured pose, at rest.
    x_hat_.head(3) = pose_;
    x_hat_.tail(3).setZero();
    if (kf_) kf_->reset(t, x_hat_);
    pose_prev_ = pose_;
    have_prev_ = true;
  }
  meas_ = pose_;
  if (kf_) {
    x_hat_ = kf_->filtered(t, meas_);
  } else {
    x_hat_.head(3) = pose_;
    x_hat_.tail(3) = (pose_ - pose_prev_) / p_.Ts;
  }
  pose_prev_ = pose_;

  // Inverse dynamics feed-forward, then LQR feedback on the state error.
  F_ << p_.robot.mass * r[6], p_.robot.mass * r[7], p_.robot.inertia * r[8];
  Eigen::Vector3d pose_for_S;
  if (p_.feedback) {
    err_ = x_hat_ - r.head(6);
    F_.noalias() -= p_.K * err_;
    pose_for_S = x_hat_.head(3);
  } else {
    pose_for_S = r.head(3);
  }
  S_ = structure_matrix(p_.robot, pose_for_S);
  cable_tensions(S_, F_, p_.limits, p_.method, ct_);
  T_sent_ = ct_.T.cwiseMax(p_.limits.t_min).cwiseMin(p_.limits.t_max);  // differs only when infeasible
  tau_ = p_.robot.pulley_radius * T_sent_;
  F_made_.noalias() = S_ * T_sent_;
  if (kf_) {
    kf_->update(t, meas_, F_made_);
    x_next_ = kf_->estimate();
  } else {
    x_next_ = x_hat_;
    x_next_.head(3) += p_.Ts * x_hat_.tail(3);
  }
  return tau_;
}

std::vector<std::string> CableTrackingController::signal_labels() const {
  std::vector<std::string> l = {"p_hat.x", "p_hat.y", "p_hat.theta", "v_hat.x", "v_hat.y", "v_hat.omega",
                                "F.x",     "F.y",     "F.M"};
  for (int i = 0; i < p_.robot.num_cables(); ++i) l.push_back("T" + std::to_string(i + 1));
  for (const char* s : {"lambda", "margin", "feasible", "fk_residual", "slack_cable"}) l.push_back(s);
  return l;
}

const Eigen::VectorXd& CableTrackingController::signals() const {
  Eigen::VectorXd& s = sig_;
  const int m = p_.robot.num_cables();
  s.head(6) = x_hat_;
  s.segment(6, 3) = F_;
  if (ct_.T.size() == m) {
    s.segment(9, m) = ct_.T;
  } else {
    s.segment(9, m).setZero();
  }
  s[9 + m] = ct_.lambda;
  s[10 + m] = ct_.margin;
  s[11 + m] = ct_.feasible ? 1.0 : 0.0;
  s[12 + m] = fk_residual_;
  s[13 + m] = slack_cable_;
  return sig_;
}

}  // namespace flexlab
