// The uncertain plant family of thesis § 5.2 (Figs. 5.1 – 5.6): the mechanism's linear
// model τ → outputs at one operating point for each combination of scaled material
// parameters E·E_scale, ρ·rho_scale (default −20 %, 0, +20 % each), every member
// linearized about its own equilibrium (the equilibrium torque changes with ρ).
// Used for Bode sensitivity plots, to fit and check the uncertainty weight of μ-analysis
// and to verify robust stability over a grid. Units: SI; τ [N·m], q [rad], u [m or rad].
#pragma once

#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "control/state_space.h"
#include "hardware/experiment/design_context.h"
#include "model/mechanism.h"

namespace flexlab {

struct PlantFamilyMember {
  double E_scale = 1, rho_scale = 1;
  StateSpace G;             // τ → outputs (continuous, full order)
  double torque_e = 0;      // equilibrium torque at q [N·m]
  Eigen::VectorXd x_e;      // equilibrium state (full)
};

/// One member per (E_scale, rho_scale) pair of the two lists (E outer, ρ inner), built
/// from the mechanism's JSON config with `base` overrides and linearized at q [rad].
/// Scales must be in [0.1, 10]; at most 121 members. Throws std::invalid_argument naming
/// "E_scales[i]" / "rho_scales[i]" / "outputs[i]" or the mechanism's field.
std::vector<PlantFamilyMember> plant_family(const nlohmann::json& mechanism_config, const Eigen::VectorXd& q,
                                            const std::vector<std::string>& outputs,
                                            const std::vector<double>& E_scales = {0.8, 1.0, 1.2},
                                            const std::vector<double>& rho_scales = {0.8, 1.0, 1.2},
                                            const MechanismOverrides& base = {});

/// DesignContext::family for a mechanism config with `base` overrides at q (copies both).
decltype(DesignContext::family) family_models(nlohmann::json mechanism_config, Eigen::VectorXd q,
                                              MechanismOverrides base = {});

}  // namespace flexlab
