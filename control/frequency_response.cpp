#include "control/frequency_response.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <complex>
#include <cstddef>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "control/balance.h"
#include "control/matrix_checks.h"

// SLICOT 5.0, Fortran calling convention (see control/riccati.cpp): arguments by
// pointer, column-major arrays, COMPLEX*16 = std::complex<double>, hidden CHARACTER
// lengths appended.
extern "C" {
void tb05ad_(const char* baleig, const char* inita, const int* n, const int* m, const int* p,
             const std::complex<double>* freq, double* a, const int* lda, double* b,
             const int* ldb, double* c, const int* ldc, double* rcond, std::complex<double>* g,
             const int* ldg, double* evre, double* evim, std::complex<double>* hinvb,
             const int* ldhinv, int* iwork, double* dwork, const int* ldwork,
             std::complex<double>* zwork, const int* lzwork, int* info, std::size_t baleig_len,
             std::size_t inita_len);
}

namespace flexlab {

namespace {

using Eigen::Index;
using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr Index kMaxStates = 4000;
constexpr double kMaxEntries = 1e8;

std::string omega_name(bool single, Index k) {
  return single ? std::string("omega") : "omegas[" + std::to_string(k) + "]";
}

std::vector<MatrixXcd> response(const char* where, const StateSpace& sys, const VectorXd& omegas,
                                bool single) {
  validate(sys, where);
  const Index n = num_states(sys), m = num_inputs(sys), p = num_outputs(sys);
  for (Index k = 0; k < omegas.size(); ++k)
    if (!std::isfinite(omegas(k)))
      fail_argument(where, omega_name(single, k) + " must be finite, is " + num(omegas(k)));
  if (n > kMaxStates)
    fail_argument(where, "sys has " + std::to_string(n) + " states, more than the limit of " +
                    std::to_string(kMaxStates));
  if (static_cast<double>(omegas.size()) * double(m) * double(p) > kMaxEntries)
    fail_argument(where, "omegas: " + std::to_string(omegas.size()) + " frequencies x " +
                    std::to_string(p) + " outputs x " + std::to_string(m) +
                    " inputs exceed the limit of " + num(kMaxEntries) + " stored values");

  std::vector<MatrixXcd> out(static_cast<std::size_t>(omegas.size()));
  if (n == 0) {
    for (auto& G : out) G = sys.D.cast<std::complex<double>>();
    return out;
  }
  // Exact power-of-two balancing first (no permutations): Ã = S⁻¹AS, B̃ = S⁻¹B, C̃ = CS.
  const Eigen::VectorXd s = balancing_scaling(sys.A);
  MatrixXd a = s.cwiseInverse().asDiagonal() * sys.A * s.asDiagonal();
  MatrixXd b = s.cwiseInverse().asDiagonal() * sys.B;
  MatrixXd c = sys.C * s.asDiagonal();
  const int ni = static_cast<int>(n), mi = static_cast<int>(m), pi = static_cast<int>(p);
  const int lda = ni, ldb = ni, ldc = pi, ldg = pi, ldhinv = ni;
  const int ldwork = std::max({2 * ni, ni + std::max({ni, mi - 1, pi - 1}),
                               ni - 1 + 64 * std::max({ni, mi, pi})});
  const int lzwork = ni * (ni + 2);
  std::vector<int> iwork(static_cast<std::size_t>(n));
  std::vector<double> dwork(static_cast<std::size_t>(ldwork));
  std::vector<std::complex<double>> zwork(static_cast<std::size_t>(lzwork));
  std::vector<double> evre(static_cast<std::size_t>(n)), evim(static_cast<std::size_t>(n));
  MatrixXcd g(p, m), hinvb(n, m);
  const MatrixXcd D = sys.D.cast<std::complex<double>>();
  for (Index k = 0; k < omegas.size(); ++k) {
    const double w = omegas(k);
    const std::complex<double> freq =
        is_discrete(sys) ? std::polar(1.0, w * sys.Ts) : std::complex<double>(0.0, w);
    // BALEIG = 'C': no balancing by TB05AD (done above), condition estimate of
    // freq·I − A; INITA = 'G' on the first call (Hessenberg reduction, A, B, C
    // overwritten), 'H' afterwards (reuse it).
    const char* inita = k == 0 ? "G" : "H";
    double rcond = 0;
    int info = 0;
    tb05ad_("C", inita, &ni, &mi, &pi, &freq, a.data(), &lda, b.data(), &ldb, c.data(), &ldc,
            &rcond, g.data(), &ldg, evre.data(), evim.data(), hinvb.data(), &ldhinv,
            iwork.data(), dwork.data(), &ldwork, zwork.data(), &lzwork, &info, 1, 1);
    if (info == 2) {
      const std::string at = is_discrete(sys) ? "z = e^{j omega Ts}" : "s = j omega";
      fail_argument(where, omega_name(single, k) + " = " + num(w, 6) + " rad/s: " + at +
                      " is (numerically) a pole of sys (reciprocal condition of freq I - A " +
                      num(rcond) + "): the frequency response is infinite there");
    }
    if (info != 0)
      throw std::runtime_error(std::string(where) + ": SLICOT TB05AD INFO=" +
                               std::to_string(info) + " (internal error of the flexlab wrapper)");
    out[static_cast<std::size_t>(k)] = g + D;
  }
  return out;
}

}  // namespace

MatrixXcd frequency_response(const StateSpace& sys, double omega) {
  return response("frequency_response", sys, VectorXd::Constant(1, omega), true).front();
}

std::vector<MatrixXcd> frequency_response(const StateSpace& sys, const VectorXd& omegas) {
  return response("frequency_response", sys, omegas, false);
}

Bode bode(const StateSpace& sys, int output, int input, const VectorXd& omegas) {
  const char* where = "bode";
  validate(sys, where);
  if (output < 0 || output >= num_outputs(sys))
    fail_argument(where, "output = " + std::to_string(output) + " is out of range (sys has " +
                    std::to_string(num_outputs(sys)) + " outputs, 0-based)");
  if (input < 0 || input >= num_inputs(sys))
    fail_argument(where, "input = " + std::to_string(input) + " is out of range (sys has " +
                    std::to_string(num_inputs(sys)) + " inputs, 0-based)");
  if (omegas.size() == 0) fail_argument(where, "omegas is empty");
  for (Index k = 0; k < omegas.size(); ++k) {
    if (!(std::isfinite(omegas(k)) && omegas(k) > 0))
      fail_argument(where, "omegas[" + std::to_string(k) + "] must be finite and > 0 rad/s, is " +
                      num(omegas(k)));
    if (k > 0 && !(omegas(k) > omegas(k - 1)))
      fail_argument(where, "omegas must be strictly increasing (omegas[" + std::to_string(k) + "] = " +
                      num(omegas(k), 6) + " after " + num(omegas(k - 1), 6) + ")");
  }
  const StateSpace siso{sys.A, sys.B.col(input), sys.C.row(output),
                        sys.D.block(output, input, 1, 1), sys.Ts};
  const std::vector<MatrixXcd> G = response(where, siso, omegas, false);
  Bode b;
  b.omega = omegas;
  b.magnitude_db.resize(omegas.size());
  b.phase_deg.resize(omegas.size());
  constexpr double deg = 180.0 / std::numbers::pi;
  // The phase at w1 continued from ph0 (unwrapped, at w0 < w1): the nearest branch when
  // it changes by less than 90°, else the interval is bisected (in log ω) until every
  // piece does — a pole or zero pair of ζ ≈ 1e-5 turns the phase by ±180° within
  // ~2ζω, which the grid steps over; which way it turns (a pole pair −180°, a
  // minimum-phase zero pair +180°, a non-minimum-phase one −180°) shows only inside.
  // At most 60 halvings (where G is infinite or zero, the nearest branch).
  const std::function<double(double, double, double, std::complex<double>, int)> continue_phase =
      [&](double w0, double ph0, double w1, std::complex<double> g1, int depth) -> double {
    double d = std::arg(g1) * deg - ph0;
    d -= 360.0 * std::round(d / 360.0);
    if (std::abs(d) < 90.0 || depth >= 60 || g1 == 0.0) return ph0 + d;
    const double wm = std::sqrt(w0 * w1);
    if (!(wm > w0 && wm < w1)) return ph0 + d;
    std::complex<double> gm;
    try {
      gm = response(where, siso, VectorXd::Constant(1, wm), true).front()(0, 0);
    } catch (const std::invalid_argument&) {  // wm is (numerically) a pole
      return ph0 + d;
    }
    const double phm = continue_phase(w0, ph0, wm, gm, depth + 1);
    return continue_phase(wm, phm, w1, g1, depth + 1);
  };
  for (Index k = 0; k < omegas.size(); ++k) {
    const std::complex<double> z = G[static_cast<std::size_t>(k)](0, 0);
    b.magnitude_db(k) = 20.0 * std::log10(std::abs(z));
    b.phase_deg(k) = k == 0 ? std::arg(z) * deg  // (−180, 180]
                            : continue_phase(omegas(k - 1), b.phase_deg(k - 1), omegas(k), z, 0);
  }
  return b;
}

VectorXd logspace(double lo_exp, double hi_exp, int n) {
  const char* where = "logspace";
  if (!std::isfinite(lo_exp)) fail_argument(where, "lo_exp must be finite, is " + num(lo_exp));
  if (!std::isfinite(hi_exp)) fail_argument(where, "hi_exp must be finite, is " + num(hi_exp));
  if (n < 1 || n > 10000000)
    fail_argument(where, "n must be in 1 ... 1e7, is " + std::to_string(n));
  VectorXd w(n);
  for (int i = 0; i < n; ++i) {
    const double e = n == 1 ? lo_exp : lo_exp + (hi_exp - lo_exp) * double(i) / double(n - 1);
    w(i) = std::pow(10.0, e);
  }
  if (n > 1) w(n - 1) = std::pow(10.0, hi_exp);
  return w;
}

Eigen::VectorXd with_resonances(const Eigen::VectorXd& omegas, const std::vector<const StateSpace*>& systems,
                                double zeta_max) {
  std::vector<double> w(omegas.data(), omegas.data() + omegas.size());
  if (!w.empty()) {
    const double lo = w.front(), hi = w.back();
    for (const StateSpace* sys : systems)
      for (const auto& p : poles(*sys)) {
        const double wn = std::abs(p);
        if (p.imag() > 0 && wn > 0 && -p.real() / wn < zeta_max && p.imag() >= lo && p.imag() <= hi) w.push_back(p.imag());
      }
  }
  std::sort(w.begin(), w.end());
  w.erase(std::unique(w.begin(), w.end(), [](double a, double b) { return std::abs(a - b) <= 1e-12 * b; }), w.end());
  return Eigen::Map<Eigen::VectorXd>(w.data(), static_cast<Eigen::Index>(w.size()));
}

}  // namespace flexlab
