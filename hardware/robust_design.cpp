#include "hardware/robust_design.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "control/discretize.h"
#include "control/interconnect.h"
#include "control/lti_controller.h"
#include "control/robust/hankel.h"
#include "control/robust/loop_shaping.h"
#include "control/robust/mixed_sensitivity.h"
#include "control/steady_state_target.h"
#include "control/transfer_function.h"
#include "model/json_fields.h"

namespace flexlab {

namespace {

using nlohmann::json;

std::vector<double> coefficients(const json& j, const std::string& path) {
  if (!j.is_array() || j.empty()) json_error(path, "expected an array of coefficients (descending powers of s)");
  if (j.size() > 20) json_error(path, "at most 20 coefficients");
  std::vector<double> c;
  for (std::size_t i = 0; i < j.size(); ++i) c.push_back(json_to_number(j[i], path + "[" + std::to_string(i) + "]"));
  return c;
}

StateSpace siso_weight(const json& j, const std::string& path) {
  json_check_keys(j, path, {"num", "den"});
  const std::vector<double> num = coefficients(json_require(j, "num", path), path + ".num");
  const std::vector<double> den = coefficients(json_require(j, "den", path), path + ".den");
  try {
    const StateSpace w = transfer_function(num, den);
    if (!is_stable(w)) json_error(path + ".den", "the weight must be stable (all roots in Re s < 0)");
    return w;
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    if (what.rfind(path, 0) == 0) throw;
    json_error(path, what);
  }
}

/// A diagonal weight over `channels`: one SISO weight repeated, or one per channel.
StateSpace weight(const json& spec, const char* key, const std::string& path, int channels,
                  const std::vector<double>& num, const std::vector<double>& den) {
  const std::string p = path + "." + key;
  const json* w = json_member(spec, key);
  if (!w) return diagonal_repeat(transfer_function(num, den), channels);
  if (w->is_array()) {
    if (static_cast<int>(w->size()) != channels)
      json_error(p, "expected " + std::to_string(channels) + " weights, one per channel (or one object for all)");
    StateSpace d = siso_weight((*w)[0], p + "[0]");
    for (int i = 1; i < channels; ++i) d = append(d, siso_weight((*w)[static_cast<std::size_t>(i)], p + "[" + std::to_string(i) + "]"));
    return d;
  }
  return diagonal_repeat(siso_weight(*w, p), channels);
}

std::vector<std::string> output_labels(const json& spec, const std::string& path) {
  const json* o = json_member(spec, "outputs");
  if (!o) return {"q", "u25"};
  if (!o->is_array() || o->empty() || o->size() > 8) json_error(path + ".outputs", "expected 1 … 8 state labels");
  std::vector<std::string> l;
  for (std::size_t i = 0; i < o->size(); ++i) {
    if (!(*o)[i].is_string()) json_error(path + ".outputs[" + std::to_string(i) + "]", "expected a state label");
    l.push_back((*o)[i].get<std::string>());
  }
  return l;
}

[[noreturn]] void design_failed(const std::string& path, const std::exception& e) {
  json_error(path, std::string("design failed: ") + e.what());
}

}  // namespace

bool is_robust_type(const std::string& type) { return type == "hinf_mixed" || type == "hinf_loop_shaping"; }

StateSpace thesis_performance_weight(int outputs) {
  std::vector<double> den = poly_from_roots({-0.001, -120, -1});  // (s + 0.001)(0.01 s + 1.2)(s + 1)
  for (double& c : den) c *= 0.01;
  return diagonal_repeat(transfer_function({0.15, 0.27, 0.75}, den), outputs);
}

StateSpace thesis_control_weight() { return transfer_function({0.04, 2e-5}, {1, 10}); }

StateSpace torque_to_outputs(const LinearModel& lm, const Mechanism& m, const std::vector<std::string>& outputs,
                             int joint, const std::string& path) {
  const Eigen::Index n = lm.F.rows();
  if (lm.G.cols() <= joint || joint < 0) json_error(path, "joint " + std::to_string(joint) + " has no torque input");
  StateSpace s;
  s.A = lm.F;
  s.B = lm.G.col(joint);
  s.C = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(outputs.size()), n);
  s.D = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(outputs.size()), 1);
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    const int k = m.state_index(outputs[i]);
    if (k < 0 || k >= n)
      json_error(path + "[" + std::to_string(i) + "]", "unknown state \"" + outputs[i] + "\" (use u7 … u30, q, du7 …, dq)");
    s.C(static_cast<Eigen::Index>(i), k) = 1;
  }
  return s;
}

RobustDesign design_robust(const json& spec, const DesignContext& ctx, const std::string& path) {
  if (!ctx.mechanism || !ctx.model) throw std::invalid_argument(path + ": no mechanism/model to design for");
  const Mechanism& mech = *ctx.mechanism;
  RobustDesign d;
  d.type = json_string(spec, "type", path);
  if (!is_robust_type(d.type)) json_error(path + ".type", "not a robust design type: \"" + d.type + "\"");
  if (d.type == "hinf_mixed") {
    json_check_keys(spec, path, {"type", "outputs", "reduce", "Ws", "WT", "Wu", "gamma_start", "gamma_max",
                                 "gamma_tol", "gamma_factor", "torque_limit"});
  } else {
    json_check_keys(spec, path, {"type", "outputs", "reduce", "W1", "W2", "factor", "torque_limit"});
  }
  json_number(spec, "torque_limit", path, 20.0, 1e-9);
  if (mech.num_joints() != 1)
    json_error(path + ".type", "the robust designs are for one actuated joint; \"" + mech.name + "\" has " +
                                   std::to_string(mech.num_joints()));
  d.outputs = output_labels(spec, path);
  d.plant = torque_to_outputs(*ctx.model, mech, d.outputs, 0, path + ".outputs");
  const int p = static_cast<int>(d.outputs.size());
  const auto start = std::chrono::steady_clock::now();

  d.design_plant = d.plant;
  if (const json* r = json_member(spec, "reduce")) {
    const std::string rp = path + ".reduce";
    json_check_keys(*r, rp, {"order", "alpha"});
    const long order = json_integer(*r, "order", rp, -1, 1, num_states(d.plant));
    const double alpha = json_number(*r, "alpha", rp, 0.0, -1e6, 0.0);
    try {
      const HankelReduction h = hankel_norm_reduction(d.plant, static_cast<int>(order), alpha);
      d.design_plant = h.reduced;
      d.hankel_sigma = h.sigma;
      d.unstable_states = h.unstable;
      d.reduction_lower = h.lower_bound;
      d.reduction_upper = h.upper_bound;
    } catch (const std::invalid_argument& e) {
      json_error(rp + ".order", e.what());
    } catch (const std::runtime_error& e) {
      design_failed(rp, e);
    }
  }

  try {
    if (d.type == "hinf_mixed") {
      MixedSensitivityWeights w;
      w.Ws = weight(spec, "Ws", path, p, {0.025, 0.125}, {1, 0.05});  // eq. 5-31
      w.WT = weight(spec, "WT", path, p, {2, 2}, {1, 100});          // eq. 5-32
      w.Wu = weight(spec, "Wu", path, 1, {1e-3, 1e-4}, {1, 1});      // eq. 5-33, on the one torque
      HinfOptions o;
      o.gamma_start = json_number(spec, "gamma_start", path, 10.0, 1e-6, 1e12);
      o.gamma_max = json_number(spec, "gamma_max", path, 1e8, o.gamma_start, 1e15);
      o.gamma_tol = json_number(spec, "gamma_tol", path, 1e-3, 1e-6, 0.5);  // SB10AD scans γ in steps of GTOL
      const double factor = json_number(spec, "gamma_factor", path, 1.0, 1.0, 100.0);
      MixedSensitivity ms = mixed_sensitivity(d.design_plant, w, o);
      d.gamma_optimal = ms.synthesis.gamma;
      if (factor > 1) {  // the central controller at factor·γ_opt: better conditioned
        o.fixed_gamma = true;
        o.gamma_start = factor * ms.synthesis.gamma;
        o.gamma_max = std::max(o.gamma_max, o.gamma_start);
        ms.synthesis = hinf_synthesis(ms.plant, p, 1, o);
      }
      d.generalized_plant = ms.plant;
      d.controller = ms.synthesis.controller;
      d.gamma = ms.synthesis.gamma;
    } else {
      // Default: near-integral action, rolled off at 100 rad/s (robustly stable sampled at
      // 1 kHz over E, ρ ± 20 %; hardware/robust_design.h).
      const StateSpace W1 = weight(spec, "W1", path, 1, {10000, 10000}, {1, 100.001, 0.1});
      const StateSpace W2 = weight(spec, "W2", path, p, {1}, {1});
      const double factor = json_number(spec, "factor", path, 1.1, 1.0, 100.0);
      const LoopShaping ls = loop_shaping(d.design_plant, W1, W2, factor);
      d.controller = ls.controller;
      d.gamma = ls.gamma;
      d.margin = ls.margin;
    }
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    if (what.rfind(path, 0) == 0) throw;
    design_failed(path, e);
  } catch (const std::runtime_error& e) {
    design_failed(path, e);
  }
  d.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  d.controller_discrete = c2d_tustin(d.controller, ctx.Ts);
  // The sampled loop on the FULL plant (ZOH at Ts) must be stable, or the design is refused.
  const StateSpace Gd = c2d_zoh(d.plant, ctx.Ts);
  if (!is_stable(feedback(Gd, d.controller_discrete)))
    json_error(path, "the controller does not stabilize the full-order plant sampled at Ts = " +
                         json_number_text(ctx.Ts) + " s");
  return d;
}

std::shared_ptr<Controller> robust_controller(const RobustDesign& d, const json& spec, const DesignContext& ctx,
                                              const std::string& path) {
  const Mechanism& mech = *ctx.mechanism;
  const LinearModel& lm = *ctx.model;
  const int nq = mech.num_joints();
  LtiControllerConfig c;
  c.name = d.type;
  c.K = d.controller_discrete;
  // References: a joint angle follows the scenario's reference; any other output its
  // static value there, x_e + N_x (q_ref − q_e) from the linear model's steady state
  // (control/steady_state_target.h: at rest with the joint angles at the reference).
  const Eigen::Index ne = static_cast<Eigen::Index>(d.outputs.size());
  const int first_q = mech.num_free() * 2 + nq;  // [u̇…, q̇…, u…, q…]
  Eigen::MatrixXd Cr = Eigen::MatrixXd::Zero(nq, lm.F.rows());
  for (int j = 0; j < nq; ++j) Cr(j, first_q + j) = 1;
  SteadyStateTarget ss;
  try {
    ss = steady_state_target(lm.F, lm.G.leftCols(nq), Cr, false);
  } catch (const std::exception& e) {
    json_error(path + ".outputs", std::string("no static reference for the elastic outputs: ") + e.what());
  }
  const Eigen::VectorXd q_e = lm.equilibrium.x.tail(nq);
  c.reference_map = Eigen::MatrixXd::Zero(ne, nq);
  c.setpoint = Eigen::VectorXd::Zero(ne);
  for (Eigen::Index i = 0; i < ne; ++i) {
    const std::string& label = d.outputs[static_cast<std::size_t>(i)];
    const int state = mech.state_index(label);
    const int where = measurement_of(ctx, state);
    if (where < 0)
      json_error(path + ".outputs[" + std::to_string(i) + "]",
                 "\"" + label + "\" is not among the rig's sensors (add it to \"sensors\")");
    c.measurement.push_back(where);
    if (state >= first_q) {
      c.reference_map(i, state - first_q) = 1;
    } else {
      c.reference_map.row(i) = ss.Nx.row(state);
      c.setpoint(i) = lm.equilibrium.x(state) - ss.Nx.row(state).dot(q_e);
    }
    c.input_labels.push_back(label);
  }
  c.u0 = lm.equilibrium.torque.head(1);
  const double limit = json_number(spec, "torque_limit", path, 20.0, 1e-9);
  c.u_min = Eigen::VectorXd::Constant(1, -limit);
  c.u_max = Eigen::VectorXd::Constant(1, limit);
  return std::make_shared<LtiController>(std::move(c));
}

}  // namespace flexlab
