// Shared helpers for the model tests: loading the shipped configs; the free-vibration
// start of the energy tests.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "model/linearize.h"
#include "model/mechanism.h"
#include "model/modes.h"

namespace flexlab::test {

inline std::string config_path(const std::string& rel) {
  return std::string(FLEXLAB_CONFIG_DIR) + "/" + rel;
}

inline Mechanism load(const std::string& name, const MechanismOverrides& o = {}) {
  return load_mechanism(config_path("mechanisms/" + name + ".json"), o);
}

/// The L-shape at q = 0, at rest, deflected along its first two elastic mode shapes
/// (one in-plane, one out-of-plane) scaled by 5e-3: tip deflections of a few mm.
inline Eigen::VectorXd two_mode_deflection(const Mechanism& m) {
  const std::vector<Mode> modes = modal_analysis(linearize(m, Eigen::VectorXd::Zero(1)));
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(2 * m.num_coords());
  int used = 0;
  for (const Mode& md : modes) {
    if (!md.oscillatory || used == 2) continue;
    x0.tail(m.num_coords()) += 5e-3 * md.shape;
    ++used;
  }
  if (used != 2) throw std::logic_error("two_mode_deflection: fewer than two elastic modes");
  return x0;
}

}  // namespace flexlab::test
