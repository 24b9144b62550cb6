// robust_export (server/robust_export.h): the family's Bode data against the members'
// own frequency responses, the Hankel export's figures against hankel_norm_reduction,
// CSV headers, and field-naming errors.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <sstream>

#include "control/frequency_response.h"
#include "hardware/experiment/plant_family.h"
#include "model/json_fields.h"
#include "server/robust_export.h"

namespace flexlab {
namespace test_robust_export {

const std::string kConfig = FLEXLAB_CONFIG_DIR;

TEST(RobustExport, FamilyBodeIsEachMembersResponse) {
  const nlohmann::json cfg = json_load_file(kConfig + "/mechanisms/lshape.json");
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(1, std::numbers::pi / 2);
  BodeGrid g;
  g.w_min = 1;
  g.w_max = 1000;
  g.points = 7;
  const nlohmann::json j = nlohmann::json::parse(family_bode_text(cfg, q, {"q", "u25"}, {0.8, 1.2}, {1.0}, g, ExportFormat::json));
  ASSERT_EQ(j["members"].size(), 2u);
  const auto fam = plant_family(cfg, q, {"q", "u25"}, {0.8, 1.2}, {1.0});
  for (int m = 0; m < 2; ++m) {
    EXPECT_EQ(j["members"][m]["E_scale"].get<double>(), fam[m].E_scale);
    for (int k = 0; k < 7; ++k) {
      const double w = j["omega_rad_s"][k].get<double>();
      const double want = 20 * std::log10(std::abs(frequency_response(fam[m].G, w)(1, 0)));
      EXPECT_NEAR(j["members"][m]["outputs"][1]["magnitude_db"][k].get<double>(), want, 1e-9) << w;
    }
  }
  const std::string csv = family_bode_text(cfg, q, {"q"}, {1.0}, {0.8}, g, ExportFormat::csv);
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "omega_rad_s,q_E1_rho0.8_mag_db,q_E1_rho0.8_phase_deg");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 8);
}

TEST(RobustExport, HankelReportsTheReductionAndItsBounds) {
  const Mechanism m = load_mechanism(kConfig + "/mechanisms/lshape.json");
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(1, std::numbers::pi / 2);
  BodeGrid g;
  g.points = 300;
  const nlohmann::json j = nlohmann::json::parse(hankel_text(m, q, {"q", "u25"}, 24, g, ExportFormat::json));
  EXPECT_EQ(j["states"], 50);
  EXPECT_EQ(j["order"], 24);
  EXPECT_EQ(j["unstable_states"], 1);
  EXPECT_EQ(j["hankel_singular_values"].size(), 49u);
  const double lo = j["error_lower_bound"], hi = j["error_upper_bound"], grid = j["error_on_grid"];
  EXPECT_EQ(lo, j["hankel_singular_values"][23].get<double>());
  EXPECT_LE(grid, hi);  // a grid sample of ‖G − G_r‖∞ (the grid may miss the peak: no lower check)
  EXPECT_GT(grid, 0.1 * lo);
}

TEST(RobustExport, RobustDesignOfAnExperimentVariant) {
  const nlohmann::json c = json_load_file(kConfig + "/experiments/fig5_14_robust_step.json");
  BodeGrid g;
  g.points = 40;
  const nlohmann::json ls = nlohmann::json::parse(robust_design_text(c, kConfig, "ls_nominal", g));
  EXPECT_EQ(ls["type"], "hinf_loop_shaping");
  EXPECT_NEAR(ls["margin"].get<double>() * ls["gamma"].get<double>(), 1.0, 1e-12);
  EXPECT_EQ(ls["controller_bode"].size(), 2u);
  EXPECT_EQ(ls["controller_bode"][0]["input"], "e.q");
  const nlohmann::json mixed = nlohmann::json::parse(robust_design_text(c, kConfig, "", g));
  EXPECT_EQ(mixed["type"], "hinf_mixed");
  EXPECT_GE(mixed["gamma"].get<double>(), 2.5 * (1 - 1e-6));  // the rank-one floor |Ws(0)|
  // μ_RP ≥ μ_RS at every frequency (a block-diagonal structure's μ ≥ each block's).
  const auto& rs = mixed["mu"]["robust_stability"];
  const auto& rp = mixed["mu"]["robust_performance"];
  ASSERT_EQ(rs.size(), rp.size());
  for (std::size_t k = 0; k < rs.size(); ++k) EXPECT_GE(rp[k].get<double>(), rs[k].get<double>() * (1 - 1e-6));
  try {
    robust_design_text(c, kConfig, "no_such", g);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("variant:", 0), 0u) << e.what();
  }
}

TEST(RobustExport, MuSynthesisReportsItsIterationsAndItsCover) {
  // The μ design's export: one record per D-K iteration, the best one's peak μ, and the
  // cover: the fitted |w_o(jω)| at or above the family's ℓ(ω) at every frequency.
  const nlohmann::json c = json_load_file(kConfig + "/experiments/fig5_19_mu_step.json");
  BodeGrid g;
  g.points = 20;
  const nlohmann::json mu = nlohmann::json::parse(robust_design_text(c, kConfig, "", g));
  ASSERT_EQ(mu["type"], "mu_synthesis");
  const nlohmann::json& dk = mu["dk"];
  ASSERT_GE(dk["iterations"].size(), 2u);
  const int best = dk["best"].get<int>();
  EXPECT_EQ(dk["peak_mu"], dk["iterations"][static_cast<std::size_t>(best)]["peak_mu"]);
  const auto& ell = dk["cover"]["ell"];
  const auto& w = dk["cover"]["weight"];
  ASSERT_EQ(ell.size(), w.size());
  for (std::size_t k = 0; k < ell.size(); ++k) EXPECT_GE(w[k].get<double>(), ell[k].get<double>());
  EXPECT_EQ(dk["omega_rad_s"].size(), dk["mu"].size());
}

TEST(RobustExport, BadInputNamesTheField) {
  const nlohmann::json cfg = json_load_file(kConfig + "/mechanisms/lshape.json");
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(1, std::numbers::pi / 2);
  BodeGrid g;
  auto starts = [](auto f, const std::string& field) {
    try {
      f();
      ADD_FAILURE() << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind(field, 0), 0u) << e.what();
    }
  };
  starts([&] { family_bode_text(cfg, q, {"q"}, {1.0}, {20.0}, g, ExportFormat::json); }, "rho_scales[0]");
  starts([&] { family_bode_text(cfg, q, {"q", "x"}, {1.0}, {1.0}, g, ExportFormat::json); }, "outputs[1]");
  g.points = 1;
  starts([&] { family_bode_text(cfg, q, {"q"}, {1.0}, {1.0}, g, ExportFormat::json); }, "points");
  const Mechanism m = mechanism_from_json(cfg);
  g.points = 10;
  starts([&] { hankel_text(m, q, {"q"}, 0, g, ExportFormat::json); }, "hankel_norm_reduction");
}

}  // namespace test_robust_export
}  // namespace flexlab
