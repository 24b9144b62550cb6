// StateEnvelope (server/state_envelope.h) on the L-shape's state labels: inside for a
// held arm and a bent but sound structure; out after 2 s without a break more than 30°
// from the reference (not before, and a return inside restarts the count); out at once
// for an elastic translation beyond 25 mm, a rotation beyond 0.1 rad, or NaN; latched.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "server/state_envelope.h"

namespace flexlab {
namespace test_state_envelope {

// du7 … du30, dq, u7 … u30, q: the L-shape's state labels (u25 = node 5's y translation,
// u28 its x rotation), as Mechanism::state_labels gives them.
std::vector<std::string> lshape_labels() {
  std::vector<std::string> l;
  for (int k = 7; k <= 30; ++k) l.push_back("du" + std::to_string(k));
  l.push_back("dq");
  for (int k = 7; k <= 30; ++k) l.push_back("u" + std::to_string(k));
  l.push_back("q");
  return l;
}
constexpr double kDeg = 3.14159265358979323846 / 180;

struct Feed {
  StateEnvelope env{lshape_labels()};
  std::vector<double> x = std::vector<double>(50, 0.0);
  double ref = 90 * kDeg;
  void at(double t) { env.on_sample(t, x.data(), x.size(), &ref, 1); }
  double& q() { return x[49]; }
  double& u(int k) { return x[25 + (k - 7)]; }  // [u̇ (24), q̇, u (24), q]
};

TEST(StateEnvelope, AHeldArmAndASoundStructureAreInside) {
  Feed f;
  f.q() = 95 * kDeg;
  f.u(25) = 0.02;   // 20 mm: bent, not broken
  f.u(28) = 0.09;   // rad
  for (int k = 0; k < 5000; ++k) f.at(k * 1e-3);
  EXPECT_FALSE(f.env.out());
  EXPECT_TRUE(f.env.status().is_null());
}

TEST(StateEnvelope, ThirtyDegreesAwayForTwoSecondsWithoutABreakIsOut) {
  Feed f;
  f.q() = 121 * kDeg;  // 31° above the reference
  for (int k = 0; k <= 1900; ++k) f.at(k * 1e-3);
  EXPECT_FALSE(f.env.out()) << "1.9 s";
  f.q() = 110 * kDeg;  // back within 30°: the count restarts
  f.at(1.901);
  f.q() = 121 * kDeg;
  for (int k = 1902; k <= 3800; ++k) f.at(k * 1e-3);
  EXPECT_FALSE(f.env.out()) << "1.9 s since the break";
  for (int k = 3801; k <= 3910; ++k) f.at(k * 1e-3);
  ASSERT_TRUE(f.env.out());
  const std::string what = f.env.status()["what"];
  EXPECT_NE(what.find("q is 31.0° from its reference for 2.0 s"), std::string::npos) << what;
  EXPECT_NEAR(f.env.status()["t"].get<double>(), 3.902, 1e-9);
  f.q() = 90 * kDeg;  // latched: a return does not clear it (a reset replaces the run)
  f.at(4.0);
  EXPECT_TRUE(f.env.out());
}

TEST(StateEnvelope, ABentBarBeyondItsLimitOrNaNIsOutAtOnce) {
  {
    Feed f;
    f.u(25) = -0.026;
    f.at(0.5);
    ASSERT_TRUE(f.env.out());
    EXPECT_NE(f.env.status()["what"].get<std::string>().find("u25 is 26 mm"), std::string::npos) << f.env.status();
  }
  {
    Feed f;
    f.u(28) = 0.11;
    f.at(0.5);
    ASSERT_TRUE(f.env.out());
    EXPECT_NE(f.env.status()["what"].get<std::string>().find("u28 is 0.11 rad"), std::string::npos) << f.env.status();
  }
  {
    Feed f;
    f.u(19) = std::nan("");
    f.at(0.5);
    EXPECT_TRUE(f.env.out());
  }
}

}  // namespace test_state_envelope
}  // namespace flexlab
