// [a]×: the 3×3 matrix with [a]× b = a × b.
#pragma once

#include <Eigen/Dense>

namespace flexlab {

inline Eigen::Matrix3d skew(const Eigen::Vector3d& a) {
  Eigen::Matrix3d S;
  S << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
  return S;
}

}  // namespace flexlab
