// PidController: a discrete PID law for ONE actuator, with a filtered derivative,
// output limits and anti-windup (Åström & Hägglund, "Advanced PID Control", ch. 3).
//
//   e = r − y_m,  y_m = y[measurement_index],  r = reference[reference_index]
//   v = u_bias + P + I + D,   u = clamp(v, u_min, u_max)
//   P = kp·e
//   I: dI/dt = ki·e  (+ (u − v)/Tt, back-calculation)
//   D: Tf·dD/dt + D = kd·dx/dt,  x = −y_m (derivative on the measurement, default:
//      no kick on reference steps) or x = e;  Tf = Td/N = kd/(kp·N), or tf if given.
// Sampling at the ACTUAL period h = t_k − t_{k−1} (t from update()):
//   I_k = I_{k−1} + ki·h·e_{k−1} + (1 − e^{−h/Tt})(u_{k−1} − v_{k−1})
//         (the previous error held over the period; the tracking term integrated
//         exactly, so it is stable for any h/Tt)
//   D_k = a·D_{k−1} + b·(x_k − x_{k−1}) with
//         backward Euler  a = Tf/(Tf + h),        b = kd/(Tf + h)
//         Tustin          a = (2Tf − h)/(2Tf + h), b = 2kd/(2Tf + h)
//   (both give D_k → kd·ẋ for a ramp; Tustin tracks e^{−h/Tf} to O((h/Tf)³) per step
//   but rings (a < 0) when h > 2Tf; backward Euler never rings).
// The first update after reset() only initialises x_{k−1} (D = 0, no integration).
// Measurement filters (loop shaping of a flexible plant): y_m may pass through a cascade
// of second-order sections (control/second_order_section.h: low-pass, notch) designed
// for the period Ts, one step per update, before e, P, I and D are formed; unit DC gain,
// so the steady state is unchanged. They start (reset) at the steady state of the first
// measurement, and set_params() restarts new filters at the last filtered value.
// Anti-windup: back_calculation (tracking time Tt = tt, default √(Ti·Td) with
// Ti = kp/ki, Td = kd/kp, or Ti when Td = 0), or conditional_integration (the ki·e
// increment is skipped while the output is saturated and e drives it further in).
// Either way I stays bounded while saturated and the output leaves saturation
// promptly once e changes sign.
// set_params() is bumpless: I is re-initialised so that v (hence u) is continuous at
// the change: I ← I + (P_old − P_new) + (D_old − D_new) + (u_bias_old − u_bias_new),
// with D rescaled by kd_new/kd_old (D = 0 if kd_old = 0). With ki = 0 the I term is
// then held constant (a manual reset) until reset().
// Units: y and r in the measurement's units (rad for angles), u in N·m, kp in N·m per
// unit, ki in N·m/(unit·s), kd in N·m·s/unit, t, tf, tt in s.
#pragma once

#include <Eigen/Dense>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "control/controller.h"
#include "control/second_order_section.h"

namespace flexlab {

enum class PidDerivativeOn { measurement, error };
enum class PidDiscretization { backward_euler, tustin };
enum class PidAntiWindup { back_calculation, conditional_integration };

/// A measurement filter section: low_pass (ω, ζ) or notch (ω, ζ, depth).
struct PidFilter {
  enum class Kind { low_pass, notch };
  Kind kind = Kind::low_pass;
  double omega = 0;  // cutoff / notch frequency [rad/s], > 0, below π/Ts
  double zeta = 0;   // damping of the section's poles, > 0
  double depth = 0;  // notch: gain at ω, in [0, 1]
  bool operator==(const PidFilter&) const = default;
};

struct PidParams {
  double kp = 0;      // proportional gain [N·m/unit], ≥ 0
  double ki = 0;      // integral gain [N·m/(unit·s)], ≥ 0
  double kd = 0;      // derivative gain [N·m·s/unit], ≥ 0
  double n = 10;      // derivative filter divisor: Tf = Td/N (when tf = 0), > 0
  double tf = 0;      // derivative filter time constant [s], ≥ 0; 0: Td/N
  double tt = 0;      // back-calculation tracking time [s], ≥ 0; 0: default (above)
  double u_bias = 0;  // output offset [N·m], e.g. the equilibrium torque
  double u_min = std::numeric_limits<double>::lowest();  // [N·m]; default: no limit
  double u_max = std::numeric_limits<double>::max();     // [N·m]; default: no limit
  PidDerivativeOn derivative_on = PidDerivativeOn::measurement;
  PidDiscretization discretization = PidDiscretization::backward_euler;
  PidAntiWindup anti_windup = PidAntiWindup::back_calculation;
  int measurement_index = 0;  // y_m = y[measurement_index], ≥ 0
  int reference_index = 0;    // r = reference[reference_index], ≥ 0
  std::vector<PidFilter> filters;  // on y_m, in order; at most kMaxFilters
  double Ts = 0;                   // the filters' period [s]; > 0 when filters are given
  static constexpr int kMaxFilters = 8;

  /// Throws std::invalid_argument naming the field, e.g. "pid.kp: must be finite",
  /// "pid.ki: must be >= 0, is -1", "pid.u_min: must be < u_max", "pid.n: must be > 0".
  /// Every field must be finite. kd > 0 with kp = 0 needs tf > 0 (Td undefined);
  /// ki > 0 with kp = 0 and back-calculation needs tt > 0 (Ti = 0). Filters need Ts > 0,
  /// each ω below π/Ts ("pid.filters[1].omega: …").
  void validate() const;
  /// Tf [s] of the derivative filter (0 when kd = 0).
  double filter_time() const;
  /// Tt [s] of the back-calculation (0 when ki = 0 and tt = 0: no tracking).
  double tracking_time() const;
};

class PidController final : public Controller {
 public:
  /// Validates params (as PidParams::validate) and resets at t0 = 0.
  explicit PidController(const PidParams& params);

  std::string name() const override { return "pid"; }
  int num_actuators() const override { return 1; }
  /// Clears I, D and the previous sample; the next update() initialises the filter.
  void reset(double t0) override;
  /// Taking over a running loop (bumpless, Åström & Hägglund §3.5): reset(t), and the
  /// first update() sets I so that its output is u_prev[0] (clamped to the limits):
  /// I = u_prev − u_bias − P − D (D = 0 then). Integration goes on from there.
  void take_over(double t, const Eigen::VectorXd& u_prev, const Eigen::VectorXd& x_hat_prev) override;
  /// u (1 entry) from y[measurement_index] and reference[reference_index] (an empty
  /// reference means r = 0). Throws std::invalid_argument (state unchanged) if an index
  /// is out of range, a value is not finite, or t is before the previous update / t0.
  /// No heap allocation (the returned vector is a member).
  const Eigen::VectorXd& update(double t, const Eigen::VectorXd& y,
                                const Eigen::VectorXd& reference) override;
  /// The same law on scalars: returns u [N·m]; allocates nothing.
  double step(double t, double y_m, double r);

  /// "e", "p_term", "i_term", "d_term", "u_unsat", "saturated" (1 or 0).
  std::vector<std::string> signal_labels() const override;
  const Eigen::VectorXd& signals() const override;

  /// Validates first; on error throws and keeps the old params and state (strong
  /// guarantee). Otherwise bumpless (see above): the next output continues from the
  /// last one instead of jumping by (kp_new − kp_old)·e.
  void set_params(const PidParams& params);
  const PidParams& params() const { return p_; }
  /// The unsaturated law at a constant period Ts (r held, so x = −y_m either way):
  /// state [I, D, −y_f of the last period] after the filters' states (y_f: the filtered
  /// measurement); see the .cpp for the matrices.
  std::optional<StateSpace> linear_law(double Ts, int num_measurements) const override;

  double error() const { return e_; }            // last e
  double p_term() const { return kp_e_; }        // last P [N·m]
  double i_term() const { return i_; }           // I [N·m]
  double d_term() const { return d_; }           // last D [N·m]
  double output_unsaturated() const { return v_; }  // last v [N·m]
  double output() const { return u_; }           // last u [N·m]
  bool saturated() const { return v_ != u_; }

 private:
  PidParams p_;
  double tf_ = 0, tt_ = 0;  // derived from p_
  std::pair<double, double> derivative_step(double h) const;  // (a, b) of the filtered derivative
  void build_filters(double y_start);                          // sections_ from p_.filters
  double filter(double y_m);                                   // y_f: y_m through sections_
  std::vector<SecondOrderSection> sections_;
  bool first_ = true;
  double seed_ = std::numeric_limits<double>::quiet_NaN();  // take_over()'s u_prev: the first output
  double t_prev_ = 0;
  double y_prev_ = 0;  // previous measurement (the previous error is e_)
  double e_ = 0, kp_e_ = 0, i_ = 0, d_ = 0, v_ = 0, u_ = 0;
  Eigen::VectorXd command_ = Eigen::VectorXd::Zero(1);          // update()'s u
  mutable Eigen::VectorXd signals_ = Eigen::VectorXd::Zero(6);  // signals()'s values
};

}  // namespace flexlab
