#include "hardware/experiment/plant_family.h"

#include <cmath>
#include <stdexcept>

#include "hardware/experiment/robust_design.h"
#include "model/json_fields.h"
#include "model/linearize.h"

namespace flexlab {

namespace {

void check_scales(const std::vector<double>& s, const char* name) {
  if (s.empty()) json_error(name, "at least one scale");
  for (std::size_t i = 0; i < s.size(); ++i)
    if (!(s[i] >= 0.1 && s[i] <= 10))
      json_error(std::string(name) + "[" + std::to_string(i) + "]", "must be in [0.1, 10], got " + json_number_text(s[i]));
}

}  // namespace

std::vector<PlantFamilyMember> plant_family(const nlohmann::json& mechanism_config, const Eigen::VectorXd& q,
                                            const std::vector<std::string>& outputs,
                                            const std::vector<double>& E_scales,
                                            const std::vector<double>& rho_scales, const MechanismOverrides& base) {
  check_scales(E_scales, "E_scales");
  check_scales(rho_scales, "rho_scales");
  if (E_scales.size() * rho_scales.size() > 121) json_error("E_scales", "at most 121 members (11 × 11)");
  if (outputs.empty()) json_error("outputs", "at least one output");
  std::vector<PlantFamilyMember> family;
  for (double e : E_scales) {
    for (double r : rho_scales) {
      MechanismOverrides o = base;
      o.E_scale = base.E_scale * e;
      o.rho_scale = base.rho_scale * r;
      const Mechanism m = mechanism_from_json(mechanism_config, o);
      const LinearModel lm = linearize(m, q);
      PlantFamilyMember f;
      f.E_scale = e;
      f.rho_scale = r;
      f.G = torque_to_outputs(lm, m, outputs);
      f.torque_e = lm.equilibrium.torque(0);
      f.x_e = lm.equilibrium.x;
      family.push_back(std::move(f));
    }
  }
  return family;
}

decltype(DesignContext::family) family_models(nlohmann::json mechanism_config, Eigen::VectorXd q,
                                              MechanismOverrides base) {
  return [config = std::move(mechanism_config), q = std::move(q), base](const std::vector<std::string>& outputs,
                                                                       const std::vector<double>& E_scales,
                                                                       const std::vector<double>& rho_scales) {
    std::vector<StateSpace> models;
    for (PlantFamilyMember& m : plant_family(config, q, outputs, E_scales, rho_scales, base)) models.push_back(std::move(m.G));
    return models;
  };
}

}  // namespace flexlab
