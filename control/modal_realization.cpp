#include "control/modal_realization.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "control/balance.h"

namespace flexlab {
namespace {

[[noreturn]] void fail(const std::string& what) {
  throw std::invalid_argument("modal_realization: " + what);
}

struct KeptMode {
  std::complex<double> pole;
  Eigen::MatrixXd cols;  // n × k (k = 1 real, 2 a pair), balanced coordinates
  Eigen::MatrixXd rows;  // k × n
};

}  // namespace

ModalRealization modal_realization(const StateSpace& sys, double tol) {
  validate(sys, "modal_realization");
  if (sys.Ts != 0) fail("sys is discrete (Ts = " + std::to_string(sys.Ts) + "); expected a continuous system");
  if (!(tol > 0 && tol < 1)) fail("tol = " + std::to_string(tol) + ": expected 0 < tol < 1");
  const Eigen::Index n = sys.A.rows();
  const Eigen::VectorXd d = balancing_scaling(sys.A);
  const Eigen::MatrixXd Ab = d.cwiseInverse().asDiagonal() * sys.A * d.asDiagonal();
  const Eigen::MatrixXd Bb = d.cwiseInverse().asDiagonal() * sys.B;
  const Eigen::MatrixXd Cb = sys.C * d.asDiagonal();
  Eigen::EigenSolver<Eigen::MatrixXd> es(Ab, true);
  if (es.info() != Eigen::Success) fail("the eigenvalue iteration did not converge");
  const Eigen::MatrixXcd V = es.eigenvectors();  // unit columns
  Eigen::PartialPivLU<Eigen::MatrixXcd> lu(V);
  const Eigen::MatrixXcd W = lu.inverse();        // rows: left eigenvectors, W V = I
  const double cond = W.rowwise().norm().maxCoeff();
  if (!W.allFinite() || cond > 1e10) {
    fail("A's eigenvectors are (nearly) dependent (condition ~" + std::to_string(cond) +
         "): a defective A, e.g. a free rigid coordinate, has no modal form");
  }
  const double nb = Bb.norm(), nc = Cb.norm();
  ModalRealization out;
  std::vector<KeptMode> kept;
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::complex<double> lam = es.eigenvalues()[i];
    if (lam.imag() < 0) continue;  // the conjugate of a pair taken at its Im > 0 member
    const Eigen::VectorXcd v = V.col(i);
    const Eigen::RowVectorXcd w = W.row(i);
    const double reach = nb > 0 ? (w * Bb.cast<std::complex<double>>()).norm() / (w.norm() * nb) : 0.0;
    const double seen = nc > 0 ? (Cb.cast<std::complex<double>>() * v).norm() / (v.norm() * nc) : 0.0;
    if (!(reach > tol && seen > tol)) {
      ++out.dropped;
      continue;
    }
    KeptMode k;
    k.pole = lam;
    if (lam.imag() == 0) {  // a real eigenvalue (EigenSolver: a 1×1 Schur block)
      k.cols = v.real();
      k.rows = w.real();
    } else {  // x = a z1 + b z2 with z1 = 2 Re(w x), z2 = −2 Im(w x)
      k.cols.resize(n, 2);
      k.cols << v.real(), v.imag();
      k.rows.resize(2, n);
      k.rows << 2.0 * w.real(), -2.0 * w.imag();
    }
    const double s = (k.rows * Bb).norm();  // > 0: the mode is reached
    k.rows /= s;
    k.cols *= s;
    kept.push_back(std::move(k));
  }
  std::stable_sort(kept.begin(), kept.end(),
                   [](const KeptMode& a, const KeptMode& b) { return std::abs(a.pole) < std::abs(b.pole); });
  Eigen::Index r = 0;
  for (const KeptMode& k : kept) r += k.cols.cols();
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(r, r), Tb(n, r), Tib(r, n);
  Eigen::Index at = 0;
  for (const KeptMode& k : kept) {
    const double sg = k.pole.real(), om = k.pole.imag();
    if (k.cols.cols() == 1) {
      A(at, at) = sg;
    } else {
      A.block(at, at, 2, 2) << sg, om, -om, sg;
    }
    Tb.middleCols(at, k.cols.cols()) = k.cols;
    Tib.middleRows(at, k.cols.cols()) = k.rows;
    at += k.cols.cols();
    out.poles.push_back(k.pole);
  }
  out.T = d.asDiagonal() * Tb;
  out.T_inv = Tib * d.cwiseInverse().asDiagonal();
  out.sys = StateSpace{A, Tib * Bb, Cb * Tb, sys.D, 0.0};
  return out;
}

}  // namespace flexlab
