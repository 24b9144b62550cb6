// Mesh convergence of the L-shape's elastic frequencies (hub pinned about the
// motor axis, g = 0, no damping): 2, 4 and 8 elements per link. The table is
// printed for docs/model.md; the 2-element model must be within 1 % of the
// 8-element one for the first three elastic modes.
#include <gtest/gtest.h>

#include <cstdio>

#include "model/linearize.h"
#include "model/modes.h"
#include "test_support.h"

using namespace flexlab;

namespace test_mesh_convergence {

std::vector<double> elastic_frequencies(int elements_per_link) {
  MechanismOverrides o;
  o.elements_per_beam = elements_per_link;
  o.zero_gravity = true;
  o.zero_damping = true;
  const Mechanism m = test::load("lshape", o);
  const std::vector<Mode> modes = modal_analysis(linearize(m, Eigen::VectorXd::Zero(1)));
  std::vector<double> w;
  for (const Mode& md : modes) {
    if (md.oscillatory) w.push_back(md.frequency);
  }
  return w;
}

TEST(MeshConvergence, TwoElementsPerLinkWithinOnePercentForFirstThreeModes) {
  const std::vector<double> w2 = elastic_frequencies(2), w4 = elastic_frequencies(4),
                            w8 = elastic_frequencies(8);
  ASSERT_GE(w2.size(), 6u);
  std::printf("| mode | 2 el/link [rad/s] | 4 el/link | 8 el/link | 2 vs 8 |\n");
  for (int i = 0; i < 6; ++i) {
    std::printf("| %d | %.2f | %.2f | %.2f | %+.3f %% |\n", i + 1, w2[i], w4[i], w8[i],
                100 * (w2[i] - w8[i]) / w8[i]);
  }
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(w2[i], w8[i], 0.01 * w8[i]) << "mode " << i + 1;
  // Refinement converges from above (a conforming mesh is stiffer).
  for (int i = 0; i < 6; ++i) {
    EXPECT_GE(w2[i], w4[i] * (1 - 1e-9));
    EXPECT_GE(w4[i], w8[i] * (1 - 1e-9));
  }
}

TEST(MeshConvergence, RigidModeIsAtZeroFrequencyWithoutGravity) {
  MechanismOverrides o;
  o.zero_gravity = true;
  o.zero_damping = true;
  const Mechanism m = test::load("lshape", o);
  const std::vector<Mode> modes = modal_analysis(linearize(m, Eigen::VectorXd::Zero(1)));
  // A double zero eigenvalue (q, q̇): the first modes are non-oscillatory and ~0.
  EXPECT_LT(modes[0].frequency, 1e-3);
  EXPECT_LT(modes[1].frequency, 1e-3);
  // Its shape is the pure rotation q.
  const Mode& rigid = modes[0];
  EXPECT_NEAR(std::abs(rigid.shape[24]), 1.0, 1e-6);
}

}  // namespace test_mesh_convergence
