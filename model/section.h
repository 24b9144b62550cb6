// Beam cross-section and material: the constants an Euler–Bernoulli element needs.
//
// A rectangular section of width `width` along the element's local y axis and
// thickness `thickness` along local z [m]. Derived: area A [m²], second moments
// I_y = w t³/12 (bending in the x–z plane), I_z = t w³/12 (bending in x–y) [m⁴],
// and Saint-Venant's torsion constant J [m⁴] from the exact series for a
// rectangle (not the polar moment, which overestimates torsional stiffness
// because the simple beam kinematics ignore warping).
#pragma once

namespace flexlab {

struct Material {
  double E = 2e11;     // Young's modulus [Pa]
  double nu = 0.33;    // Poisson's ratio [-]
  double rho = 7850;   // density [kg/m³]
  double G() const { return E / (2.0 * (1.0 + nu)); }  // shear modulus [Pa]
};

struct Section {
  double width = 0.03;      // along local y [m]
  double thickness = 0.01;  // along local z [m]
  double area() const { return width * thickness; }
  double Iy() const { return width * thickness * thickness * thickness / 12.0; }
  double Iz() const { return thickness * width * width * width / 12.0; }
  double torsion_constant() const;
};

}  // namespace flexlab
