#include "server/robust_export.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "control/frequency_response.h"
#include "control/robust/hankel.h"
#include "hardware/plant_family.h"
#include "hardware/robust_design.h"
#include "model/linearize.h"

namespace flexlab {

namespace {

using nlohmann::json;

std::vector<double> vec(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }

std::string scale_text(double s) {
  std::ostringstream o;
  o << s;
  return o.str();
}

Eigen::VectorXd grid_omegas(const BodeGrid& grid) {
  validate(grid);
  return logspace(std::log10(grid.w_min), std::log10(grid.w_max), grid.points);
}

}  // namespace

std::string family_bode_text(const json& mechanism_config, const Eigen::VectorXd& q,
                             const std::vector<std::string>& outputs, const std::vector<double>& E_scales,
                             const std::vector<double>& rho_scales, const BodeGrid& grid, ExportFormat f) {
  const Eigen::VectorXd w = grid_omegas(grid);
  const std::vector<PlantFamilyMember> family = plant_family(mechanism_config, q, outputs, E_scales, rho_scales);
  std::vector<std::vector<Bode>> curves;  // [member][output]
  for (const PlantFamilyMember& m : family) {
    curves.emplace_back();
    for (int i = 0; i < static_cast<int>(outputs.size()); ++i) curves.back().push_back(bode(m.G, i, 0, w));
  }
  std::ostringstream out;
  out.precision(12);
  if (f == ExportFormat::csv) {
    out << "omega_rad_s";
    for (const PlantFamilyMember& m : family)
      for (const std::string& o : outputs) {
        const std::string tag = o + "_E" + scale_text(m.E_scale) + "_rho" + scale_text(m.rho_scale);
        out << "," << tag << "_mag_db," << tag << "_phase_deg";
      }
    out << "\n";
    for (Eigen::Index k = 0; k < w.size(); ++k) {
      out << w(k);
      for (const auto& member : curves)
        for (const Bode& b : member) out << "," << b.magnitude_db(k) << "," << b.phase_deg(k);
      out << "\n";
    }
    return out.str();
  }
  json j = {{"q_rad", vec(q)}, {"input", "tau"}, {"outputs", outputs}, {"omega_rad_s", vec(w)},
            {"members", json::array()},
            {"units", "omega rad/s; magnitude dB of [output unit]/[N m]; phase deg, unwrapped"}};
  for (std::size_t i = 0; i < family.size(); ++i) {
    json m = {{"E_scale", family[i].E_scale}, {"rho_scale", family[i].rho_scale},
              {"equilibrium_torque", family[i].torque_e}, {"outputs", json::array()}};
    for (std::size_t o = 0; o < outputs.size(); ++o)
      m["outputs"].push_back({{"label", outputs[o]}, {"magnitude_db", vec(curves[i][o].magnitude_db)},
                              {"phase_deg", vec(curves[i][o].phase_deg)}});
    j["members"].push_back(std::move(m));
  }
  return j.dump(1) + "\n";
}

std::string hankel_text(const Mechanism& m, const Eigen::VectorXd& q, const std::vector<std::string>& outputs,
                        int order, const BodeGrid& grid, ExportFormat f) {
  const Eigen::VectorXd w = grid_omegas(grid);
  if (outputs.empty()) throw std::invalid_argument("outputs: at least one state label");
  const LinearModel lm = linearize(m, q);
  const StateSpace G = torque_to_outputs(lm, m, outputs);
  const HankelReduction h = hankel_norm_reduction(G, order);
  const auto full = frequency_response(G, w), reduced = frequency_response(h.reduced, w);
  double grid_error = 0;
  for (std::size_t k = 0; k < full.size(); ++k)
    grid_error = std::max(grid_error, (full[k] - reduced[k]).jacobiSvd().singularValues()(0));
  std::vector<Bode> bf, br;
  for (int i = 0; i < static_cast<int>(outputs.size()); ++i) {
    bf.push_back(bode(G, i, 0, w));
    br.push_back(bode(h.reduced, i, 0, w));
  }
  std::ostringstream out;
  out.precision(12);
  if (f == ExportFormat::csv) {
    out << "omega_rad_s";
    for (const std::string& o : outputs)
      out << "," << o << "_full_mag_db," << o << "_full_phase_deg," << o << "_reduced_mag_db," << o << "_reduced_phase_deg";
    out << "\n";
    for (Eigen::Index k = 0; k < w.size(); ++k) {
      out << w(k);
      for (std::size_t i = 0; i < outputs.size(); ++i)
        out << "," << bf[i].magnitude_db(k) << "," << bf[i].phase_deg(k) << "," << br[i].magnitude_db(k) << ","
            << br[i].phase_deg(k);
      out << "\n";
    }
    return out.str();
  }
  json j = {{"mechanism", m.name}, {"q_rad", vec(q)}, {"input", "tau"}, {"outputs", outputs},
            {"states", num_states(G)}, {"order", num_states(h.reduced)}, {"unstable_states", h.unstable},
            {"hankel_singular_values", vec(h.sigma)}, {"error_lower_bound", h.lower_bound},
            {"error_upper_bound", h.upper_bound}, {"error_on_grid", grid_error},
            {"omega_rad_s", vec(w)}, {"full", json::array()}, {"reduced", json::array()},
            {"units", "sigma and errors in [output unit]/[N m]; omega rad/s; magnitude dB; phase deg"}};
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    j["full"].push_back({{"label", outputs[i]}, {"magnitude_db", vec(bf[i].magnitude_db)},
                         {"phase_deg", vec(bf[i].phase_deg)}});
    j["reduced"].push_back({{"label", outputs[i]}, {"magnitude_db", vec(br[i].magnitude_db)},
                            {"phase_deg", vec(br[i].phase_deg)}});
  }
  return j.dump(1) + "\n";
}

}  // namespace flexlab
