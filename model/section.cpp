#include "model/section.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace flexlab {

// J = a b³/3 · [1 − (192/π⁵)(b/a) Σ_{n odd} tanh(nπa/(2b))/n⁵], a ≥ b
// (Timoshenko & Goodier, torsion of a rectangular bar).
double Section::torsion_constant() const {
  const double a = std::max(width, thickness);
  const double b = std::min(width, thickness);
  double sum = 0.0;
  for (int n = 1; n < 60; n += 2) {
    sum += std::tanh(n * std::numbers::pi * a / (2.0 * b)) / std::pow(n, 5);
  }
  return a * b * b * b / 3.0 * (1.0 - 192.0 / std::pow(std::numbers::pi, 5) * (b / a) * sum);
}

}  // namespace flexlab
