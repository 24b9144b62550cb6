// Matrix argument checks shared by the control/ LTI tools.
//
// Each check throws std::invalid_argument whose message starts with the calling
// function (`where`) and names the offending argument, e.g.
//   "solve_care: B has 3 rows, A has 4"
//   "lqr: R must be positive definite (smallest eigenvalue -1)".
// Tolerances are relative to the matrix's own size (max-abs or spectral norm),
// so the checks are unit-free: Q in [1/m²] and Q in [1/mm²] behave the same.
#pragma once

#include <Eigen/Dense>
#include <string>

namespace flexlab {

/// A number in `digits` significant digits, for error messages.
std::string num(double v, int digits = 3);

/// Throws std::invalid_argument("<where>: <what>").
[[noreturn]] void fail_argument(const char* where, const std::string& what);

/// All entries finite (no NaN, no ±Inf).
void require_finite(const char* where, const char* name, const Eigen::MatrixXd& M);

/// M is rows × cols; otherwise "<name> is r×c, expected rows×cols (<why>)".
void require_shape(const char* where, const char* name, const Eigen::MatrixXd& M,
                   Eigen::Index rows, Eigen::Index cols, const std::string& why);

/// Vector v has `size` entries; otherwise "<name> has k entries, expected size (<why>)".
void require_size(const char* where, const char* name, const Eigen::VectorXd& v,
                  Eigen::Index size, const std::string& why);

/// Square, non-empty.
void require_square(const char* where, const char* name, const Eigen::MatrixXd& M);

/// Symmetric to a relative tolerance: max|M − Mᵀ| ≤ 1e-10 · max|M|.
bool is_symmetric(const Eigen::MatrixXd& M);

/// Symmetric and λ_min(M) ≥ −1e-10 · max|λ(M)|. `name` may be an expression,
/// e.g. "Q - N R^-1 N^T".
void require_symmetric_psd(const char* where, const char* name, const Eigen::MatrixXd& M);

/// Symmetric and λ_min(M) > dim · ε · λ_max(M) > 0 (numerically nonsingular).
void require_symmetric_pd(const char* where, const char* name, const Eigen::MatrixXd& M);

}  // namespace flexlab
