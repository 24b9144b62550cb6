// MpcController: constrained linear MPC of thesis ch. 4 (eqs. 4-1…4-9), condensed
// and solved each period by our own active-set QP (qp_solver.h), warm-started from
// the previous period's active set.
//
// Model, in deviations about the operating point (x_e, w_e):
//     x_{k+1} = A x_k + B (w_k + d_u),   y = C x + Cd d_y   (cost outputs, p)
// d_u (input disturbance, m) and d_y (output disturbances, n_dy) are constants the
// estimator supplies with the state: estimate() = [x̂ (n); d̂_u (m, if any); d̂_y (n_dy)]
// (absolute x̂, deviation d̂). With as many disturbances as measured outputs this
// makes the loop offset-free (Pannocchia & Rawlings 2003): the model/plant output
// difference is absorbed by d̂ and the set point moves with it.
// Target (steady_state_target.h): referenced outputs C_ref x_s + Cd_ref d̂_y = r − r_e,
//     x_s = Nx (r̃ − Cd_ref d̂_y),  w_s = Nu (r̃ − Cd_ref d̂_y) − d̂_u.
// Cost over moves ΔW = [Δw_0 … Δw_{Hc−1}] (eq. 4-3; outputs j = 1…Hp):
//     Σ_j ‖y_j − y_s‖²_Q + Σ_i ‖Δw_i‖²_R1 + Σ_i ‖w_i − w_s‖²_R2,  y_s = C x_s + Cd d̂_y
// (R2 weighs the input about its steady-state value, so it costs no offset).
// Constraints: w_min ≤ w_e + w_i ≤ w_max (absolute, hard, i < Hc; held after Hc);
// optional dw_min ≤ Δw_i ≤ dw_max (hard); optional soft output bounds
// yc_min − ε ≤ Cc x_j + yc_e ≤ yc_max + ε (j = 1…Hp, absolute) with one slack ε ≥ 0 in
// the constraints' units, costing soft_weight·ε² + soft_linear·ε (on the model's
// Cc x, without the output-disturbance estimates). If the QP is not
// solved the previous command, clamped to the hard bounds, is held and status() says why.
// Units: SI throughout (w [N·m], angles [rad], displacements [m]); Ts [s].
#pragma once

#include <Eigen/Dense>
#include <memory>
#include <string>
#include <vector>

#include "control/controller.h"
#include "control/estimator.h"
#include "control/qp_solver.h"

namespace flexlab {

struct MpcParams {
  Eigen::MatrixXd A, B;          // discrete model at Ts (n×n, n×m)
  Eigen::MatrixXd C;             // cost outputs (p×n)
  Eigen::MatrixXd Cd;            // output disturbances → cost outputs (p×n_dy); may be p×0
  Eigen::VectorXd Q;             // output weights (p), ≥ 0
  Eigen::MatrixXd R1, R2;        // Δw and w weights (m×m), symmetric ≥ 0
  int Hp = 20, Hc = 5;           // horizons, 1 ≤ Hc ≤ Hp
  double Ts = 0.01;              // sample period [s]
  Eigen::VectorXd x_e, w_e;      // operating point (n, m)
  std::vector<int> ref_outputs;  // rows of C the reference sets (m of them)
  Eigen::VectorXd r_e;           // reference at the operating point (m)
  Eigen::VectorXd w_min, w_max;  // absolute input bounds (m)
  Eigen::VectorXd dw_min, dw_max;  // move bounds (m) or empty
  Eigen::MatrixXd Cc;            // constrained outputs (pc×n) or 0×n
  Eigen::VectorXd yc_min, yc_max;  // absolute bounds (pc); ±inf allowed on one side
  double soft_weight = 1e8, soft_linear = 1e4;
  std::shared_ptr<Estimator> estimator{};  // empty: y is the full state, d̂ = 0
  bool input_disturbance = true;           // estimate() carries d̂_u (m) after x̂
  int qp_max_iterations = 0;               // 0: the solver's automatic limit
};

enum class MpcStatus { ok = 0, infeasible = 1, iteration_limit = 2 };

class MpcController final : public Controller {
 public:
  /// Validates (std::invalid_argument naming the field, "mpc.Hc: …") and builds the
  /// condensed QP (prediction, Hessian, its factorisation): the expensive part.
  explicit MpcController(MpcParams p);
  ~MpcController() override;

  std::string name() const override { return "mpc"; }
  int num_actuators() const override { return static_cast<int>(p_.B.cols()); }
  void reset(double t0) override;
  /// Seeds the estimator from x_hat_prev (the whole augmented estimate if the sizes
  /// match, else its first n entries as the plant state) and w_{−1} from u_prev.
  void take_over(double t, const Eigen::VectorXd& u_prev, const Eigen::VectorXd& x_hat_prev) override;
  const Eigen::VectorXd& state_estimate() const override;
  /// One period: estimate → target → gradient and bounds → warm-started QP → w_0.
  /// Once warmed no heap allocation.
  const Eigen::VectorXd& update(double t, const Eigen::VectorXd& y,
                                const Eigen::VectorXd& reference) override;
  std::vector<std::string> signal_labels() const override { return signal_names(); }
  /// mpc.status, .iterations, .active, .solve_us [µs], .d_u, .slack: what signals() reports.
  static std::vector<std::string> signal_names();
  const Eigen::VectorXd& signals() const override;

  MpcStatus status() const { return status_; }
  const std::string& status_message() const { return qp_result_.message; }
  const MpcParams& params() const { return p_; }
  const QpResult& last_qp() const { return qp_result_; }
  /// The QP of the last update, for tests: ½ zᵀHz + fᵀz, A_in z ≤ b_in.
  const Eigen::MatrixXd& hessian() const { return H_; }
  const Eigen::VectorXd& gradient() const { return f_; }

 private:
  MpcParams p_;
  Eigen::Index n_ = 0, m_ = 0, p_out_ = 0, nz_ = 0, ndy_ = 0;
  bool soft_ = false;
  // Precomputed: f = Fx x̂ + Fw (w_prev + d̂_u) − Fs C x_s + Fr (w_prev − w_s).
  Eigen::MatrixXd H_, Fx_, Fw_, Fs_, Fr_, Nx_, Nu_, Cref_d_;
  // Soft output constraints over the horizon: Yc = Pc x̂ + Gc (w_prev + d̂_u) + Tc ΔW.
  Eigen::MatrixXd Pc_, Gc_;
  Eigen::VectorXd yc_e_;                       // Cc x_e
  std::vector<std::pair<int, int>> soft_rows_;  // (constrained output, +1 upper / −1 lower)
  Eigen::MatrixXd A_in_;
  std::unique_ptr<QpSolver> qp_;
  // Per-period workspace.
  Eigen::VectorXd x_, du_, dy_, rt_, xs_, ws_, wprev_, f_, b_in_, b_eq_, w_, ycur_, tmp_;
  std::vector<int> warm_;
  QpResult qp_result_;
  MpcStatus status_ = MpcStatus::ok;
  double solve_us_ = 0;
  mutable Eigen::VectorXd signals_ = Eigen::VectorXd::Zero(6);  // signals()'s values
};

}  // namespace flexlab
