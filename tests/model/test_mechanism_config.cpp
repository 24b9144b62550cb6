// The mechanism config: the thesis's DOF numbering and state layout, and bad
// configs rejected with the field named.
#include <gtest/gtest.h>

#include <unistd.h>

#include <numbers>

#include <fstream>

#include <filesystem>

#include <nlohmann/json.hpp>

#include "model/json_fields.h"
#include "model/linearize.h"
#include "model/modes.h"
#include "test_support.h"

using namespace flexlab;

TEST(MechanismConfig, LShapeHasThesisNumbering) {
  const Mechanism m = test::load("lshape");
  EXPECT_EQ(m.num_nodes(), 5);
  EXPECT_EQ(m.elements.size(), 4u);
  EXPECT_EQ(m.num_free(), 24);
  EXPECT_EQ(m.num_joints(), 1);
  EXPECT_EQ(m.free_label(0), "u7");
  EXPECT_EQ(m.free_label(23), "u30");
  EXPECT_EQ(m.tip_node, 4);  // node 5
  const auto labels = m.state_labels();
  ASSERT_EQ(labels.size(), 50u);
  EXPECT_EQ(labels[43], "u25");  // state 44, as in the thesis
  EXPECT_EQ(labels[49], "q");    // state 50
  EXPECT_EQ(labels[24], "dq");
  EXPECT_EQ(m.state_index("u19"), 37);
  // Table 2.1: rectangle 30 x 10 mm, link masses ρ a b L.
  EXPECT_NEAR(m.elements[0].mat.mass * 2, 7850 * 0.03 * 0.01 * 0.5, 1e-12);
  EXPECT_NEAR(m.alpha, 7e-4, 0);
  EXPECT_NEAR(m.beta, 2.13e-7, 0);
  // Section orientation: the 30 mm side (local y) tangential (+Y at q = 0) on both links.
  for (const auto& el : m.elements) EXPECT_NEAR(el.R0.col(1).dot(Eigen::Vector3d::UnitY()), 1.0, 1e-12);
  EXPECT_NEAR(m.elements[2].R0.col(0).dot(Eigen::Vector3d::UnitZ()), 1.0, 1e-12);
}

namespace test_mechanism_config {

nlohmann::json lshape_json() { return json_load_file(test::config_path("mechanisms/lshape.json")); }

std::string error_of(const nlohmann::json& j) {
  try {
    mechanism_from_json(j);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(MechanismConfig, BadFieldsAreNamed) {
  auto j = lshape_json();
  j["materials"]["steel"]["E"] = -1;
  EXPECT_NE(error_of(j).find("mechanism.materials.steel.E"), std::string::npos) << error_of(j);

  j = lshape_json();
  j["bodies"][0]["beams"][1]["to"] = "nowhere";
  EXPECT_NE(error_of(j).find("mechanism.bodies[0].beams[1].to: unknown point"), std::string::npos);

  j = lshape_json();
  j["joints"][0]["axis"] = {0, 0};
  EXPECT_NE(error_of(j).find("mechanism.joints[0].axis"), std::string::npos);

  j = lshape_json();
  j["bodies"][0]["beams"][0]["y_axis"] = {1, 0, 0};
  EXPECT_NE(error_of(j).find("y_axis: must not be parallel"), std::string::npos);

  j = lshape_json();
  j["bodies"][0]["beams"][0]["elements"] = 0;
  EXPECT_NE(error_of(j).find("mechanism.bodies[0].beams[0].elements"), std::string::npos);

  j = lshape_json();
  j.erase("fixed_points");
  EXPECT_NE(error_of(j).find("mechanism.fixed_points: missing"), std::string::npos);

  j = lshape_json();
  j["sections"]["bar_30x10"]["width"] = "wide";
  EXPECT_NE(error_of(j).find("mechanism.sections.bar_30x10.width: expected a number"), std::string::npos);

  EXPECT_NE(error_of(nlohmann::json::array()).find("mechanism: expected an object"), std::string::npos);
}

TEST(MechanismConfig, MalformedFileIsReportedWithItsName) {
  EXPECT_THROW(load_mechanism("/nonexistent.json"), std::invalid_argument);
}

// damping_scale multiplies the Rayleigh α, β: light modal damping is linear in the
// damping matrix, so every flexible mode's ζ scales by the same factor; 0 is undamped.
TEST(MechanismConfig, DampingScaleScalesTheModalDamping) {
  auto modes_with = [](double scale) {
    MechanismOverrides o;
    o.zero_gravity = true;
    o.damping_scale = scale;
    return modal_analysis(linearize(mechanism_from_json(lshape_json(), o), Eigen::VectorXd::Zero(1)));
  };
  const auto base = modes_with(1), triple = modes_with(3), none = modes_with(0);
  int checked = 0;
  for (std::size_t k = 0; k < base.size(); ++k) {
    if (!base[k].oscillatory) continue;
    EXPECT_NEAR(triple[k].damping / base[k].damping, 3.0, 1e-3) << "mode " << k;
    EXPECT_NEAR(none[k].damping, 0.0, 1e-9) << "mode " << k;
    ++checked;
  }
  EXPECT_GE(checked, 10);
  nlohmann::json c = {{"o", {{"damping_scale", -1}}}};
  try {
    mechanism_overrides_from_json(c, "o", "experiment");
    FAIL() << "a negative damping_scale was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("experiment.o.damping_scale"), std::string::npos) << e.what();
  }
  EXPECT_EQ(mechanism_overrides_to_json(mechanism_overrides_from_json({{"o", {{"damping_scale", 2.5}}}}, "o", ""))
                ["damping_scale"], 2.5);
}


// lshape_damped (issue: realistic damping beside the thesis's): the same structure —
// every frequency equals lshape's — and each elastic mode's ζ is the Rayleigh formula
// α/(2ω) + βω/2 of its file's α, β, 0.5 … 2 % on the first six elastic modes.
TEST(MechanismConfig, TheDampedLShapeIsTheLShapeWithBoltedSteelDamping) {
  const Mechanism thesis = test::load("lshape"), damped = test::load("lshape_damped");
  const nlohmann::json file = json_load_file(test::config_path("mechanisms/lshape_damped.json"));
  const double alpha = file["damping"]["alpha"], beta = file["damping"]["beta"];
  EXPECT_EQ(damped.name, "lshape_damped");
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(1, std::numbers::pi / 2);
  const auto a = modal_analysis(linearize(thesis, q)), b = modal_analysis(linearize(damped, q));
  ASSERT_EQ(a.size(), b.size());
  int elastic = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (!b[k].oscillatory) continue;
    ++elastic;
    const double w = b[k].frequency;
    // Classical damping would leave |λ| = ω and ζ the formula exactly; β multiplies the
    // elastic stiffness only (not gravity's, nor the q row), so both hold to a little.
    EXPECT_NEAR(w, a[k].frequency, 1e-6 * w) << "mode " << k;
    const double zeta = alpha / (2 * w) + beta * w / 2;
    EXPECT_NEAR(b[k].damping, zeta, 5e-3 * zeta) << "mode " << k << " at " << w << " rad/s";
    if (elastic <= 6) {
      EXPECT_GE(b[k].damping, 0.005) << w;
      EXPECT_LE(b[k].damping, 0.0201) << w;
      EXPECT_LT(a[k].damping, 3e-4) << w;  // the thesis's: no bolted steel structure
    }
  }
  EXPECT_GE(elastic, 20);
  // The same damping as plant overrides (the dashboard's "structure" menu), and null
  // for the file's again; damping_scale applies after.
  MechanismOverrides o = mechanism_overrides_from_json(
      {{"o", {{"rayleigh_alpha", alpha}, {"rayleigh_beta", beta}, {"damping_scale", 2.0}}}}, "o", "plant");
  const Mechanism over = test::load("lshape", o);
  EXPECT_DOUBLE_EQ(over.alpha, 2 * alpha);
  EXPECT_DOUBLE_EQ(over.beta, 2 * beta);
  EXPECT_EQ(mechanism_overrides_to_json(o)["rayleigh_alpha"], alpha);
  o = mechanism_overrides_from_json({{"o", {{"rayleigh_alpha", nullptr}, {"rayleigh_beta", nullptr}}}}, "o", "plant", o);
  EXPECT_DOUBLE_EQ(test::load("lshape", o).alpha, 2 * thesis.alpha);
  EXPECT_TRUE(mechanism_overrides_to_json(o)["rayleigh_beta"].is_null());
  for (const auto& [key, value] : std::vector<std::pair<std::string, nlohmann::json>>{
           {"rayleigh_alpha", -1.0}, {"rayleigh_alpha", 1e4}, {"rayleigh_beta", 0.01}, {"rayleigh_beta", "x"}}) {
    try {
      mechanism_overrides_from_json({{"o", {{key, value}}}}, "o", "plant");
      ADD_FAILURE() << key << " = " << value << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("plant.o." + key), std::string::npos) << e.what();
    }
  }
}

// "extends": a sibling config patched by this one; circles, depth, bad names refused.
TEST(MechanismConfig, ExtendsPatchesASiblingAndRefusesCirclesAndPaths) {
  namespace fs = std::filesystem;
  const fs::path root = fs::temp_directory_path() / ("flexlab_extends_" + std::to_string(::getpid()));
  fs::create_directories(root / "mechanisms");
  const auto write = [&](const std::string& name, const nlohmann::json& j) {
    std::ofstream(root / "mechanisms" / (name + ".json")) << j.dump();
  };
  nlohmann::json base = json_load_file(test::config_path("mechanisms/lshape.json"));
  write("base", base);
  write("child", {{"extends", "base"}, {"name", "child"}, {"damping", {{"alpha", 1.0}, {"beta", 2e-5}}}});
  write("grandchild", {{"extends", "child"}, {"name", "grandchild"}});
  const Mechanism g = load_mechanism((root / "mechanisms" / "grandchild.json").string());
  EXPECT_EQ(g.name, "grandchild");
  EXPECT_DOUBLE_EQ(g.alpha, 1.0);
  EXPECT_DOUBLE_EQ(g.beta, 2e-5);
  EXPECT_EQ(g.num_coords(), test::load("lshape").num_coords());
  const auto refused = [&](const std::string& name, const std::string& needle) {
    try {
      load_mechanism((root / "mechanisms" / (name + ".json")).string());
      ADD_FAILURE() << name << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  write("ring_a", {{"extends", "ring_b"}});
  write("ring_b", {{"extends", "ring_a"}});
  refused("ring_a", "circle");
  write("self", {{"extends", "self"}});
  refused("self", "circle");
  for (int i = 0; i < 6; ++i) write("deep" + std::to_string(i), {{"extends", i == 5 ? "base" : "deep" + std::to_string(i + 1)}});
  refused("deep0", "deep");
  write("escape", {{"extends", "../../etc/passwd"}});
  refused("escape", "extends: expected a name");
  write("missing", {{"extends", "nobody"}});
  refused("missing", "no mechanisms/nobody.json");
  write("number", {{"extends", 3}});
  refused("number", "extends: expected the name");
  fs::remove_all(root);
}

}  // namespace test_mechanism_config
