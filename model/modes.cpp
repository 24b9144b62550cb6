#include "model/modes.h"

#include <algorithm>

namespace flexlab {

std::vector<Mode> modal_analysis(const LinearModel& lm) {
  const int ns = static_cast<int>(lm.F.rows());
  const int n = ns / 2;
  Eigen::EigenSolver<Eigen::MatrixXd> es(lm.F, true);
  std::vector<Mode> modes;
  const double tiny = 1e-9 * std::max(1.0, lm.F.cwiseAbs().maxCoeff());
  // A free rigid coordinate gives a defective double zero eigenvalue, which
  // rounding splits into a pair of size ~sqrt(ε·|F|): anything that small is a
  // rigid (non-oscillatory) mode.
  const double zero = 1e-7 * es.eigenvalues().cwiseAbs().maxCoeff();
  for (int i = 0; i < ns; ++i) {
    const std::complex<double> lam = es.eigenvalues()[i];
    const bool osc = std::abs(lam) > zero && std::abs(lam.imag()) > 1e-9 * std::abs(lam);
    if (osc && lam.imag() < 0) continue;  // keep one of each conjugate pair
    Mode md;
    md.eigenvalue = lam;
    md.frequency = std::abs(lam);
    md.oscillatory = osc;
    md.rigid = std::abs(lam) <= zero;
    md.damping = md.frequency > tiny ? -lam.real() / md.frequency : 0.0;
    const Eigen::VectorXcd v = es.eigenvectors().col(i).tail(n);
    int k = 0;
    v.cwiseAbs().maxCoeff(&k);
    const std::complex<double> phase = std::conj(v[k]) / std::abs(v[k]);
    md.shape = (v * phase).real() / std::abs(v[k]);
    modes.push_back(std::move(md));
  }
  std::sort(modes.begin(), modes.end(),
            [](const Mode& a, const Mode& b) { return a.frequency < b.frequency; });
  return modes;
}

}  // namespace flexlab
