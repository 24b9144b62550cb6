// StateSpace: a linear time-invariant system as plain data, and its basic properties.
//
// Continuous (Ts = 0):  ẋ = A x + B u,        y = C x + D u
// Discrete   (Ts > 0):  x[k+1] = A x[k] + B u[k],   y[k] = C x[k] + D u[k],  t = k·Ts
// A is n×n, B n×m, C p×n, D p×m with m ≥ 1 inputs and p ≥ 1 outputs; n = 0 (a static
// gain y = D u, A 0×0, B 0×m, C p×0) is allowed. Units: those of the model (SI); Ts in
// s; poles in rad/s (continuous) or dimensionless z (discrete).
//
// Every function here and in the other LTI modules (discretize.h, time_response.h,
// frequency_response.h, interconnect.h) validates its systems first and throws
// std::invalid_argument whose message starts with the function and names the matrix,
// e.g. "c2d_zoh: sys.B is 3x1, expected 4x1 (sys.A is 4x4)".
#pragma once

#include <Eigen/Dense>

namespace flexlab {

struct StateSpace {
  Eigen::MatrixXd A, B, C, D;
  double Ts = 0;  // 0: continuous, > 0: discrete sample period [s]
};

/// Shapes (as above), finite entries, Ts finite and ≥ 0. `where` is the calling
/// function, `name` the argument ("sys", "sys1", "plant" …) used in the message.
void validate(const StateSpace& sys, const char* where, const char* name = "sys");

/// A validated system (throws as validate, where = "state_space").
StateSpace state_space(Eigen::MatrixXd A, Eigen::MatrixXd B, Eigen::MatrixXd C,
                       Eigen::MatrixXd D, double Ts = 0);
/// The static gain y = K u (no states), continuous unless Ts > 0.
StateSpace static_gain(const Eigen::MatrixXd& K, double Ts = 0);

inline Eigen::Index num_states(const StateSpace& sys) { return sys.A.rows(); }
inline Eigen::Index num_inputs(const StateSpace& sys) { return sys.D.cols(); }
inline Eigen::Index num_outputs(const StateSpace& sys) { return sys.D.rows(); }
inline bool is_discrete(const StateSpace& sys) { return sys.Ts > 0; }

/// Eigenvalues of A (balanced LAPACK dgeev, control/eigenvalues.h); empty if n = 0.
Eigen::VectorXcd poles(const StateSpace& sys);

/// Asymptotic stability: every pole has Re λ < 0 (continuous) or |z| < 1 (discrete),
/// strictly, without tolerance (an integrator is not stable). True for n = 0.
bool is_stable(const StateSpace& sys);

/// Steady-state gain for constant inputs, p×m:
///   continuous  D − C A⁻¹ B,     discrete  D + C (I − A)⁻¹ B.
/// Solved after power-of-two balancing of A (exact), so stiff models keep their
/// accuracy. Throws std::invalid_argument if A (resp. I − A) is numerically singular
/// (reciprocal condition < n·ε): a pole at s = 0 (z = 1), e.g. an integrator, makes the
/// DC gain infinite.
Eigen::MatrixXd dc_gain(const StateSpace& sys);

}  // namespace flexlab
