// An experiment's named plots (hardware/experiment/plot_layout.h): defaults filled in,
// each bad entry refused naming its field, and a shipped experiment's plots carried into
// its summary as written.
#include <gtest/gtest.h>

#include "hardware/experiment/experiment.h"
#include "hardware/experiment/plot_layout.h"
#include "model/field_error.h"
#include "model/json_fields.h"

using namespace flexlab;
using nlohmann::json;

namespace test_plot_layout {

std::string field_of(const json& plots) {
  try {
    plot_layouts(json{{"plots", plots}}, "experiment");
  } catch (const FieldError& e) {
    return e.field;
  }
  return "(accepted)";
}

TEST(PlotLayout, DefaultsAreFilledInAndEachBadEntryIsNamed) {
  const json out = plot_layouts(json::parse(R"({"plots": [{"title": "q", "columns": ["true.q"]}]})"), "experiment");
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0]["scale"], 1.0);
  EXPECT_EQ(out[0]["minus"], "");
  EXPECT_EQ(out[0]["unit"], "");
  EXPECT_EQ(out[0]["minus_equilibrium_torque"], false);
  EXPECT_EQ(out[0]["runs"], json::array());
  EXPECT_EQ(plot_layouts(json::object(), "experiment"), json::array());

  EXPECT_EQ(field_of(json::object()), "experiment.plots");
  EXPECT_EQ(field_of(json::parse(R"([{"columns": ["true.q"]}])")), "experiment.plots[0].title");
  EXPECT_EQ(field_of(json::parse(R"([{"title": "a", "columns": []}])")), "experiment.plots[0].columns");
  EXPECT_EQ(field_of(json::parse(R"([{"title": "a", "columns": ["true.q", "a,b"]}])")), "experiment.plots[0].columns[1]");
  EXPECT_EQ(field_of(json::parse(R"([{"title": "a", "columns": ["q"], "scale": 0}])")), "experiment.plots[0].scale");
  EXPECT_EQ(field_of(json::parse(R"([{"title": "a", "columns": ["q"], "minus": ""}])")), "experiment.plots[0].minus");
  EXPECT_EQ(field_of(json::parse(R"([{"title": "a", "columns": ["q"], "colour": "red"}])")), "experiment.plots[0].colour");
  EXPECT_EQ(field_of(json::parse(R"([{"title": "a", "columns": ["q"], "runs": [3]}])")), "experiment.plots[0].runs[0]");
  EXPECT_EQ(field_of(json(std::vector<json>(9, json::parse(R"({"title": "a", "columns": ["q"]})")))), "experiment.plots");
}

TEST(PlotLayout, AShippedExperimentsPlotsReachItsSummary) {
  json c = json_load_file(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/fig3_2_lqr_step.json");
  c["scenario"]["duration"] = 0.1;
  const json summary = run_experiment(c, FLEXLAB_CONFIG_DIR).summary;
  ASSERT_EQ(summary["plots"].size(), c["plots"].size());
  EXPECT_EQ(summary["plots"][0]["columns"], json({"true.q", "ref.0"}));
  EXPECT_EQ(summary["plots"][0]["unit"], "deg");
  EXPECT_EQ(summary["plots"][1]["scale"], 1.0);  // a default filled in
}

}  // namespace test_plot_layout
