// Node poses against independent results: the rigid limit by Rodrigues' formula
// (and, for the two-joint chain, by composing the two joint rotations by hand),
// the elastic part as a global-frame displacement and small rotation, velocities
// against central differences of positions along a path, and the argument errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>

#include "model/energy.h"
#include "model/node_poses.h"
#include "test_support.h"

#include "../malloc_counter.h"

using namespace flexlab;

namespace test_node_poses {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using Eigen::VectorXd;

// Rodrigues: rotation by angle t about the unit axis a.
Matrix3d rodrigues(const Vector3d& a, double t) {
  Matrix3d K;
  K << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
  return Matrix3d::Identity() + std::sin(t) * K + (1 - std::cos(t)) * K * K;
}

struct Layout {
  int nf, nq, n;
  explicit Layout(const Mechanism& m) : nf(m.num_free()), nq(m.num_joints()), n(nf + nq) {}
  int ud(int f) const { return f; }
  int qd(int j) const { return nf + j; }
  int u(int f) const { return n + f; }
  int q(int j) const { return n + nf + j; }
};

TEST(NodePoses, RigidLimitLShapeIsARotationAboutTheJointAxis) {
  const Mechanism m = test::load("lshape");
  ASSERT_EQ(m.num_joints(), 1);
  const Layout L(m);
  const double q = 0.7, qd = -1.3;  // [rad], [rad/s]
  VectorXd x = VectorXd::Zero(2 * m.num_coords());
  x[L.q(0)] = q;
  x[L.qd(0)] = qd;
  const Vector3d a = m.joints[0].axis0.normalized(), p = m.joints[0].point0;
  const Matrix3d R = rodrigues(a, q);
  std::vector<NodePose> poses;
  node_poses(m, x, poses);
  ASSERT_EQ(static_cast<int>(poses.size()), m.num_nodes());
  for (int i = 0; i < m.num_nodes(); ++i) {
    SCOPED_TRACE("node " + std::to_string(i));
    const Vector3d r = p + R * (m.node_position0[i] - p);
    EXPECT_LT((poses[i].position - r).norm(), 1e-14);
    EXPECT_LT((poses[i].velocity - (qd * a).cross(r - p)).norm(), 1e-14);
    EXPECT_LT((poses[i].orientation.toRotationMatrix() - R).norm(), 1e-14);
    // One node alone agrees with the batch.
    const NodePose one = node_pose(m, x, i);
    EXPECT_EQ(one.position, poses[i].position);
    EXPECT_EQ(one.velocity, poses[i].velocity);
  }
  // The tip at q is (L1 cos q, L1 sin q, L2) with L1 = L2 = 0.5 m (MISSION.md).
  ASSERT_GE(m.tip_node, 0);
  EXPECT_LT((poses[m.tip_node].position - Vector3d(0.5 * std::cos(q), 0.5 * std::sin(q), 0.5)).norm(),
            1e-14);
}

TEST(NodePoses, RigidLimitTwoLinkComposesBothJoints) {
  const Mechanism m = test::load("two_link");
  ASSERT_EQ(m.num_joints(), 2);
  const Layout L(m);
  const double q1 = 0.4, q2 = -0.6, w1 = 0.9, w2 = 1.7;
  VectorXd x = VectorXd::Zero(2 * m.num_coords());
  x[L.q(0)] = q1, x[L.q(1)] = q2, x[L.qd(0)] = w1, x[L.qd(1)] = w2;
  const Vector3d z = Vector3d::UnitZ(), X = Vector3d::UnitX(), elbow(0.4, 0, 0);
  const Matrix3d Ra = rodrigues(z, q1), Rb = Ra * rodrigues(X, q2);
  const Vector3d omega_a = w1 * z, omega_b = omega_a + w2 * (Ra * X);
  std::vector<NodePose> poses;
  node_poses(m, x, poses);
  for (int i = 0; i < m.num_nodes(); ++i) {
    SCOPED_TRACE("node " + std::to_string(i));
    const Vector3d& p0 = m.node_position0[i];
    // Body B is every node with z0 > 0 plus the elbow (which lies on B's axis).
    const bool on_b = m.node_body[i] == 1;
    const Vector3d r = on_b ? Vector3d(Ra * elbow + Rb * (p0 - elbow)) : Vector3d(Ra * p0);
    const Vector3d v = on_b ? Vector3d(omega_a.cross(Ra * elbow) + omega_b.cross(r - Ra * elbow))
                            : Vector3d(omega_a.cross(r));
    EXPECT_LT((poses[i].position - r).norm(), 1e-14);
    EXPECT_LT((poses[i].velocity - v).norm(), 1e-14);
    EXPECT_LT((poses[i].orientation.toRotationMatrix() - (on_b ? Rb : Ra)).norm(), 1e-14);
  }
  // The shared elbow node rides on the child body.
  EXPECT_EQ(m.node_body[m.point_node.at("elbow")], 1);
}

TEST(NodePoses, ElasticDofsAreGlobalDisplacementsAndSmallRotations) {
  const Mechanism m = test::load("lshape");
  const Layout L(m);
  const int tip = m.tip_node;
  VectorXd x = VectorXd::Zero(2 * m.num_coords());
  x[L.q(0)] = 0.7;
  const NodePose base = node_pose(m, x, tip);
  const double d = 1e-3;
  for (int k = 0; k < 3; ++k) {
    SCOPED_TRACE("translation " + std::to_string(k));
    const int f = m.dof_to_free[6 * tip + k];
    ASSERT_GE(f, 0);
    VectorXd xk = x;
    xk[L.u(f)] = d;
    xk[L.ud(f)] = 2 * d;  // [m/s]
    const NodePose p = node_pose(m, xk, tip);
    EXPECT_LT((p.position - base.position - d * Vector3d::Unit(k)).norm(), 1e-15);
    EXPECT_LT((p.velocity - base.velocity - 2 * d * Vector3d::Unit(k)).norm(), 1e-15);
    EXPECT_LT(p.orientation.angularDistance(base.orientation), 1e-15);
  }
  for (int k = 0; k < 3; ++k) {
    SCOPED_TRACE("rotation " + std::to_string(k));
    const int f = m.dof_to_free[6 * tip + 3 + k];
    ASSERT_GE(f, 0);
    VectorXd xk = x;
    xk[L.u(f)] = d;
    const NodePose p = node_pose(m, xk, tip);
    EXPECT_EQ(p.position, base.position);
    // R_new R_oldᵀ is a rotation by d about global axis k.
    const Eigen::AngleAxisd delta(p.orientation * base.orientation.conjugate());
    EXPECT_NEAR(delta.angle(), d, 1e-15);
    EXPECT_LT((delta.axis() - Vector3d::Unit(k)).norm(), 1e-10);
    EXPECT_LT((delta.toRotationMatrix() - rodrigues(Vector3d::Unit(k), d)).norm(), 1e-15);
  }
  // Removed DOFs (the hub) leave the hub where the joint puts it.
  const int hub = m.point_node.at("hub");
  for (int k = 0; k < 6; ++k) EXPECT_EQ(m.dof_to_free[6 * hub + k], -1);
}

// The convention u = global-frame displacement is the model's too: the elastic
// energy of a deflection rotated with the chain (every triple of u turned by
// R(q)) equals that of the unrotated deflection at q = 0. A body-frame u would
// change it.
TEST(NodePoses, GlobalFrameConventionMatchesTheModelEnergy) {
  const Mechanism m = test::load("lshape");
  const Layout L(m);
  const double q = 0.7;
  const Matrix3d R = rodrigues(m.joints[0].axis0.normalized(), q);
  VectorXd x0 = VectorXd::Zero(2 * m.num_coords()), xq = x0;
  xq[L.q(0)] = q;
  VectorXd xq_unrotated = xq;  // the same numbers read as body-frame components
  for (int node = 0; node < m.num_nodes(); ++node) {
    for (int t = 0; t < 2; ++t) {
      Vector3d v(std::sin(1.0 + node + 3 * t), std::cos(2.0 * node - t), std::sin(0.3 * node + t));
      v *= t == 0 ? 1e-3 : 1e-2;
      const Vector3d w = R * v;
      for (int k = 0; k < 3; ++k) {
        const int f = m.dof_to_free[6 * node + 3 * t + k];
        if (f < 0) continue;
        x0[L.u(f)] = v[k];
        xq[L.u(f)] = w[k];
        xq_unrotated[L.u(f)] = v[k];
      }
    }
  }
  const double e0 = mechanical_energy(m, x0).elastic, eq = mechanical_energy(m, xq).elastic;
  EXPECT_GT(e0, 0);
  EXPECT_NEAR(eq, e0, 1e-12 * e0);
  // The test discriminates: unrotated components give another energy.
  EXPECT_GT(std::abs(mechanical_energy(m, xq_unrotated).elastic - e0), 1e-2 * e0);
}

TEST(NodePoses, VelocityIsTheRateOfPositionAlongAPath) {
  for (const std::string name : {"lshape", "two_link"}) {
    SCOPED_TRACE(name);
    const Mechanism m = test::load(name);
    const Layout L(m);
    const int ns = 2 * m.num_coords();
    // x(t): q = q0 + q̇ t, u = u0 + u̇ t, the rates constant.
    VectorXd x0(ns), rate = VectorXd::Zero(ns);
    for (int i = 0; i < ns; ++i) x0[i] = 0.5 * std::sin(1.7 * i + 0.3);
    for (int f = 0; f < L.nf; ++f) x0[L.u(f)] *= 1e-2, x0[L.ud(f)] *= 1e-1;
    for (int j = 0; j < L.nq; ++j) x0[L.q(j)] = 0.7 - 0.9 * j, x0[L.qd(j)] = 1.3 + 0.4 * j;
    rate.segment(L.n, L.n) = x0.segment(0, L.n);
    std::vector<NodePose> at, plus, minus;
    node_poses(m, x0, at);
    const double h = 1e-5;
    node_poses(m, VectorXd(x0 + h * rate), plus);
    node_poses(m, VectorXd(x0 - h * rate), minus);
    double vmax = 0;
    for (const NodePose& p : at) vmax = std::max(vmax, p.velocity.norm());
    ASSERT_GT(vmax, 0.1);
    for (int i = 0; i < m.num_nodes(); ++i) {
      SCOPED_TRACE("node " + std::to_string(i));
      const Vector3d fd = (plus[i].position - minus[i].position) / (2 * h);
      EXPECT_LE((fd - at[i].velocity).norm(), 1e-7 * vmax) << at[i].velocity.transpose();
    }
  }
}

TEST(NodePoses, ReusedWorkspaceAndOutputAllocateNothing) {
  const Mechanism m = test::load("two_link");
  VectorXd x = VectorXd::Constant(2 * m.num_coords(), 0.01);
  NodePoseWorkspace ws(m);
  std::vector<NodePose> out;
  node_poses(m, x, ws, out);  // sizes `out`
  const NodePose first = node_pose(m, x, 2, ws);
#ifdef FLEXLAB_NO_MALLOC_COUNT
  GTEST_SKIP() << "malloc counting unavailable here";
#else
  g_mallocs = 0;
  g_count_mallocs = true;
  for (int k = 0; k < 10; ++k) {
    x[2 * m.num_coords() - 1] += 0.01;
    node_poses(m, x, ws, out);
    node_pose(m, x, 2, ws);
  }
  g_count_mallocs = false;
  EXPECT_EQ(g_mallocs, 0);
  EXPECT_EQ(static_cast<int>(out.size()), m.num_nodes());
  (void)first;
  // The counter works: the version without a workspace allocates one.
  g_mallocs = 0;
  g_count_mallocs = true;
  node_poses(m, x, out);
  g_count_mallocs = false;
  EXPECT_GT(g_mallocs, 0);
#endif
}

TEST(NodePoses, BadArgumentsNameTheArgument) {
  const Mechanism m = test::load("lshape");
  const VectorXd good = VectorXd::Zero(2 * m.num_coords());
  const VectorXd bad = VectorXd::Zero(2 * m.num_coords() - 1);
  std::vector<NodePose> out;
  auto message = [](auto&& f) {
    try {
      f();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  EXPECT_EQ(message([&] { node_poses(m, bad, out); }).rfind("x:", 0), 0u);
  EXPECT_EQ(message([&] { node_pose(m, bad, 0); }).rfind("x:", 0), 0u);
  EXPECT_EQ(message([&] { node_pose(m, good, -1); }).rfind("node:", 0), 0u);
  EXPECT_EQ(message([&] { node_pose(m, good, m.num_nodes()); }).rfind("node:", 0), 0u);
  EXPECT_NO_THROW(node_pose(m, good, m.num_nodes() - 1));
  EXPECT_TRUE(out.empty());  // untouched by the failed call
}

}  // namespace test_node_poses
