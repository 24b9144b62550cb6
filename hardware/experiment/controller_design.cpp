#include "hardware/experiment/controller_design.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "control/discrete_kalman.h"
#include "control/discretize.h"
#include "control/hybrid_force.h"
#include "control/eigenvalues.h"
#include "control/kalman.h"
#include "control/matrix_checks.h"
#include "control/mpc_controller.h"
#include "control/open_loop.h"
#include "control/pid.h"
#include "control/riccati.h"
#include "control/state_feedback.h"
#include "control/steady_state_target.h"
#include "hardware/experiment/robust_design.h"
#include "model/json_fields.h"
#include "model/rigid_counterpart.h"

namespace flexlab {

namespace {

using nlohmann::json;

int state_index(const Mechanism& m, const std::string& label, const std::string& path) {
  return m.require_state_index(label, path);
}

// A positive-definite scalar weight or a diagonal given as one number per input.
Eigen::MatrixXd input_weight(const json& s, const std::string& key, const std::string& path,
                             int m, double fallback, bool strictly_positive) {
  Eigen::MatrixXd W = Eigen::MatrixXd::Identity(m, m) * fallback;
  if (!s.contains(key)) return W;
  const json& v = s[key];
  const std::string p = path + "." + key;
  auto check = [&](const json& x, const std::string& pp) {
    if (!x.is_number() || !std::isfinite(x.get<double>())) json_error(pp, "expected a finite number");
    const double d = x.get<double>();
    if (strictly_positive ? !(d > 0) : !(d >= 0)) json_error(pp, strictly_positive ? "must be > 0" : "must be ≥ 0");
    return d;
  };
  if (v.is_array()) {
    if (static_cast<int>(v.size()) != m) json_error(p, "expected " + std::to_string(m) + " values, one per input");
    for (int i = 0; i < m; ++i) W(i, i) = check(v[i], p + "[" + std::to_string(i) + "]");
  } else {
    W.diagonal().setConstant(check(v, p));
  }
  return W;
}

// Diagonal state weight over the groups u, du, q, dq with per-label overrides.
Eigen::VectorXd state_weights(const json& w, const std::string& path, const Mechanism& m, int n) {
  const int nf = m.num_free(), nq = m.num_joints();
  Eigen::VectorXd d(n);
  const double wu = json_number(w, "u", path, 0.0, 0.0), wdu = json_number(w, "du", path, 0.0, 0.0);
  const double wq = json_number(w, "q", path, 0.0, 0.0), wdq = json_number(w, "dq", path, 0.0, 0.0);
  // Layout [u̇ (nf), q̇ (nq), u (nf), q (nq)].
  d.segment(0, nf).setConstant(wdu);
  d.segment(nf, nq).setConstant(wdq);
  d.segment(nf + nq, nf).setConstant(wu);
  d.segment(2 * nf + nq, nq).setConstant(wq);
  if (w.contains("overrides")) {
    const json& o = w["overrides"];
    if (!o.is_object()) json_error(path + ".overrides", "expected {\"label\": weight}");
    for (auto it = o.begin(); it != o.end(); ++it) {
      const std::string p = path + ".overrides." + it.key();
      const int k = state_index(m, it.key(), p);
      if (!it->is_number() || !std::isfinite(it->get<double>()) || it->get<double>() < 0) {
        json_error(p, "expected a finite number ≥ 0");
      }
      d[k] = it->get<double>();
    }
  }
  for (auto it = w.begin(); it != w.end(); ++it) {
    const std::string& k = it.key();
    if (k != "u" && k != "du" && k != "q" && k != "dq" && k != "overrides") {
      json_error(path + "." + k, "unknown weight group (use u, du, q, dq, overrides)");
    }
  }
  return d;
}

Eigen::VectorXd torque_vector(const json& v, const std::string& path, int m) {
  Eigen::VectorXd t(m);
  if (v.is_number()) {
    t.setConstant(v.get<double>());
  } else if (v.is_array() && static_cast<int>(v.size()) == m) {
    for (int i = 0; i < m; ++i) {
      if (!v[i].is_number()) json_error(path + "[" + std::to_string(i) + "]", "expected a number [N·m]");
      t[i] = v[i].get<double>();
    }
  } else {
    json_error(path, "expected a number or one value per joint [N·m]");
  }
  if (!t.allFinite()) json_error(path, "must be finite");
  return t;
}

// Selection matrix of the rig's measurements (rows of the identity).
Eigen::MatrixXd measurement_matrix(const DesignContext& ctx, int n, const std::string& path) {
  if (ctx.measured_states.empty()) json_error(path, "the rig measures nothing");
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(ctx.measured_states.size()), n);
  for (std::size_t i = 0; i < ctx.measured_states.size(); ++i) {
    const int k = ctx.measured_states[i];
    if (k < 0 || k >= n) json_error(path, "measurement " + std::to_string(i) + " is not a plant state");
    H(static_cast<Eigen::Index>(i), k) = 1.0;
  }
  return H;
}

Eigen::MatrixXd noise_variances(const json& e, const std::string& path, Eigen::Index ny) {
  const json& rn = json_require(e, "measurement_noise", path);
  const std::string p = path + ".measurement_noise";
  if (!rn.is_array() || static_cast<Eigen::Index>(rn.size()) != ny) {
    json_error(p, "expected " + std::to_string(ny) + " variances, one per sensor");
  }
  Eigen::MatrixXd Rn = Eigen::MatrixXd::Zero(ny, ny);
  for (Eigen::Index i = 0; i < ny; ++i) {
    const json& v = rn[static_cast<std::size_t>(i)];
    if (!v.is_number() || !std::isfinite(v.get<double>()) || !(v.get<double>() > 0)) {
      json_error(p + "[" + std::to_string(i) + "]", "must be a finite number > 0");
    }
    Rn(i, i) = v.get<double>();
  }
  return Rn;
}

// y is the full state in the plant's order (H = I).
bool measures_full_state(const DesignContext& ctx, int n) {
  if (static_cast<int>(ctx.measured_states.size()) != n) return false;
  for (int i = 0; i < n; ++i) {
    if (ctx.measured_states[static_cast<std::size_t>(i)] != i) return false;
  }
  return true;
}

bool sampled_loop_stable(const Eigen::MatrixXd& Ad, const Eigen::MatrixXd& Bd, const Eigen::MatrixXd& K) {
  const Eigen::VectorXcd z = eigenvalues(Ad - Bd * K);
  return z.cwiseAbs().maxCoeff() < 1.0;
}

StateSpace torque_model(const LinearModel& lm, int nq) {
  StateSpace s;
  s.A = lm.F;
  s.B = lm.G.leftCols(nq);
  s.C = Eigen::MatrixXd::Identity(lm.F.rows(), lm.F.rows());
  s.D = Eigen::MatrixXd::Zero(lm.F.rows(), nq);
  return s;
}

struct TorqueBand {
  Eigen::VectorXd lo, hi;  // absolute [N·m]
};

// "torque_bounds": { "min", "max", "about": "equilibrium" | "zero" } — the thesis's
// −8 ≤ τ ≤ 8 N·m can only bound τ − τ_e near q = 0, where gravity alone needs 8.7 N·m.
TorqueBand torque_band(const json& s, const std::string& path, const Eigen::VectorXd& te,
                       std::pair<double, double> fallback) {
  const json tb = s.value("torque_bounds", json{{"min", fallback.first}, {"max", fallback.second},
                                                {"about", "equilibrium"}});
  const std::string tp = path + ".torque_bounds";
  const std::string about = json_string(tb, "about", tp, "equilibrium");
  if (about != "equilibrium" && about != "zero") json_error(tp + ".about", "expected \"equilibrium\" or \"zero\"");
  const double tmin = json_number(tb, "min", tp, fallback.first), tmax = json_number(tb, "max", tp, fallback.second);
  if (!(tmin < tmax)) json_error(tp + ".min", "must be < max");
  const Eigen::VectorXd base = about == "equilibrium" ? te : Eigen::VectorXd::Zero(te.size());
  TorqueBand b{base.array() + tmin, base.array() + tmax};
  if (about == "zero" && ((te - b.lo).minCoeff() <= 0 || (b.hi - te).minCoeff() <= 0)) {
    json_error(tp, "the equilibrium torque " + num(te[0]) + " N·m lies outside the bounds: the arm cannot be held");
  }
  return b;
}

std::shared_ptr<Controller> design_lqr(const json& s, const DesignContext& ctx, const std::string& path) {
  const Mechanism& mech = *ctx.mechanism;
  const LinearModel& lm = *ctx.model;
  const int n = static_cast<int>(lm.F.rows()), nq = mech.num_joints();
  const Eigen::VectorXd qd = state_weights(json_require(s, "weights", path), path + ".weights", mech, n);
  const Eigen::MatrixXd R = input_weight(s, "R", path, nq, 1.0, true);
  const bool discrete = json_bool(s, "discrete", path, false);
  const double limit = json_number(s, "torque_limit", path, 20.0, 1e-9);
  const StateSpace ct = torque_model(lm, nq);
  const StateSpace dt = c2d_zoh(ct, ctx.Ts);
  LqrGain g;
  try {
    g = discrete ? dlqr(dt.A, dt.B, Eigen::MatrixXd(qd.asDiagonal()), R)
                 : lqr(ct.A, ct.B, Eigen::MatrixXd(qd.asDiagonal()), R);
  } catch (const std::exception& e) {
    json_error(path + ".weights", std::string("no LQR gain: ") + e.what());
  }
  if (!sampled_loop_stable(dt.A, dt.B, g.K)) {
    json_error(path + ".weights", "the gain does not stabilize the loop sampled at Ts = " + num(ctx.Ts) +
                                      " s (try \"discrete\": true or a larger R)");
  }
  StateFeedbackParams p;
  p.name = s.contains("estimator") ? "lqg" : "lqr";
  p.K = g.K;
  p.x_e = lm.equilibrium.x;
  p.u_e = lm.equilibrium.torque.head(nq);
  const int iq = mech.num_coords() + mech.num_free();  // first q in [u̇, q̇, u, q]
  Eigen::MatrixXd Cr = Eigen::MatrixXd::Zero(nq, n);
  for (int j = 0; j < nq; ++j) Cr(j, iq + j) = 1.0;
  p.r_e = Cr * lm.equilibrium.x;
  const SteadyStateTarget tg = discrete ? steady_state_target(dt.A, dt.B, Cr, true)
                                        : steady_state_target(ct.A, ct.B, Cr, false);
  p.Nx = tg.Nx;
  p.Nu = tg.Nu;
  p.u_min = Eigen::VectorXd::Constant(nq, -limit);
  p.u_max = Eigen::VectorXd::Constant(nq, limit);
  p.input_delay = static_cast<int>(json_integer(s, "input_delay", path, 0, 0, 100));
  if (p.input_delay > 0) {
    p.A_d = dt.A;
    p.B_d = dt.B;
  }
  if (s.contains("estimator")) {
    const std::string ep = path + ".estimator";
    const json& e = s["estimator"];
    const Eigen::MatrixXd H = measurement_matrix(ctx, n, ep);
    const Eigen::MatrixXd Rn = noise_variances(e, ep, H.rows());
    const double qn = json_number(e, "process_noise", ep, 1.0, 1e-300);
    // Discrete predictor–corrector filter at the loop period: white torque noise of
    // intensity qn held over a period (covariance Bd qn/Ts Bdᵀ).
    DiscreteKalmanParams kp;
    kp.A = dt.A;
    kp.B = dt.B;
    kp.C = H;
    kp.Qd = dt.B * (qn / ctx.Ts) * dt.B.transpose();
    kp.Qd = 0.5 * (kp.Qd + kp.Qd.transpose()).eval();
    kp.Rd = Rn;
    kp.x_e = lm.equilibrium.x;
    kp.u_e = p.u_e;
    kp.y_e = H * lm.equilibrium.x;
    kp.Ts = ctx.Ts;
    kp.state_labels = lm.state_labels;
    try {
      p.estimator = std::make_shared<DiscreteKalmanFilter>(kp);
    } catch (const std::exception& ex) {
      json_error(ep, std::string("no Kalman filter: ") + ex.what());
    }
  } else if (!measures_full_state(ctx, n)) {
    json_error(path, "full-state LQR needs every state measured, in state order (the rig measures " +
                         std::to_string(ctx.measured_states.size()) + " of " + std::to_string(n) +
                         "); give \"estimator\" for LQG");
  }
  return std::make_shared<StateFeedbackController>(std::move(p));
}

std::shared_ptr<Controller> design_mpc(const json& s, const DesignContext& ctx, const std::string& path) {
  const Mechanism& mech = *ctx.mechanism;
  const LinearModel& lm = *ctx.model;
  const int n = static_cast<int>(lm.F.rows()), nq = mech.num_joints();
  MpcParams p;
  p.Ts = ctx.Ts;
  p.Hp = static_cast<int>(json_integer(s, "Hp", path, 20, 1, kMaxHp));
  p.Hc = static_cast<int>(json_integer(s, "Hc", path, 5, 1, kMaxHc));
  if (p.Hc > p.Hp) json_error(path + ".Hc", "must be ≤ Hp (" + std::to_string(p.Hp) + ")");
  const StateSpace dt = c2d_zoh(torque_model(lm, nq), ctx.Ts);
  p.A = dt.A;
  p.B = dt.B;
  std::vector<std::string> outs = {"q", "u19"};
  if (s.contains("outputs")) {
    const json& o = s["outputs"];
    if (!o.is_array() || o.empty()) json_error(path + ".outputs", "expected a non-empty array of state labels");
    outs.clear();
    for (const auto& l : o) {
      if (!l.is_string()) json_error(path + ".outputs", "expected state labels");
      outs.push_back(l.get<std::string>());
    }
  }
  const int pout = static_cast<int>(outs.size());
  p.C = Eigen::MatrixXd::Zero(pout, n);
  std::vector<int> out_state(outs.size());
  for (int i = 0; i < pout; ++i) {
    out_state[i] = state_index(mech, outs[i], path + ".outputs[" + std::to_string(i) + "]");
    p.C(i, out_state[i]) = 1.0;
  }
  p.Q = Eigen::VectorXd::Ones(pout);
  if (s.contains("Q")) {
    const json& q = s["Q"];
    if (!q.is_array() || static_cast<int>(q.size()) != pout) json_error(path + ".Q", "expected one weight per output");
    for (int i = 0; i < pout; ++i) {
      if (!q[i].is_number() || !std::isfinite(q[i].get<double>()) || q[i].get<double>() < 0) {
        json_error(path + ".Q[" + std::to_string(i) + "]", "must be a finite number ≥ 0");
      }
      p.Q[i] = q[i].get<double>();
    }
  }
  p.R1 = input_weight(s, "R1", path, nq, 0.0, false);
  p.R2 = input_weight(s, "R2", path, nq, 0.0, false);
  p.x_e = lm.equilibrium.x;
  p.w_e = lm.equilibrium.torque.head(nq);
  // The reference sets q (one per joint), which must be a cost output.
  const int iq = mech.num_coords() + mech.num_free();
  for (int j = 0; j < nq; ++j) {
    int found = -1;
    for (int i = 0; i < pout; ++i) if (out_state[i] == iq + j) found = i;
    if (found < 0) json_error(path + ".outputs", "must include the joint angle " + mech.state_labels()[iq + j]);
    p.ref_outputs.push_back(found);
  }
  p.r_e.resize(nq);
  for (int j = 0; j < nq; ++j) p.r_e[j] = lm.equilibrium.x[iq + j];
  // Torque bounds, about the equilibrium torque (thesis ±8 N·m) or absolute.
  const TorqueBand band = torque_band(s, path, p.w_e, {-8.0, 8.0});
  p.w_min = band.lo;
  p.w_max = band.hi;
  if (s.contains("move_bounds")) {
    const json& mb = s["move_bounds"];
    const std::string mp = path + ".move_bounds";
    p.dw_min = Eigen::VectorXd::Constant(nq, json_number(mb, "min", mp, NAN, -1e6, 0.0));
    p.dw_max = Eigen::VectorXd::Constant(nq, json_number(mb, "max", mp, NAN, 0.0, 1e6));
  }
  if (s.contains("output_bounds")) {
    const json& ob = s["output_bounds"];
    const std::string op = path + ".output_bounds";
    if (!ob.is_array()) json_error(op, "expected an array");
    if (static_cast<double>(ob.size()) * 2 * p.Hp > kMaxSoftRows) {
      json_error(op, std::to_string(ob.size()) + " bounds over Hp = " + std::to_string(p.Hp) +
                         " make more than " + std::to_string(kMaxSoftRows) + " QP rows");
    }
    p.Cc = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(ob.size()), n);
    p.yc_min.resize(static_cast<Eigen::Index>(ob.size()));
    p.yc_max.resize(static_cast<Eigen::Index>(ob.size()));
    for (std::size_t i = 0; i < ob.size(); ++i) {
      const std::string bp = op + "[" + std::to_string(i) + "]";
      const int k = state_index(mech, json_string(ob[i], "state", bp), bp + ".state");
      p.Cc(static_cast<Eigen::Index>(i), k) = 1.0;
      p.yc_min[static_cast<Eigen::Index>(i)] = json_number(ob[i], "min", bp, -INFINITY);
      p.yc_max[static_cast<Eigen::Index>(i)] = json_number(ob[i], "max", bp, INFINITY);
    }
    p.soft_weight = json_number(s, "soft_weight", path, p.soft_weight, 1e-12);
  }
  // Estimator: augmented Kalman observer, state [x; d_u (torque); d_y (one per extra sensor)].
  const json est = s.value("estimator", json::object());
  const std::string ep = path + ".estimator";
  if (est.is_string()) {
    if (est != "none") json_error(ep, "expected an object or \"none\"");
    if (!measures_full_state(ctx, n)) json_error(ep, "\"none\" needs every state measured, in state order");
    p.input_disturbance = false;
  } else {
    const Eigen::MatrixXd Hm = measurement_matrix(ctx, n, ep);
    const Eigen::Index ny = Hm.rows();
    if (ny < nq) json_error(ep, "needs at least one sensor per joint");
    // Output disturbances on every sensor except the first nq that measure a joint angle.
    std::vector<Eigen::Index> dy_sensor;
    std::vector<bool> angle_seen(static_cast<std::size_t>(nq), false);
    std::vector<int> seen_states;
    for (Eigen::Index i = 0; i < ny; ++i) {
      const int k = ctx.measured_states[static_cast<std::size_t>(i)];
      if (std::find(seen_states.begin(), seen_states.end(), k) != seen_states.end()) {
        json_error(ep, "two sensors measure " + mech.state_labels()[static_cast<std::size_t>(k)] +
                           ": each measured state needs its own disturbance model");
      }
      seen_states.push_back(k);
      if (k >= iq && k < iq + nq) {
        angle_seen[static_cast<std::size_t>(k - iq)] = true;
      } else {
        dy_sensor.push_back(i);
      }
    }
    for (int j = 0; j < nq; ++j) {
      if (!angle_seen[static_cast<std::size_t>(j)]) {
        json_error(ep, "the rig must measure joint angle " + mech.state_labels()[static_cast<std::size_t>(iq + j)] +
                           " for offset-free tracking");
      }
    }
    const Eigen::Index ndy = static_cast<Eigen::Index>(dy_sensor.size()), na = n + nq + ndy;
    const double qn = json_number(est, "process_noise", ep, 1.0, 1e-300);
    const double qd = json_number(est, "disturbance_noise", ep, 1.0, 1e-300);
    const double qdy = json_number(est, "output_disturbance_noise", ep, 1e-10, 1e-300);
    Eigen::MatrixXd Rn = Eigen::MatrixXd::Identity(ny, ny) * 1e-10;
    if (est.contains("measurement_noise")) Rn = noise_variances(est, ep, ny);
    // Discrete model augmented with the disturbances (held constant), sampled at Ts.
    Eigen::MatrixXd Aa = Eigen::MatrixXd::Identity(na, na), Ba = Eigen::MatrixXd::Zero(na, nq);
    Aa.topLeftCorner(n, n) = dt.A;
    Aa.block(0, n, n, nq) = dt.B;
    Ba.topRows(n) = dt.B;
    Eigen::MatrixXd Ha = Eigen::MatrixXd::Zero(ny, na);
    Ha.leftCols(n) = Hm;
    for (Eigen::Index j = 0; j < ndy; ++j) Ha(dy_sensor[j], n + nq + j) = 1.0;
    // Noise: white torque of intensity qn held over a period (covariance Bd qn/Ts Bdᵀ),
    // random walks of intensity qd, qdy for the disturbances.
    Eigen::MatrixXd Qd = Eigen::MatrixXd::Zero(na, na);
    Qd.topLeftCorner(n, n) = dt.B * (qn / ctx.Ts) * dt.B.transpose();
    Qd.block(n, n, nq, nq).diagonal().setConstant(qd * ctx.Ts);
    if (ndy) Qd.bottomRightCorner(ndy, ndy).diagonal().setConstant(qdy * ctx.Ts);
    p.Cd = Eigen::MatrixXd::Zero(pout, ndy);
    for (int i = 0; i < pout; ++i) {
      for (Eigen::Index j = 0; j < ndy; ++j) {
        if (ctx.measured_states[static_cast<std::size_t>(dy_sensor[j])] == out_state[i]) p.Cd(i, j) = 1.0;
      }
    }
    DiscreteKalmanParams kp;
    kp.A = Aa;
    kp.B = Ba;
    kp.C = Ha;
    kp.Qd = 0.5 * (Qd + Qd.transpose());
    kp.Rd = Rn;
    kp.x_e = Eigen::VectorXd::Zero(na);
    kp.x_e.head(n) = lm.equilibrium.x;
    kp.u_e = p.w_e;
    kp.y_e = Hm * lm.equilibrium.x;
    kp.Ts = ctx.Ts;
    kp.state_labels = lm.state_labels;
    for (int j = 0; j < nq; ++j) kp.state_labels.push_back("d_tau" + std::to_string(j));
    for (Eigen::Index j = 0; j < ndy; ++j) kp.state_labels.push_back("d_y" + std::to_string(j));
    try {
      p.estimator = std::make_shared<DiscreteKalmanFilter>(kp);
    } catch (const std::exception& ex) {
      json_error(ep, std::string("no Kalman filter for the disturbance-augmented model: ") + ex.what());
    }
  }
  // An open-loop unstable model over a long horizon: A^Hp overflows the QP's scale.
  const double growth = eigenvalues(p.A).cwiseAbs().maxCoeff();
  if (growth > 1 && p.Hp * std::log(growth) > std::log(1e8)) {
    json_error(path + ".Hp", "Hp·Ts = " + num(p.Hp * ctx.Ts) + " s is too long for this open-loop unstable model "
                             "(its fastest unstable mode grows by " + num(std::pow(growth, p.Hp)) +
                             " over the horizon); shorten Hp");
  }
  try {
    return std::make_shared<MpcController>(std::move(p));
  } catch (const std::invalid_argument& e) {
    // "mpc.<field>[i]: …" → "<path>.<JSON field>: …"
    std::string msg = e.what();
    static const std::pair<const char*, const char*> fields[] = {
        {"mpc.yc_min", "output_bounds"}, {"mpc.yc_max", "output_bounds"}, {"mpc.dw_min", "move_bounds"},
        {"mpc.dw_max", "move_bounds"}, {"mpc.w_min", "torque_bounds"}, {"mpc.w_max", "torque_bounds"},
        {"mpc.ref_outputs", "outputs"}, {"mpc.soft_weight", "soft_weight"}};
    for (const auto& [from, to] : fields) {
      if (msg.rfind(from, 0) == 0) {
        const std::size_t colon = msg.find(':');
        throw std::invalid_argument(path + "." + to + msg.substr(colon));
      }
    }
    throw std::invalid_argument(msg.rfind("mpc.", 0) == 0 ? path + msg.substr(3) : path + ": " + msg);
  }
}

std::shared_ptr<Controller> design_pid(const json& s, const DesignContext& ctx, const std::string& path) {
  const Mechanism& mech = *ctx.mechanism;
  if (mech.num_joints() != 1) json_error(path, "PID drives one joint; this mechanism has " + std::to_string(mech.num_joints()));
  const std::string label = json_string(s, "measurement", path, "q");
  const int k = state_index(mech, label, path + ".measurement");
  PidParams p;
  p.measurement_index = measurement_of(ctx, k);
  if (p.measurement_index < 0) json_error(path + ".measurement", "the rig does not measure " + label);
  p.kp = json_number(s, "kp", path, 0.0);
  p.ki = json_number(s, "ki", path, 0.0);
  p.kd = json_number(s, "kd", path, 0.0);
  p.n = json_number(s, "n", path, p.n);
  p.tf = json_number(s, "tf", path, 0.0);
  p.tt = json_number(s, "tt", path, 0.0);
  const double limit = json_number(s, "torque_limit", path, 20.0, 1e-9);
  p.u_min = -limit;
  p.u_max = limit;
  if (s.contains("torque_bounds")) {
    const TorqueBand band = torque_band(s, path, ctx.model->equilibrium.torque.head(1), {-limit, limit});
    p.u_min = band.lo[0];
    p.u_max = band.hi[0];
  }
  if (!s.contains("bias") || s["bias"] == "equilibrium") {
    p.u_bias = ctx.model->equilibrium.torque[0];
  } else {
    p.u_bias = json_number(s, "bias", path, 0.0);
  }
  const std::string don = json_string(s, "derivative_on", path, "measurement");
  if (don != "measurement" && don != "error") json_error(path + ".derivative_on", "expected \"measurement\" or \"error\"");
  p.derivative_on = don == "error" ? PidDerivativeOn::error : PidDerivativeOn::measurement;
  if (const json* f = json_member(s, "filters")) {
    const std::string at = path + ".filters";
    if (!f->is_array()) json_error(at, "must be an array of {type: low_pass|notch, omega, zeta[, depth]}");
    if (f->size() > static_cast<std::size_t>(PidParams::kMaxFilters))
      json_error(at, "at most " + std::to_string(PidParams::kMaxFilters) + " sections");
    for (std::size_t i = 0; i < f->size(); ++i) {
      const json& e = (*f)[i];
      const std::string ei = at + "[" + std::to_string(i) + "]";
      json_check_keys(e, ei, {"type", "omega", "zeta", "depth"});
      const std::string kind = json_string(e, "type", ei);
      if (kind != "low_pass" && kind != "notch") json_error(ei + ".type", "expected \"low_pass\" or \"notch\"");
      if (kind == "low_pass" && e.contains("depth")) json_error(ei + ".depth", "only a notch has a depth");
      PidFilter pf;
      pf.kind = kind == "notch" ? PidFilter::Kind::notch : PidFilter::Kind::low_pass;
      pf.omega = json_number(e, "omega", ei, std::nan(""));
      pf.zeta = json_number(e, "zeta", ei, std::nan(""));
      pf.depth = kind == "notch" ? json_number(e, "depth", ei, 0.0) : 0.0;
      p.filters.push_back(pf);
    }
    p.Ts = ctx.Ts;
  }
  const std::string aw = json_string(s, "anti_windup", path, "back_calculation");
  if (aw != "back_calculation" && aw != "conditional_integration") {
    json_error(path + ".anti_windup", "expected \"back_calculation\" or \"conditional_integration\"");
  }
  p.anti_windup = aw == "back_calculation" ? PidAntiWindup::back_calculation : PidAntiWindup::conditional_integration;
  try {
    return std::make_shared<PidController>(p);
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();  // "pid.kp: …" → "<path>.kp: …"
    throw std::invalid_argument(msg.rfind("pid.", 0) == 0 ? path + msg.substr(3) : path + ": " + msg);
  }
}

}  // namespace

namespace {

// Hybrid position/force control (control/hybrid_force.h) around an inner position
// controller; the rigid counterpart (model/rigid_counterpart.h) at the design angle
// gives J and the moment arm, its gravity torque at 0 and 90° the a cos q + b sin q law.
std::shared_ptr<Controller> design_hybrid(const json& s, const DesignContext& ctx, const std::string& path) {
  const Mechanism& mech = *ctx.mechanism;
  if (mech.num_joints() != 1) json_error(path + ".type", "hybrid force control is for one-joint mechanisms");
  if (!s.contains("inner")) json_error(path + ".inner", "missing: the position controller (pid, lqr, mpc …)");
  if (s["inner"].is_object() && s["inner"].value("type", "") == "hybrid") json_error(path + ".inner.type", "must not be hybrid");
  std::shared_ptr<Controller> inner = design_controller(s["inner"], ctx, path + ".inner");
  const double q_design = ctx.model->equilibrium.x[ctx.model->equilibrium.x.size() - 1];
  const RigidCounterpart rc = rigid_counterpart(mech, q_design);
  HybridForceParams p;
  p.estimator.J = rc.J;
  p.estimator.L1 = rc.arm;
  p.estimator.Ts = ctx.Ts;
  p.gravity_cos = rigid_counterpart(mech, 0.0).tau_g;
  p.gravity_sin = rigid_counterpart(mech, std::numbers::pi / 2).tau_g;
  const std::string ep = path + ".estimator";
  const json e = s.value("estimator", json::object());
  if (!e.is_object()) json_error(ep, "expected an object");
  const std::string src = json_string(e, "source", ep, "encoder");
  if (src == "accelerometer") {
    p.estimator.source = AccelerationSource::accelerometer;
    const int kdq = mech.num_coords() - 1;  // the state dq (x = [u̇, q̇, u, q])
    for (std::size_t i = 0; i < ctx.measured_rates.size(); ++i) {
      if (ctx.measured_rates[i] == kdq) p.acc_index = static_cast<int>(i);
    }
    if (p.acc_index < 0) {
      json_error(ep + ".source", "the rig has no joint accelerometer (a sensor {\"state\": \"dq\", \"derivative\": true})");
    }
  } else if (src != "encoder") {
    json_error(ep + ".source", "expected \"encoder\" or \"accelerometer\"");
  }
  p.estimator.cutoff = json_number(e, "cutoff", ep, 20.0, 1e-6, std::numbers::pi / ctx.Ts * 0.999);
  p.estimator.damping = json_number(e, "damping", ep, std::numbers::sqrt2 / 2, 1e-3, 10.0);
  p.theta = json_number(s, "theta_deg", path, 5.0, 0.0, 1e4) * std::numbers::pi / 180;
  p.band = json_number(s, "band", path, 0.0, 0.0, 1e3);
  p.rate_limit = json_number(s, "rate_limit_deg", path, 60.0, 1e-6, 1e5) * std::numbers::pi / 180;
  p.q_index = -1;
  const int kq = 2 * mech.num_coords() - 1;
  for (std::size_t i = 0; i < ctx.measured_states.size(); ++i) {
    if (ctx.measured_states[i] == kq) p.q_index = static_cast<int>(i);
  }
  if (p.q_index < 0) json_error(path, "the rig does not measure q, which the force estimator needs");
  return std::make_shared<HybridForceController>(inner, p);
}

}  // namespace

std::shared_ptr<Controller> design_controller(const json& spec, const DesignContext& ctx,
                                              const std::string& path) {
  if (!ctx.mechanism || !ctx.model) throw std::invalid_argument(path + ": no mechanism/model to design for");
  if (!(ctx.Ts > 0) || !std::isfinite(ctx.Ts)) throw std::invalid_argument(path + ": the loop period Ts must be > 0");
  if (!spec.is_object()) json_error(path, "expected an object with a \"type\"");
  const int nq = ctx.mechanism->num_joints();
  const std::string type = json_string(spec, "type", path);
  if (type == "open_loop") {
    if (!spec.contains("torque") || spec["torque"] == "equilibrium") {
      return std::make_shared<OpenLoopController>(Eigen::VectorXd(ctx.model->equilibrium.torque.head(nq)));
    }
    return std::make_shared<OpenLoopController>(torque_vector(spec["torque"], path + ".torque", nq));
  }
  if (type == "lqr") return design_lqr(spec, ctx, path);
  if (type == "mpc") return design_mpc(spec, ctx, path);
  if (type == "pid") return design_pid(spec, ctx, path);
  if (type == "hybrid") return design_hybrid(spec, ctx, path);
  if (is_robust_type(type)) return robust_controller(*design_robust_memo(spec, ctx, path), spec, ctx, path);
  json_error(path + ".type", "unknown controller \"" + type +
                                 "\" (open_loop, lqr, mpc, pid, hybrid, hinf_mixed, hinf_loop_shaping)");
}

}  // namespace flexlab
