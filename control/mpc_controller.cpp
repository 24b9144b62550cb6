#include "control/mpc_controller.h"

#include <chrono>
#include <cmath>
#include <stdexcept>

#include "control/matrix_checks.h"
#include "control/mpc_prediction.h"
#include "control/steady_state_target.h"

namespace flexlab {

namespace {

[[noreturn]] void bad(const std::string& field, const std::string& what) {
  throw std::invalid_argument("mpc." + field + ": " + what);
}

// Block-diagonal repetition of W (k copies).
Eigen::MatrixXd repeat_diagonal(const Eigen::MatrixXd& W, int k) {
  const Eigen::Index r = W.rows();
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(r * k, r * k);
  for (int i = 0; i < k; ++i) out.block(i * r, i * r, r, r) = W;
  return out;
}

// k copies of I_r stacked vertically.
Eigen::MatrixXd stacked_identity(Eigen::Index r, int k) {
  Eigen::MatrixXd S(r * k, r);
  for (int i = 0; i < k; ++i) S.middleRows(i * r, r).setIdentity();
  return S;
}

void require_psd(const std::string& field, const Eigen::MatrixXd& M) {
  if (!M.allFinite()) bad(field, "must be finite");
  require_symmetric_psd("mpc", field.c_str(), M);
}

}  // namespace

MpcController::MpcController(MpcParams p) : p_(std::move(p)) {
  // ---- validation: every field named -------------------------------------------------
  if (p_.A.rows() == 0 || p_.A.rows() != p_.A.cols()) bad("A", "must be square and non-empty");
  n_ = p_.A.rows();
  m_ = p_.B.cols();
  p_out_ = p_.C.rows();
  if (p_.B.rows() != n_ || m_ < 1) bad("B", "must be n×m with m ≥ 1");
  if (p_.C.cols() != n_ || p_out_ < 1) bad("C", "must be p×n with p ≥ 1");
  if (p_.Cd.size() == 0) p_.Cd = Eigen::MatrixXd::Zero(p_out_, 0);
  if (p_.Cd.rows() != p_out_) bad("Cd", "must have one row per cost output");
  ndy_ = p_.Cd.cols();
  for (const auto& [name, M] : {std::pair<const char*, const Eigen::MatrixXd*>{"A", &p_.A},
                                {"B", &p_.B}, {"C", &p_.C}, {"Cd", &p_.Cd}}) {
    if (!M->allFinite()) bad(name, "must be finite");
  }
  if (p_.Q.size() != p_out_) bad("Q", "expected one weight per cost output (" + std::to_string(p_out_) + ")");
  for (Eigen::Index i = 0; i < p_out_; ++i) {
    if (!std::isfinite(p_.Q[i]) || p_.Q[i] < 0) bad("Q[" + std::to_string(i) + "]", "must be a finite number ≥ 0");
  }
  if (p_.R1.rows() != m_ || p_.R1.cols() != m_) bad("R1", "must be m×m");
  if (p_.R2.rows() != m_ || p_.R2.cols() != m_) bad("R2", "must be m×m");
  require_psd("R1", p_.R1);
  require_psd("R2", p_.R2);
  if (p_.Hc < 1) bad("Hc", "must be ≥ 1");
  if (p_.Hp < p_.Hc) bad("Hc", "must be ≤ Hp (Hc " + std::to_string(p_.Hc) + ", Hp " + std::to_string(p_.Hp) + ")");
  if (!(p_.Ts > 0) || !std::isfinite(p_.Ts)) bad("Ts", "must be a finite number > 0");
  if (p_.x_e.size() != n_ || !p_.x_e.allFinite()) bad("x_e", "expected n finite values");
  if (p_.w_e.size() != m_ || !p_.w_e.allFinite()) bad("w_e", "expected m finite values");
  if (static_cast<Eigen::Index>(p_.ref_outputs.size()) != m_) bad("ref_outputs", "expected one referenced output per input");
  for (int r : p_.ref_outputs) {
    if (r < 0 || r >= p_out_) bad("ref_outputs", "index " + std::to_string(r) + " is not a cost output");
  }
  if (p_.r_e.size() != m_ || !p_.r_e.allFinite()) bad("r_e", "expected one finite value per reference");
  if (p_.w_min.size() != m_ || p_.w_max.size() != m_) bad("w_min", "expected one bound per input");
  for (Eigen::Index i = 0; i < m_; ++i) {
    if (std::isnan(p_.w_min[i]) || std::isnan(p_.w_max[i]) || !(p_.w_min[i] < p_.w_max[i])) {
      bad("w_min[" + std::to_string(i) + "]", "must be < w_max");
    }
    if (!std::isfinite(p_.w_min[i]) || !std::isfinite(p_.w_max[i])) {
      bad("w_max[" + std::to_string(i) + "]", "input bounds must be finite (the actuator has a limit)");
    }
  }
  const bool has_dw = p_.dw_min.size() || p_.dw_max.size();
  if (has_dw) {
    if (p_.dw_min.size() != m_ || p_.dw_max.size() != m_) bad("dw_min", "expected one bound per input");
    for (Eigen::Index i = 0; i < m_; ++i) {
      if (!std::isfinite(p_.dw_min[i]) || !std::isfinite(p_.dw_max[i]) || !(p_.dw_min[i] <= 0) ||
          !(p_.dw_max[i] >= 0) || !(p_.dw_min[i] < p_.dw_max[i])) {
        bad("dw_min[" + std::to_string(i) + "]", "need finite dw_min ≤ 0 ≤ dw_max, dw_min < dw_max");
      }
    }
  }
  if (p_.Cc.size() == 0) p_.Cc = Eigen::MatrixXd::Zero(0, n_);
  const Eigen::Index pc = p_.Cc.rows();
  if (p_.Cc.cols() != n_ || !p_.Cc.allFinite()) bad("Cc", "must be pc×n and finite");
  if (p_.yc_min.size() != pc || p_.yc_max.size() != pc) bad("yc_min", "expected one bound per constrained output");
  for (Eigen::Index i = 0; i < pc; ++i) {
    if (std::isnan(p_.yc_min[i]) || std::isnan(p_.yc_max[i]) || !(p_.yc_min[i] < p_.yc_max[i])) {
      bad("yc_min[" + std::to_string(i) + "]", "must be < yc_max");
    }
  }
  if (!(p_.soft_weight > 0) || !std::isfinite(p_.soft_weight)) bad("soft_weight", "must be > 0");
  if (!(p_.soft_linear >= 0) || !std::isfinite(p_.soft_linear)) bad("soft_linear", "must be ≥ 0");
  if (p_.qp_max_iterations < 0) bad("qp_max_iterations", "must be ≥ 0");
  soft_ = pc > 0;

  // ---- condensed QP -------------------------------------------------------------------
  const int Hp = p_.Hp, Hc = p_.Hc;
  const MpcPrediction P = mpc_prediction(p_.A, p_.B, p_.C, Hp, Hc);
  const Eigen::Index nw = m_ * Hc;
  nz_ = nw + (soft_ ? 1 : 0);
  Eigen::VectorXd qbar(p_out_ * Hp);
  for (int j = 0; j < Hp; ++j) qbar.segment(j * p_out_, p_out_) = p_.Q;
  const Eigen::MatrixXd TQ = P.Theta.transpose() * qbar.asDiagonal();  // ΘᵀQ̄
  const Eigen::MatrixXd R1b = repeat_diagonal(p_.R1, Hc), R2b = repeat_diagonal(p_.R2, Hc);
  H_ = Eigen::MatrixXd::Zero(nz_, nz_);
  H_.topLeftCorner(nw, nw) = TQ * P.Theta + R1b + P.L.transpose() * R2b * P.L;
  H_.topLeftCorner(nw, nw) = 0.5 * (H_.topLeftCorner(nw, nw) + H_.topLeftCorner(nw, nw).transpose()).eval();
  if (soft_) H_(nw, nw) = p_.soft_weight;
  Fx_ = TQ * P.Phi;
  Fw_ = TQ * P.Gamma;
  Fs_ = TQ * stacked_identity(p_out_, Hp);
  Fr_ = P.L.transpose() * R2b * stacked_identity(m_, Hc);

  std::vector<int> refs = p_.ref_outputs;
  Eigen::MatrixXd Cref(m_, n_);
  Cref_d_.resize(m_, ndy_);
  for (Eigen::Index i = 0; i < m_; ++i) {
    Cref.row(i) = p_.C.row(refs[i]);
    Cref_d_.row(i) = p_.Cd.row(refs[i]);
  }
  try {
    const SteadyStateTarget tg = steady_state_target(p_.A, p_.B, Cref, true);
    Nx_ = tg.Nx;
    Nu_ = tg.Nu;
  } catch (const std::exception& e) {
    bad("ref_outputs", std::string("no steady state holds the referenced outputs: ") + e.what());
  }

  // Inequality rows: input bounds, move bounds, soft output bounds, ε ≥ 0.
  Eigen::Index rows = 2 * nw + (has_dw ? 2 * nw : 0);
  Eigen::MatrixXd Tc;
  if (soft_) {
    const MpcPrediction Pc = mpc_prediction(p_.A, p_.B, p_.Cc, Hp, Hc);
    Pc_ = Pc.Phi;
    Gc_ = Pc.Gamma;
    Tc = Pc.Theta;
    for (Eigen::Index i = 0; i < pc; ++i) {
      if (std::isfinite(p_.yc_max[i])) soft_rows_.push_back({static_cast<int>(i), +1});
      if (std::isfinite(p_.yc_min[i])) soft_rows_.push_back({static_cast<int>(i), -1});
    }
    if (soft_rows_.empty()) bad("yc_min", "every output bound is infinite: drop Cc");
    rows += static_cast<Eigen::Index>(soft_rows_.size()) * Hp + 1;
    yc_e_ = p_.Cc * p_.x_e;
  }
  A_in_ = Eigen::MatrixXd::Zero(rows, nz_);
  Eigen::Index r = 0;
  A_in_.block(r, 0, nw, nw) = P.L;
  r += nw;
  A_in_.block(r, 0, nw, nw) = -P.L;
  r += nw;
  if (has_dw) {
    A_in_.block(r, 0, nw, nw).setIdentity();
    r += nw;
    A_in_.block(r, 0, nw, nw) = -Eigen::MatrixXd::Identity(nw, nw);
    r += nw;
  }
  if (soft_) {
    // Row (j, i, side): side·(Tc ΔW)_{j,i} − ε ≤ side·(bound − free response).
    for (int j = 0; j < Hp; ++j) {
      for (const auto& [i, side] : soft_rows_) {
        A_in_.block(r, 0, 1, nw) = side * Tc.row(j * pc + i);
        A_in_(r, nw) = -1.0;
        ++r;
      }
    }
    A_in_(r, nw) = -1.0;  // ε ≥ 0
    ++r;
  }
  try {
    QpOptions qo;
    qo.max_iterations = p_.qp_max_iterations;
    qp_ = std::make_unique<QpSolver>(H_, Eigen::MatrixXd::Zero(0, nz_), A_in_, qo);
  } catch (const std::exception& e) {
    bad("Q", std::string("the QP Hessian is not positive definite: add weight on R1 or R2 (") + e.what() + ")");
  }

  x_.resize(n_);
  du_ = Eigen::VectorXd::Zero(m_);
  dy_ = Eigen::VectorXd::Zero(ndy_);
  rt_.resize(m_);
  xs_.resize(n_);
  ws_.resize(m_);
  wprev_ = Eigen::VectorXd::Zero(m_);
  w_.resize(m_);
  f_.resize(nz_);
  b_in_.resize(rows);
  b_eq_.resize(0);
  ycur_.resize(soft_ ? pc * Hp : 0);
  tmp_.resize(p_out_);
  warm_.reserve(static_cast<std::size_t>(rows));
}

MpcController::~MpcController() = default;

void MpcController::reset(double t0) {
  if (p_.estimator) {
    Eigen::VectorXd x0 = Eigen::VectorXd::Zero(n_ + (p_.input_disturbance ? m_ : 0) + ndy_);
    x0.head(n_) = p_.x_e;
    p_.estimator->reset(t0, x0);
  }
  wprev_.setZero();
  warm_.clear();
  status_ = MpcStatus::ok;
  qp_result_ = QpResult{};
}

void MpcController::take_over(double t, const Eigen::VectorXd& u_prev, const Eigen::VectorXd& x_hat_prev) {
  reset(t);
  if (p_.estimator) {
    Eigen::VectorXd x0 = p_.estimator->estimate();
    if (x_hat_prev.size() == x0.size() && x_hat_prev.allFinite()) {
      x0 = x_hat_prev;
    } else if (x_hat_prev.size() >= n_ && x_hat_prev.head(n_).allFinite()) {
      x0.head(n_) = x_hat_prev.head(n_);
    }
    p_.estimator->reset(t, x0);
  }
  if (u_prev.size() == m_ && u_prev.allFinite()) {
    wprev_ = u_prev.cwiseMax(p_.w_min).cwiseMin(p_.w_max) - p_.w_e;
  }
}

const Eigen::VectorXd& MpcController::state_estimate() const {
  return p_.estimator ? p_.estimator->estimate() : empty();
}

const Eigen::VectorXd& MpcController::update(double t, const Eigen::VectorXd& y,
                                             const Eigen::VectorXd& reference) {
  if (reference.size() != m_) {
    throw std::invalid_argument("mpc: reference has " + std::to_string(reference.size()) +
                                " entries, expected " + std::to_string(m_));
  }
  const auto t_start = std::chrono::steady_clock::now();
  if (p_.estimator) {
    const Eigen::VectorXd& e = p_.estimator->filtered(t, y);
    const Eigen::Index nd = p_.input_disturbance ? m_ : 0;
    if (e.size() != n_ + nd + ndy_) throw std::invalid_argument("mpc: estimator size mismatch");
    x_ = e.head(n_) - p_.x_e;
    if (nd) du_ = e.segment(n_, m_);
    dy_ = e.tail(ndy_);
  } else {
    if (y.size() != n_) {
      throw std::invalid_argument("mpc: without an estimator the rig must measure all " +
                                  std::to_string(n_) + " states, it gives " + std::to_string(y.size()));
    }
    x_ = y - p_.x_e;
  }
  rt_ = reference - p_.r_e;
  if (ndy_) rt_.noalias() -= Cref_d_ * dy_;
  xs_.noalias() = Nx_ * rt_;
  ws_.noalias() = Nu_ * rt_;
  ws_ -= du_;

  const Eigen::Index nw = m_ * p_.Hc;
  auto fw = f_.head(nw);
  fw.noalias() = Fx_ * x_;
  w_ = wprev_ + du_;
  fw.noalias() += Fw_ * w_;
  tmp_.noalias() = p_.C * xs_;
  fw.noalias() -= Fs_ * tmp_;
  w_ = wprev_ - ws_;
  fw.noalias() += Fr_ * w_;
  if (soft_) f_[nw] = 0.5 * p_.soft_linear;

  Eigen::Index r = 0;
  for (int i = 0; i < p_.Hc; ++i) b_in_.segment(r + i * m_, m_) = p_.w_max - p_.w_e - wprev_;
  r += nw;
  for (int i = 0; i < p_.Hc; ++i) b_in_.segment(r + i * m_, m_) = wprev_ - (p_.w_min - p_.w_e);
  r += nw;
  if (p_.dw_min.size()) {
    for (int i = 0; i < p_.Hc; ++i) b_in_.segment(r + i * m_, m_) = p_.dw_max;
    r += nw;
    for (int i = 0; i < p_.Hc; ++i) b_in_.segment(r + i * m_, m_) = -p_.dw_min;
    r += nw;
  }
  if (soft_) {
    const Eigen::Index pc = p_.Cc.rows();
    w_ = wprev_ + du_;
    ycur_.noalias() = Pc_ * x_;
    ycur_.noalias() += Gc_ * w_;
    for (int j = 0; j < p_.Hp; ++j) {
      for (const auto& [i, side] : soft_rows_) {
        const double free = yc_e_[i] + ycur_[j * pc + i];  // absolute output with ΔW = 0
        b_in_[r++] = side > 0 ? p_.yc_max[i] - free : free - p_.yc_min[i];
      }
    }
    b_in_[r++] = 0.0;
  }

  warm_.assign(qp_result_.active.begin(), qp_result_.active.end());
  qp_->solve(f_, b_eq_, b_in_, warm_, qp_result_);
  if (qp_result_.status == QpStatus::optimal) {
    status_ = MpcStatus::ok;
    w_ = wprev_ + qp_result_.z.head(m_);
  } else {
    status_ = qp_result_.status == QpStatus::infeasible ? MpcStatus::infeasible
                                                        : MpcStatus::iteration_limit;
    w_ = wprev_;  // hold the last command, kept within the hard bounds
  }
  w_ = (w_ + p_.w_e).cwiseMax(p_.w_min).cwiseMin(p_.w_max) - p_.w_e;
  wprev_ = w_;
  solve_us_ = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t_start).count();
  w_ += p_.w_e;
  if (p_.estimator) p_.estimator->update(t, y, w_);
  return w_;
}

std::vector<std::string> MpcController::signal_names() {
  return {"mpc.status", "mpc.iterations", "mpc.active", "mpc.solve_us", "mpc.d_u", "mpc.slack"};
}

const Eigen::VectorXd& MpcController::signals() const {
  const bool ok = status_ == MpcStatus::ok;
  signals_ << static_cast<double>(status_), qp_result_.iterations,
      static_cast<double>(qp_result_.active.size()), solve_us_, du_.size() ? du_[0] : 0.0,
      (soft_ && ok) ? qp_result_.z[nz_ - 1] : 0.0;
  return signals_;
}

}  // namespace flexlab
