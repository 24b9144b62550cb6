// LapWatch (server/lap_watch.h) on synthetic rows: laps cut at k·period, each lap's RMS and
// maximum error the closed forms of the error fed (a constant offset in x, a sine in y:
// RMS = amplitude/√2 over whole periods), tensions and torques their extremes, a lap
// not taken before the next ends replaced by the newer one.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "server/lap_watch.h"

namespace flexlab {
namespace test_lap_watch {

const std::vector<std::string> kNames = {"t", "true.x", "true.y", "true.theta", "ref.0", "ref.1", "ref.2",
                                         "ctrl.T1", "ctrl.T2", "tau.0", "tau.1", "ctrl.feasible"};

TEST(LapWatch, CutsLapsAtThePeriodAndReportsTheirFigures) {
  const TrackingColumns c = tracking_columns(kNames);
  ASSERT_TRUE(c.truth);
  ASSERT_EQ(c.tension.size(), 2u);
  LapWatch w(c, 1.0);
  const double Ts = 1e-3, a = 2e-5;
  std::vector<nlohmann::json> laps;
  for (int k = 0; k < 3000; ++k) {
    const double t = k * Ts;
    const double row[] = {t, 0.1 + 1e-5, a * std::sin(2 * std::numbers::pi * 4 * t), 0.0, 0.1, 0.0, 0.0,
                          0.5 + t, 2.0 - 0.1 * t, -0.01 * t, 0.0, k == 1500 ? 0.0 : 1.0};
    w.on_sample(row);
    if (w.complete()) laps.push_back(w.take());
  }
  ASSERT_EQ(laps.size(), 2u);  // laps 0 and 1; lap 2 still recording
  EXPECT_EQ(w.recording(), 2);
  for (int i = 0; i < 2; ++i) {
    const nlohmann::json& l = laps[static_cast<std::size_t>(i)];
    EXPECT_EQ(l["lap"], i);
    EXPECT_EQ(l["samples"], 1000);
    EXPECT_NEAR(l["t_start_s"].get<double>(), i, 1e-12);
    EXPECT_NEAR(l["t_end_s"].get<double>(), i + 0.999, 1e-12);
    EXPECT_NEAR(l["x"]["rms_error"].get<double>(), 1e-5, 1e-12);
    EXPECT_NEAR(l["y"]["rms_error"].get<double>(), a / std::sqrt(2.0), 1e-9 * a);
    EXPECT_NEAR(l["y"]["max_error"].get<double>(), a, 1e-3 * a);
    EXPECT_NEAR(l["tension_min"].get<double>(), i == 0 ? 0.5 : 1.5, 1e-12);
    EXPECT_NEAR(l["tension_max"].get<double>(), i == 0 ? 2.0 : 2.499, 1e-12);  // T2 = 2 at t = 0; T1 = 2.499 at the end
    EXPECT_NEAR(l["peak_torque"].get<double>(), 0.01 * (i + 0.999), 1e-12);
    EXPECT_EQ(l["infeasible_periods"], i == 1 ? 1 : 0);
    EXPECT_EQ(l["pose_source"], "true");
  }
}

TEST(LapWatch, ALapNotTakenIsReplacedByTheNext) {
  const TrackingColumns c = tracking_columns(kNames);
  LapWatch w(c, 0.5);
  for (int k = 0; k < 1600; ++k) {
    const double row[] = {k * 1e-3, 0.1, 0.0, 0.0, 0.1, 0.0, 0.0, 1, 1, 0, 0, 1};
    w.on_sample(row);
  }
  ASSERT_TRUE(w.complete());
  EXPECT_EQ(w.take()["lap"], 2);  // laps 0 and 1 were never taken
  EXPECT_FALSE(w.complete());
  EXPECT_THROW(LapWatch(c, 0.0), std::invalid_argument);
}

}  // namespace test_lap_watch
}  // namespace flexlab
