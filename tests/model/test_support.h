// Shared helpers for the model tests: loading the shipped configs.
#pragma once

#include <string>

#include "model/mechanism.h"

namespace flexlab::test {

inline std::string config_path(const std::string& rel) {
  return std::string(FLEXLAB_CONFIG_DIR) + "/" + rel;
}

inline Mechanism load(const std::string& name, const MechanismOverrides& o = {}) {
  return load_mechanism(config_path("mechanisms/" + name + ".json"), o);
}

}  // namespace flexlab::test
