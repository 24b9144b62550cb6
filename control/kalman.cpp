#include "control/kalman.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <unsupported/Eigen/MatrixFunctions>

#include "control/balance.h"
#include "control/eigenvalues.h"
#include "control/matrix_checks.h"
#include "control/riccati.h"

namespace flexlab {

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

std::string dim_note(const char* what, Index k) {
  return std::string(what) + " " + std::to_string(k);
}

}  // namespace

KalmanGain kalman_gain(const MatrixXd& F, const MatrixXd& Gw, const MatrixXd& H,
                       const MatrixXd& Qn, const MatrixXd& Rn) {
  const char* where = "kalman_gain";
  require_square(where, "F", F);
  require_finite(where, "F", F);
  const Index n = F.rows();
  if (Gw.rows() != n)
    throw std::invalid_argument(std::string(where) + ": Gw has " + std::to_string(Gw.rows()) +
                                " rows, F has " + std::to_string(n));
  if (Gw.cols() == 0) throw std::invalid_argument(std::string(where) + ": Gw has no columns");
  require_finite(where, "Gw", Gw);
  if (H.cols() != n)
    throw std::invalid_argument(std::string(where) + ": H has " + std::to_string(H.cols()) +
                                " columns, F has " + std::to_string(n));
  if (H.rows() == 0) throw std::invalid_argument(std::string(where) + ": H has no rows");
  require_finite(where, "H", H);
  require_shape(where, "Qn", Qn, Gw.cols(), Gw.cols(), dim_note("Gw columns:", Gw.cols()));
  require_finite(where, "Qn", Qn);
  require_symmetric_psd(where, "Qn", Qn);
  require_shape(where, "Rn", Rn, H.rows(), H.rows(), dim_note("H rows:", H.rows()));
  require_finite(where, "Rn", Rn);
  require_symmetric_pd(where, "Rn", Rn);

  MatrixXd W = Gw * Qn * Gw.transpose();
  W = 0.5 * (W + W.transpose());
  RiccatiSolution dual;
  try {
    dual = solve_riccati(RiccatiKind::continuous, F.transpose(), H.transpose(), W, Rn, MatrixXd());
  } catch (const std::runtime_error& e) {
    // Translate the dual problem's diagnosis back: (Fᵀ, Hᵀ) stabilizable ⇔ (F, H)
    // detectable; (W, Fᵀ) observable ⇔ (F, Gw Qn^½) controllable.
    const std::string inner = e.what();
    std::string why;
    if (inner.find("not stabilizable") != std::string::npos)
      why = "(F,H) not detectable: an unstable or undamped mode of F is invisible in y";
    if (inner.find("unobservable mode") != std::string::npos)
      why += std::string(why.empty() ? "" : ", or ") +
             "(F, Gw Qn^1/2) has a mode on the imaginary axis that the process noise does not excite";
    if (why.empty()) why = "numerical failure";
    throw std::runtime_error(
        std::string(where) +
        ": no acceptable solution of the filter Riccati equation F P + P F^T - P H^T Rn^-1 H P "
        "+ Gw Qn Gw^T = 0: " + why + " [dual CARE with A = F^T, B = H^T, Q = Gw Qn Gw^T: " +
        inner + "]");
  }
  KalmanGain g;
  g.P = dual.X;
  g.L = dual.K.transpose();  // K_dual = Rn⁻¹ H P  ⇒  L = P Hᵀ Rn⁻¹
  g.observer_poles = dual.closed_loop_poles;  // eig(Fᵀ − HᵀLᵀ) = eig(F − LH)
  const double a = g.observer_poles.real().maxCoeff();
  if (!(a < 0))
    throw std::runtime_error(std::string(where) + ": observer F - L H is not stable (max Re eig = " +
                             num(a) + "): (F,H) not detectable");
  return g;
}

KalmanObserver::KalmanObserver(KalmanObserverParams params) : p_(std::move(params)) {
  const char* where = "KalmanObserver";
  require_square(where, "F", p_.F);
  n_ = p_.F.rows();
  m_ = p_.G.cols();
  q_ = p_.H.rows();
  const std::string nf = "F is " + std::to_string(n_) + "x" + std::to_string(n_);
  if (p_.G.rows() != n_ || m_ == 0)
    require_shape(where, "G", p_.G, n_, std::max<Index>(m_, 1), nf + ", G must have n rows and >= 1 column");
  if (p_.H.cols() != n_ || q_ == 0)
    require_shape(where, "H", p_.H, std::max<Index>(q_, 1), n_, nf + ", H must have n columns and >= 1 row");
  require_shape(where, "L", p_.L, n_, q_, nf + ", H has " + std::to_string(q_) + " rows");
  require_size(where, "x_e", p_.x_e, n_, nf);
  require_size(where, "u_e", p_.u_e, m_, "G has " + std::to_string(m_) + " columns");
  require_size(where, "y_e", p_.y_e, q_, "H has " + std::to_string(q_) + " rows");
  require_finite(where, "F", p_.F);
  require_finite(where, "G", p_.G);
  require_finite(where, "H", p_.H);
  require_finite(where, "L", p_.L);
  require_finite(where, "x_e", p_.x_e);
  require_finite(where, "u_e", p_.u_e);
  require_finite(where, "y_e", p_.y_e);
  if (!(std::isfinite(p_.Ts) && p_.Ts > 0))
    throw std::invalid_argument(std::string(where) + ": Ts must be a finite sample period > 0 s, is " +
                                num(p_.Ts));
  if (!p_.state_labels.empty() && static_cast<Index>(p_.state_labels.size()) != n_)
    throw std::invalid_argument(std::string(where) + ": state_labels has " +
                                std::to_string(p_.state_labels.size()) + " names, expected " +
                                std::to_string(n_) + " (" + nf + ")");

  const MatrixXd Fo = p_.F - p_.L * p_.H;
  const double a = eigenvalues(Fo).real().maxCoeff();
  if (!(a < 0))
    throw std::invalid_argument(std::string(where) +
                                ": L gives an unstable observer, max Re eig(F - L H) = " + num(a));

  // Exact ZOH of the observer with u and y held: exp of the augmented matrix.
  const Index k = n_ + m_ + q_;
  MatrixXd Aug = MatrixXd::Zero(k, k);
  Aug.block(0, 0, n_, n_) = Fo;
  Aug.block(0, n_, n_, m_) = p_.G;
  Aug.block(0, n_ + m_, n_, q_) = p_.L;
  // exp(D⁻¹MD) = D⁻¹ exp(M) D exactly for diagonal D: balancing first shrinks ‖M‖
  // (stiff physical models: 1e10·Ts → 1e5·Ts), so scaling-and-squaring needs far fewer
  // squarings and loses far less accuracy.
  const MatrixXd M = Aug * p_.Ts;
  const VectorXd d = balancing_scaling(M);
  const MatrixXd Eb = (d.cwiseInverse().asDiagonal() * M * d.asDiagonal()).exp();
  const MatrixXd E = d.asDiagonal() * Eb * d.cwiseInverse().asDiagonal();
  if (!E.allFinite())
    throw std::invalid_argument(std::string(where) + ": matrix exponential over Ts overflowed");
  M_ = E.topRows(n_);
  z_ = VectorXd::Zero(k);
  x_hat_ = p_.x_e;
  t_ = 0;
}

void KalmanObserver::reset(double t0, const VectorXd& x0_hat) {
  require_size("KalmanObserver::reset", "x0_hat", x0_hat, n_, "state dimension");
  require_finite("KalmanObserver::reset", "x0_hat", x0_hat);
  x_hat_ = x0_hat;
  t_ = t0;
}

void KalmanObserver::update(double t, const VectorXd& y, const VectorXd& u_applied) {
  if (y.size() != q_)
    require_size("KalmanObserver::update", "y", y, q_, "H rows");
  if (u_applied.size() != m_)
    require_size("KalmanObserver::update", "u_applied", u_applied, m_, "G columns");
  if (!y.allFinite()) require_finite("KalmanObserver::update", "y", y);
  if (!u_applied.allFinite()) require_finite("KalmanObserver::update", "u_applied", u_applied);
  z_.head(n_) = x_hat_ - p_.x_e;
  z_.segment(n_, m_) = u_applied - p_.u_e;
  z_.tail(q_) = y - p_.y_e;
  x_hat_.noalias() = M_ * z_;
  x_hat_ += p_.x_e;
  t_ = t + p_.Ts;
}

std::vector<std::string> KalmanObserver::labels() const {
  if (!p_.state_labels.empty()) return p_.state_labels;
  return Estimator::labels();
}

MatrixXd KalmanObserver::Phi() const { return M_.leftCols(n_); }
MatrixXd KalmanObserver::Gamma_u() const { return M_.middleCols(n_, m_); }
MatrixXd KalmanObserver::Gamma_y() const { return M_.rightCols(q_); }

}  // namespace flexlab
