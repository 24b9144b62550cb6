// 3D Euler–Bernoulli beam element of the ERLS formulation (thesis eqs. 2-11…2-18).
//
// 12 local DOFs, node a ∈ {0,1} at 6a…6a+5 = (u_x, u_y, u_z, θ_x, θ_y, θ_z),
// element frame: x along the axis (0 … L), y and z the section axes.
// Axial u and torsion φ are linear in ξ = x/L; bending v (x–y plane, v' = θ_z)
// and w (x–z plane, w' = −θ_y) are cubic Hermite. A section point (x, y, z)
// moves by (u − y v′ − z w′, v − z φ, w + y φ): N(x, y, z) is that 3×12 map.
//
// The matrices are integrated over the element volume by Gauss quadrature
// (4 points along x, 2×2 over the section: exact for these polynomials), so
// rotary and torsional inertia are included. Units: SI (kg, m, N).
#pragma once

#include <Eigen/Dense>
#include <array>

#include "model/section.h"

namespace flexlab {

using Mat12 = Eigen::Matrix<double, 12, 12>;
using Vec12 = Eigen::Matrix<double, 12, 1>;
using Mat3x12 = Eigen::Matrix<double, 3, 12>;

/// Volume integrals of one element, all in the element frame.
struct BeamElementMatrices {
  double length = 0.0;                 // [m]
  double mass = 0.0;                   // ρ A L [kg]
  Mat12 M;                             // ∫ ρ Nᵀ N dV                 [kg]
  std::array<Mat12, 9> P;              // P[3k+l] = ∫ ρ N_kᵀ N_l dV (N_k: row k of N)
  std::array<Mat12, 3> G;              // G[k] = ∫ ρ Nᵀ [e_k]× N dV  (gyroscopic, eq. 2-14)
  Eigen::Matrix<double, 12, 3> Nrho;   // ∫ ρ Nᵀ dV                   (gravity, eq. 2-13)
  std::array<Vec12, 9> Nr;             // Nr[3k+l] = ∫ ρ N_kᵀ r_l dV, r = (x, y, z) from node 0:
                                       // the load of any affine acceleration field
  Mat12 K;                             // ∫ Bᵀ D B dV + G J ∫ φ′ᵀ φ′ dx  [N/m]
};

/// N(ξ, y, z): local displacement of the section point at x = ξL, (y, z).
Mat3x12 beam_shape_functions(double length, double xi, double y, double z);

/// Element matrices by Gauss quadrature over the volume.
BeamElementMatrices beam_element_matrices(double length, const Section& section,
                                          const Material& material);

/// Gauss–Legendre points and weights on [0, 1] (n = 1 … 4).
void gauss_legendre_01(int n, double* points, double* weights);

}  // namespace flexlab
