#include "control/robust/dscale_fit.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "control/frequency_response.h"
#include "control/matrix_checks.h"

// SLICOT 5.0, Fortran calling convention (see control/riccati.cpp): arguments by
// pointer, column-major arrays, COMPLEX*16 = std::complex<double>. SB10YD has no
// CHARACTER arguments, hence no hidden lengths.
extern "C" {
void sb10yd_(const int* discfl, const int* flag, const int* lendat, const double* rfrdat,
             const double* ifrdat, const double* omega, int* n, double* a, const int* lda,
             double* b, double* c, double* d, const double* tol, int* iwork, double* dwork,
             const int* ldwork, std::complex<double>* zwork, const int* lzwork, int* info);
}

namespace flexlab {

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr int kMaxOrder = 20;
// SB10YD resamples the data on a fixed 2048-point grid of the unit circle, so more
// points add nothing; the least-squares matrix is 2·points × (2·order + 1) doubles plus
// points·(2·order + 3) complex (~70 MB at the limit and order 20).
constexpr Index kMaxPoints = 100000;

std::string info_meaning(int info) {
  switch (info) {
    case 1: return "the discrete -> continuous (bilinear) transformation of the fit failed";
    case 2: return "the poles of the fit could not be computed (eigenvalues of A)";
    case 3:
      return "the inverse of the fit does not exist: its D is (close to) zero, so its zeros "
             "cannot be found (the data look strictly proper; a D-scale must not roll off)";
    case 4: return "the zeros of the fit could not be computed (eigenvalues of the inverse)";
    case 5:
      return "the state-space realization of the reflected (stable, minimum-phase) transfer "
             "function failed";
    case 6: return "the continuous -> discrete transformation failed";
    default: return "illegal argument " + std::to_string(-info) + " (internal error of the wrapper)";
  }
}

void check_data(const char* where, const VectorXd& omega, const VectorXd& d, int order) {
  if (order < 0 || order > kMaxOrder)
    fail_argument(where, "order: " + std::to_string(order) + " is out of range 0 … " +
                             std::to_string(kMaxOrder));
  if (d.size() != omega.size())
    fail_argument(where, "d: has " + std::to_string(d.size()) + " entries, omega has " +
                             std::to_string(omega.size()) + " (one magnitude per frequency)");
  const Index need = 2 * static_cast<Index>(order) + 2;
  if (omega.size() < need)
    fail_argument(where, "omega: " + std::to_string(omega.size()) + " points, order " +
                             std::to_string(order) + " needs at least " + std::to_string(need));
  if (omega.size() > kMaxPoints)
    fail_argument(where, "omega: " + std::to_string(omega.size()) + " points, more than the limit of " +
                             std::to_string(kMaxPoints));
  for (Index k = 0; k < omega.size(); ++k) {
    if (!std::isfinite(omega(k)) || !(omega(k) > 0))
      fail_argument(where, "omega[" + std::to_string(k) + "]: " + num(omega(k), 6) +
                               " must be finite and > 0");
    if (k > 0 && !(omega(k) > omega(k - 1)))
      fail_argument(where, "omega[" + std::to_string(k) + "]: " + num(omega(k), 6) +
                               " must be greater than omega[" + std::to_string(k - 1) +
                               "] = " + num(omega(k - 1), 6) + " (strictly increasing)");
  }
  for (Index k = 0; k < d.size(); ++k)
    if (!std::isfinite(d(k)) || !(d(k) > 0))
      fail_argument(where, "d[" + std::to_string(k) + "]: " + num(d(k), 6) +
                               " must be finite and > 0 (a magnitude)");
}

double max_log_error(const StateSpace& sys, const VectorXd& omega, const VectorXd& d) {
  const std::vector<Eigen::MatrixXcd> G = frequency_response(sys, omega);
  double e = 0;
  for (std::size_t k = 0; k < G.size(); ++k)
    e = std::max(e, std::abs(std::log10(std::abs(G[k](0, 0))) -
                             std::log10(d(static_cast<Index>(k)))));
  return e;
}

}  // namespace

DScaleFit fit_dscale(const VectorXd& omega, const VectorXd& d, int order) {
  const char* where = "fit_dscale";
  check_data(where, omega, d, order);

  DScaleFit fit;
  if (order == 0) {
    // The constant minimizing max_k |log10 c − log10 d_k|: the geometric mean of the
    // extremes. (SB10YD's N = 0 branch returns the mean of Re of its minimum-phase
    // complex data, a linear least-squares fit that sits below the magnitudes wherever
    // the reconstructed phase is large.)
    fit.D = static_gain(MatrixXd::Constant(1, 1, std::sqrt(d.minCoeff() * d.maxCoeff())));
    fit.max_log_error = max_log_error(fit.D, omega, d);
    return fit;
  }

  // SB10YD maps ω to the unit circle by θ = 2·atan(ω/α), α = sqrt(ω_1·ω_L + sqrt(ε)).
  // Pre-scaling ω by ω_c = sqrt(ω_1·ω_L) makes α = 1 (to 1e-8) whatever the unit of ω;
  // the fit H(s) of the scaled data is mapped back to D(s) = H(s/ω_c): A, B times ω_c.
  const double wc = std::sqrt(omega(0)) * std::sqrt(omega(omega.size() - 1));
  const VectorXd w = omega / wc;
  const VectorXd zero_imag = VectorXd::Zero(d.size());

  const int lendat = static_cast<int>(omega.size());
  int n = order;
  const int n2 = 2 * n + 1;
  const int hnpts = 2048;
  const int mn = std::min(2 * lendat, n2);
  const int lw1 = 2 * lendat + 4 * hnpts;
  const int lw2 = lendat + 6 * hnpts;
  const int lw3 = 2 * lendat * n2 + std::max(2 * lendat, n2) + std::max(mn + 6 * n + 4, 2 * mn + 1);
  const int lw4 = std::max(n * n + 5 * n, 6 * n + 1 + 1);  // FLAG = 1
  // The documented minimum plus room for DGELSY's blocked QR (it is "prefer larger").
  const int ldwork = std::max({2, lw1, lw2, lw3, lw4}) + 64 * (n2 + 1);
  const int lzwork = lendat * (2 * n + 3);
  const int lda = std::max(1, n);
  const int discfl = 0, flag = 1;  // continuous; stable and minimum phase
  const double tol = 0;            // default rank tolerance 4·L·N·ε
  std::vector<int> iwork(static_cast<std::size_t>(std::max(2, n2)));
  std::vector<double> dwork(static_cast<std::size_t>(ldwork));
  std::vector<std::complex<double>> zwork(static_cast<std::size_t>(lzwork));
  MatrixXd A = MatrixXd::Zero(lda, lda);
  VectorXd B = VectorXd::Zero(lda), C = VectorXd::Zero(lda);
  double Dv = 0;
  int info = 0;
  sb10yd_(&discfl, &flag, &lendat, d.data(), zero_imag.data(), w.data(), &n, A.data(), &lda,
          B.data(), C.data(), &Dv, &tol, iwork.data(), dwork.data(), &ldwork, zwork.data(),
          &lzwork, &info);
  if (info != 0)
    throw std::runtime_error(std::string(where) + ": SLICOT SB10YD INFO=" + std::to_string(info) +
                             ": " + info_meaning(info));
  if (n < 0 || n > order)
    throw std::runtime_error(std::string(where) + ": SLICOT SB10YD returned order " +
                             std::to_string(n) + " for a requested " + std::to_string(order));

  StateSpace D;
  D.A = wc * A.topLeftCorner(n, n);
  D.B = wc * B.head(n);
  D.C = C.head(n).transpose();
  D.D = MatrixXd::Constant(1, 1, Dv);
  // SB10ZP keeps the sign of the least-squares D; the magnitude does not depend on it,
  // and D(∞) > 0 is the natural convention for a scaling.
  if (Dv < 0) {
    D.C = -D.C;
    D.D = -D.D;
  }
  if (!D.A.allFinite() || !D.B.allFinite() || !D.C.allFinite() || !std::isfinite(Dv))
    throw std::runtime_error(std::string(where) + ": SLICOT SB10YD returned a non-finite system");
  fit.D = std::move(D);
  fit.max_log_error = max_log_error(fit.D, omega, d);
  return fit;
}

}  // namespace flexlab
