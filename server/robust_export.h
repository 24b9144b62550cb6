// Robust-control exports (thesis §§ 5.2, 5.3) for the CLI (`flexlab family | hankel`):
// the uncertain plant family's Bode data (Figs. 5.1 – 5.6) and the Hankel singular values
// with the full vs reduced Bode data (Figs. 5.7 – 5.9), as JSON or CSV. Units: ω rad/s,
// magnitude dB of [output]/[N·m], phase degrees (unwrapped), σ in [output]/[N·m].
#pragma once

#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <functional>
#include <string>
#include <vector>

#include "server/model_export.h"

namespace flexlab {

/// τ → each output for every (E_scale, rho_scale) member (hardware/experiment/plant_family.h) of the
/// mechanism config at q [rad]. CSV columns: omega_rad_s, then per member and output
/// "<output>_E<e>_rho<r>_mag_db" and "…_phase_deg". Throws std::invalid_argument naming
/// the field (E_scales[i], rho_scales[i], outputs[i], w_min …).
std::string family_bode_text(const nlohmann::json& mechanism_config, const Eigen::VectorXd& q,
                             const std::vector<std::string>& outputs, const std::vector<double>& E_scales,
                             const std::vector<double>& rho_scales, const BodeGrid& grid, ExportFormat f);

/// Hankel singular values of the τ → outputs model's stable part, the unstable part kept,
/// the Hankel-norm reduction to `order` states with its error bounds σ_{k+1} and 2Σσ, the
/// largest error |G − G_r| seen on the grid, and both Bode data. CSV: the Bode data
/// (omega, then "<output>_full_mag_db", "…_full_phase_deg", "<output>_reduced_…").
std::string hankel_text(const Mechanism& m, const Eigen::VectorXd& q, const std::vector<std::string>& outputs,
                        int order, const BodeGrid& grid, ExportFormat f);

/// A robust design of an experiment (config/experiments/<name>.json: its mechanism, q0,
/// sensors, Ts and controller, patched by the variant labelled `variant` if given): γ,
/// margin, orders and time; the controller's Bode data from each error to the torque
/// (Fig. 5.24); and μ of robust stability / nominal / robust performance against the
/// E, ρ ± 20 % family with the thesis's weights 5-37, 5-38 (Fig. 5.23,
/// control/robust/robust_performance.h). A mu_synthesis design adds "dk": its D-K
/// iterations (γ, peak μ, orders), the μ of its own problem over frequency, and the
/// family's cover ℓ(ω) with the fitted weight |w_o(jω)|. JSON only. Throws std::invalid_argument naming
/// the field ("variant", "experiment.controller.type" …). `check` is called at each D-K
/// iteration (it may throw to stop: a request's deadline).
std::string robust_design_text(const nlohmann::json& experiment, const std::string& config_dir,
                               const std::string& variant, const BodeGrid& grid,
                               const std::function<void()>& check = {});

}  // namespace flexlab
