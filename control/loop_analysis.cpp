#include "control/loop_analysis.h"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "control/eigenvalues.h"
#include "control/interconnect.h"

namespace flexlab {

namespace {

[[noreturn]] void bad(const std::string& what) { throw std::invalid_argument("analyse_loop: " + what); }

// The point between grid points i and i+1 where f (linear in log ω between them)
// crosses f_star: its ω.
double crossing(const Eigen::VectorXd& omega, Eigen::Index i, double f0, double f1, double f_star) {
  const double s = (f_star - f0) / (f1 - f0);
  return std::exp(std::log(omega[i]) + s * (std::log(omega[i + 1]) - std::log(omega[i])));
}

}  // namespace

LoopAnalysis analyse_loop(const StateSpace& plant, const StateSpace& law, const Eigen::VectorXd& omegas) {
  validate(plant, "analyse_loop", "plant");
  validate(law, "analyse_loop", "law");
  if (!(plant.Ts > 0)) bad("plant: expected a discrete system (Ts > 0)");
  if (std::abs(law.Ts - plant.Ts) > 1e-12 * plant.Ts) bad("law: Ts differs from the plant's");
  if (plant.B.cols() != 1) bad("plant: expected one input, has " + std::to_string(plant.B.cols()));
  if (plant.D.cwiseAbs().maxCoeff() != 0) bad("plant: expected D = 0 (a zero-order-hold plant)");
  if (law.B.cols() != plant.C.rows() || law.D.cols() != plant.C.rows())
    bad("law: expected " + std::to_string(plant.C.rows()) + " inputs (the plant's outputs)");
  if (law.C.rows() != 1 || law.D.rows() != 1) bad("law: expected one output (the plant's input)");
  const double nyquist = std::numbers::pi / plant.Ts;
  for (Eigen::Index k = 0; k < omegas.size(); ++k) {
    if (!(omegas[k] > 0 && omegas[k] < nyquist) || (k > 0 && !(omegas[k] > omegas[k - 1])))
      bad("omegas[" + std::to_string(k) + "]: expected increasing values in (0, pi/Ts)");
  }

  LoopAnalysis out;
  const Eigen::Index n = plant.A.rows(), nk = law.A.rows();
  Eigen::MatrixXd Acl(n + nk, n + nk);
  Acl.topLeftCorner(n, n) = plant.A + plant.B * law.D * plant.C;
  Acl.topRightCorner(n, nk) = plant.B * law.C;
  Acl.bottomLeftCorner(nk, n) = law.B * plant.C;
  Acl.bottomRightCorner(nk, nk) = law.A;
  out.poles = eigenvalues(Acl);
  for (Eigen::Index i = 0; i < out.poles.size(); ++i) out.unstable += std::abs(out.poles[i]) > 1 + 1e-9;

  StateSpace L = series(plant, law);  // u_in → y → K(y)
  L.C = -L.C;
  L.D = -L.D;
  out.loop = bode(L, 0, 0, omegas);
  const Eigen::VectorXd& w = out.loop.omega;
  const Eigen::VectorXd& mag = out.loop.magnitude_db;
  const Eigen::VectorXd& ph = out.loop.phase_deg;
  for (Eigen::Index i = 0; i + 1 < w.size(); ++i) {
    // |L| through 0 dB
    if (std::isfinite(mag[i]) && std::isfinite(mag[i + 1]) && (mag[i] > 0) != (mag[i + 1] > 0)) {
      const double wc = crossing(w, i, mag[i], mag[i + 1], 0.0);
      const double s = (0.0 - mag[i]) / (mag[i + 1] - mag[i]);
      double phase = ph[i] + s * (ph[i + 1] - ph[i]);
      phase = std::remainder(phase, 360.0);  // (−180, 180]
      if (phase <= -180) phase += 360;
      const double pm = 180 + phase;
      if (pm < out.phase_margin_deg) {
        out.phase_margin_deg = pm;
        out.gain_crossover = wc;
      }
    }
    // arg L through −180° + 360° k
    const double k0 = std::floor((ph[i] + 180) / 360), k1 = std::floor((ph[i + 1] + 180) / 360);
    if (k0 != k1) {
      const double target = -180 + 360 * std::max(k0, k1);
      const double s = (target - ph[i]) / (ph[i + 1] - ph[i]);
      const double m = mag[i] + s * (mag[i + 1] - mag[i]);
      if (std::isfinite(m) && -m < out.gain_margin_db) {
        out.gain_margin_db = -m;
        out.phase_crossover = crossing(w, i, ph[i], ph[i + 1], target);
      }
    }
  }
  return out;
}

}  // namespace flexlab
