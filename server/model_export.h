// Model export: a mechanism's linear model (F, G, H, D, equilibrium), its modes and
// its frequency response (Bode data and poles) as JSON or CSV — one writer for the
// CLI (`flexlab linearize | modes | bode`) and the REST API (`/api/linearize`,
// `/api/modes`, `/api/bode`). SI units: m, rad, s, N, N·m; ω in rad/s, magnitude
// in dB, phase in degrees.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "model/mechanism.h"

namespace flexlab {

enum class ExportFormat { json, csv };

/// "json" or "csv"; std::invalid_argument("<field>: expected json or csv") otherwise.
ExportFormat export_format(const std::string& s, const std::string& field);

/// "q,u19" → {"q", "u19"} (empty items dropped).
std::vector<std::string> comma_list(const std::string& s);

/// Finite numbers from "1,2.5,0.01", n of them (n < 0: any count); throws
/// std::invalid_argument naming `field` for a non-number, a non-finite value or the wrong count.
std::vector<double> number_list(const std::string& s, int n, const std::string& field);

/// Joint angles from "90" or "90,-30" [deg] → rad; throws std::invalid_argument naming
/// `field` for a non-number, a non-finite value or the wrong count.
Eigen::VectorXd angles_from_degrees(const std::string& s, int num_joints, const std::string& field);

/// Linear model about the equilibrium at q [rad]; outputs as state labels (empty: H = I).
std::string linear_model_text(const Mechanism& m, const Eigen::VectorXd& q,
                              const std::vector<std::string>& outputs, ExportFormat f);

/// The first `count` modes (all if count <= 0) at q [rad].
std::string modes_text(const Mechanism& m, const Eigen::VectorXd& q, long count, ExportFormat f);

/// Frequency grid of a Bode export: `points` values from w_min to w_max [rad/s],
/// log-spaced. Limits: 0 < w_min < w_max ≤ 1e7, 2 ≤ points ≤ 5000.
struct BodeGrid {
  double w_min = 0.1, w_max = 1e4;
  int points = 400;
};

/// Throws std::invalid_argument("w_min: …" | "w_max: …" | "points: …") when the
/// grid breaks its limits.
void validate(const BodeGrid& g);

/// Bode data of the linear model at q [rad] from input `input` (an input label:
/// "tau" … of LinearModel, default the first joint's torque) to each of `outputs`
/// (state labels), and the poles of F (all eigenvalues, conjugate pairs both, sorted
/// by |Im| then Re). A grid frequency at a pole throws std::invalid_argument("omega…").
std::string bode_text(const Mechanism& m, const Eigen::VectorXd& q, const std::vector<std::string>& outputs,
                      const std::string& input, const BodeGrid& grid, ExportFormat f);

}  // namespace flexlab
