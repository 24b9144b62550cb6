// Model export: a mechanism's linear model (F, G, H, D, equilibrium) and its modes
// as JSON or CSV — one writer for the CLI (`flexlab linearize | modes`) and the REST
// API (`/api/linearize`, `/api/modes`). SI units: m, rad, s, N, N·m.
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

/// Joint angles from "90" or "90,-30" [deg] → rad; throws std::invalid_argument naming
/// `field` for a non-number, a non-finite value or the wrong count.
Eigen::VectorXd angles_from_degrees(const std::string& s, int num_joints, const std::string& field);

/// Linear model about the equilibrium at q [rad]; outputs as state labels (empty: H = I).
std::string linear_model_text(const Mechanism& m, const Eigen::VectorXd& q,
                              const std::vector<std::string>& outputs, ExportFormat f);

/// The first `count` modes (all if count <= 0) at q [rad].
std::string modes_text(const Mechanism& m, const Eigen::VectorXd& q, long count, ExportFormat f);

}  // namespace flexlab
