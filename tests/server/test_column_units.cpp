// Every column of every live preset's layout has its unit (hardware/experiment/column_units.h),
// and the units are the physics': an elastic DOF is m or rad by its place in its
// node's six (u25 is the tip's x displacement, u28 its rotation about x: MISSION's
// numbering), q rad, the torques N·m, the MPC's solve time µs, the cable robot's
// pose m/rad and its tensions N.
#include <gtest/gtest.h>

#include <map>
#include <string>

#include "hardware/experiment/column_units.h"
#include "model/json_fields.h"
#include "server/live_session.h"
#include "tests/server/live_session_helpers.h"

using namespace flexlab;
using nlohmann::json;

namespace test_column_units {

std::map<std::string, std::string> units_of(const std::string& preset) {
  LiveSession s("u-" + preset, {json_load_file(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/" + preset + ".json"), preset, ""},
                flexlab::session_test::options());
  const json& l = s.current()->layout;
  EXPECT_EQ(l["units"].size(), l["columns"].size()) << preset;
  std::map<std::string, std::string> out;
  for (std::size_t i = 0; i < l["columns"].size() && i < l["units"].size(); ++i)
    out[l["columns"][i].get<std::string>()] = l["units"][i].get<std::string>();
  return out;
}

TEST(ColumnUnits, EveryLivePresetsColumnHasItsUnit) {
  for (const char* preset : {"live_lshape", "live_lshape_pid", "live_lshape_mpc", "live_lshape_lqg", "live_lshape_compliant", "live_feriba3"}) {
    for (const auto& [column, unit] : units_of(preset)) {
      // Unknown by design: the MPC's slack is in the softened output's unit.
      if (column == "ctrl.mpc.slack") continue;
      EXPECT_FALSE(unit.empty()) << preset << ": " << column << " has no unit";
    }
  }
}

TEST(ColumnUnits, AreThePhysicsUnits) {
  auto u = units_of("live_lshape");
  EXPECT_EQ(u["t"], "s");
  EXPECT_EQ(u["true.q"], "rad");
  EXPECT_EQ(u["true.dq"], "rad/s");
  EXPECT_EQ(u["true.u25"], "m");      // node 5's x
  EXPECT_EQ(u["true.u27"], "m");      // node 5's z
  EXPECT_EQ(u["true.u28"], "rad");    // node 5's θx
  EXPECT_EQ(u["true.du30"], "rad/s");  // node 5's θz rate
  EXPECT_EQ(u["y.q"], "rad");
  EXPECT_EQ(u["ref.0"], "rad");
  EXPECT_EQ(u["tau.0"], "N·m");
  EXPECT_EQ(u["cmd.0"], "N·m");
  EXPECT_EQ(u["live.node"], "1");
  EXPECT_EQ(u["live.fy"], "N");
  EXPECT_EQ(u["ctrl.mpc.solve_us"], "µs");
  EXPECT_EQ(u["ctrl.force.estimate"], "N");
  EXPECT_EQ(u["ctrl.hybrid.delta"], "rad");
  auto c = units_of("live_feriba3");
  EXPECT_EQ(c["true.x"], "m");
  EXPECT_EQ(c["true.theta"], "rad");
  EXPECT_EQ(c["ref.2"], "rad");
  EXPECT_EQ(c["ctrl.T1"], "N");
  EXPECT_EQ(c["ctrl.p_hat.y"], "m");
  EXPECT_EQ(c["ctrl.F.M"], "N·m");
  EXPECT_EQ(c["tau.3"], "N·m");
}

TEST(ColumnUnits, AnUnknownSignalOrStateHasNone) {
  EXPECT_EQ(signal_unit("someone.else", {}, {}), "");
  EXPECT_EQ(signal_unit("e.u19", {"u19"}, {"m"}), "m");
  EXPECT_EQ(signal_unit("T12", {}, {}), "N");
  EXPECT_EQ(signal_unit("Tx", {}, {}), "");
  const auto u = column_units({"t", "est.d1", "ref.x", "ref.7", "odd"}, {"q"}, {"rad"}, {"rad"});
  EXPECT_EQ(u, (std::vector<std::string>{"s", "", "", "", ""}));
}

}  // namespace test_column_units
