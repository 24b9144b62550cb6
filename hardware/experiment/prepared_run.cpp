#include "hardware/experiment/prepared_run.h"

#include <stdexcept>

namespace flexlab {

bool ExperimentResult::ok() const {
  for (const auto& r : runs) {
    if (!r.result.ok) return false;
  }
  return !runs.empty();
}

std::shared_ptr<Rig> checked_hardware_rig(std::shared_ptr<Rig> hw, const SimRig& twin) {
  if (!hw || hw->measurement_labels() != twin.measurement_labels() || hw->num_actuators() != twin.num_actuators()) {
    std::string have, want;
    if (hw) for (const auto& l : hw->measurement_labels()) have += (have.empty() ? "" : ", ") + l;
    for (const auto& l : twin.measurement_labels()) want += (want.empty() ? "" : ", ") + l;
    throw std::invalid_argument("rig: measures [" + have + "] with " + std::to_string(hw ? hw->num_actuators() : 0) +
                                " actuator(s), but experiment.sensors are [" + want + "] with " +
                                std::to_string(twin.num_actuators()));
  }
  return hw;
}

}  // namespace flexlab
