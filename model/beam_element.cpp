#include "model/beam_element.h"

#include "model/skew.h"

#include <cmath>
#include <stdexcept>

namespace flexlab {

void gauss_legendre_01(int n, double* x, double* w) {
  // Points and weights on [-1, 1], mapped to [0, 1].
  static const double p1[] = {0.0}, w1[] = {2.0};
  static const double p2[] = {-0.5773502691896257, 0.5773502691896257}, w2[] = {1.0, 1.0};
  static const double p3[] = {-0.7745966692414834, 0.0, 0.7745966692414834},
                      w3[] = {0.5555555555555556, 0.8888888888888888, 0.5555555555555556};
  static const double p4[] = {-0.8611363115940526, -0.3399810435848563, 0.3399810435848563,
                              0.8611363115940526},
                      w4[] = {0.3478548451374538, 0.6521451548625461, 0.6521451548625461,
                              0.3478548451374538};
  const double* p = nullptr;
  const double* q = nullptr;
  switch (n) {
    case 1: p = p1; q = w1; break;
    case 2: p = p2; q = w2; break;
    case 3: p = p3; q = w3; break;
    case 4: p = p4; q = w4; break;
    default: throw std::invalid_argument("gauss_legendre_01: n must be 1..4");
  }
  for (int i = 0; i < n; ++i) {
    x[i] = 0.5 * (p[i] + 1.0);
    w[i] = 0.5 * q[i];
  }
}

namespace {

// Hermite functions of ξ for a cubic with end values and end slopes (slopes in
// d/dx, hence the factor L), and their first and second x-derivatives.
struct Hermite {
  double h[4], dh[4], ddh[4];
};

Hermite hermite(double L, double xi) {
  Hermite H;
  H.h[0] = 1 - 3 * xi * xi + 2 * xi * xi * xi;
  H.h[1] = L * (xi - 2 * xi * xi + xi * xi * xi);
  H.h[2] = 3 * xi * xi - 2 * xi * xi * xi;
  H.h[3] = L * (-xi * xi + xi * xi * xi);
  H.dh[0] = (-6 * xi + 6 * xi * xi) / L;
  H.dh[1] = 1 - 4 * xi + 3 * xi * xi;
  H.dh[2] = (6 * xi - 6 * xi * xi) / L;
  H.dh[3] = -2 * xi + 3 * xi * xi;
  H.ddh[0] = (-6 + 12 * xi) / (L * L);
  H.ddh[1] = (-4 + 6 * xi) / L;
  H.ddh[2] = (6 - 12 * xi) / (L * L);
  H.ddh[3] = (-2 + 6 * xi) / L;
  return H;
}

// Coefficient rows (over the 12 DOFs) of the axis fields u, v, w, φ and
// their derivatives at ξ.
struct AxisFields {
  Eigen::Matrix<double, 1, 12> u, du, v, dv, ddv, w, dw, ddw, phi, dphi;
};

AxisFields axis_fields(double L, double xi) {
  const Hermite H = hermite(L, xi);
  AxisFields f;
  for (auto* r : {&f.u, &f.du, &f.v, &f.dv, &f.ddv, &f.w, &f.dw, &f.ddw, &f.phi, &f.dphi}) {
    r->setZero();
  }
  // axial u and torsion φ: linear
  f.u(0) = 1 - xi;  f.u(6) = xi;
  f.du(0) = -1 / L; f.du(6) = 1 / L;
  f.phi(3) = 1 - xi;  f.phi(9) = xi;
  f.dphi(3) = -1 / L; f.dphi(9) = 1 / L;
  // v: DOFs u_y (1, 7) and θ_z (5, 11)
  const int vdof[4] = {1, 5, 7, 11};
  // w: DOFs u_z (2, 8) and θ_y (4, 10), with w' = −θ_y
  const int wdof[4] = {2, 4, 8, 10};
  const double wsign[4] = {1, -1, 1, -1};
  for (int k = 0; k < 4; ++k) {
    f.v(vdof[k]) = H.h[k];
    f.dv(vdof[k]) = H.dh[k];
    f.ddv(vdof[k]) = H.ddh[k];
    f.w(wdof[k]) = wsign[k] * H.h[k];
    f.dw(wdof[k]) = wsign[k] * H.dh[k];
    f.ddw(wdof[k]) = wsign[k] * H.ddh[k];
  }
  return f;
}


}  // namespace

Mat3x12 beam_shape_functions(double L, double xi, double y, double z) {
  const AxisFields f = axis_fields(L, xi);
  Mat3x12 N;
  N.row(0) = f.u - y * f.dv - z * f.dw;
  N.row(1) = f.v - z * f.phi;
  N.row(2) = f.w + y * f.phi;
  return N;
}

BeamElementMatrices beam_element_matrices(double L, const Section& s, const Material& m) {
  if (!(L > 0) || !(s.width > 0) || !(s.thickness > 0) || !(m.E > 0) || !(m.rho > 0)) {
    throw std::invalid_argument("beam element: length, section and material must be positive");
  }
  BeamElementMatrices out;
  out.length = L;
  out.mass = m.rho * s.area() * L;
  out.M.setZero();
  out.K.setZero();
  out.Nrho.setZero();
  for (auto& P : out.P) P.setZero();
  for (auto& v : out.Nr) v.setZero();

  double xg[4], wg[4], sg[2], sw[2];
  gauss_legendre_01(4, xg, wg);
  gauss_legendre_01(2, sg, sw);
  for (int i = 0; i < 4; ++i) {
    const AxisFields f = axis_fields(L, xg[i]);
    for (int j = 0; j < 2; ++j) {
      const double y = (sg[j] - 0.5) * s.width;
      for (int k = 0; k < 2; ++k) {
        const double z = (sg[k] - 0.5) * s.thickness;
        const double dV = wg[i] * L * sw[j] * s.width * sw[k] * s.thickness;
        const Mat3x12 N = beam_shape_functions(L, xg[i], y, z);
        for (int a = 0; a < 3; ++a) {
          for (int b = 0; b < 3; ++b) {
            out.P[3 * a + b].noalias() += m.rho * dV * N.row(a).transpose() * N.row(b);
          }
        }
        out.Nrho.noalias() += m.rho * dV * N.transpose();
        const double r[3] = {xg[i] * L, y, z};
        for (int a = 0; a < 3; ++a) {
          for (int b = 0; b < 3; ++b) out.Nr[3 * a + b] += m.rho * dV * r[b] * N.row(a).transpose();
        }
        // Axial strain ε = u′ − y v″ − z w″ (bending and extension).
        const Eigen::Matrix<double, 1, 12> B = f.du - y * f.ddv - z * f.ddw;
        out.K.noalias() += m.E * dV * B.transpose() * B;
      }
    }
    // Saint-Venant torsion: G J ∫ φ′² dx.
    out.K.noalias() += m.G() * s.torsion_constant() * wg[i] * L * f.dphi.transpose() * f.dphi;
  }
  out.M = out.P[0] + out.P[4] + out.P[8];
  for (int k = 0; k < 3; ++k) {
    const Eigen::Matrix3d E = skew(Eigen::Vector3d::Unit(k));
    out.G[k].setZero();
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) {
        if (E(a, b) != 0.0) out.G[k] += E(a, b) * out.P[3 * a + b];
      }
    }
  }
  return out;
}

}  // namespace flexlab
