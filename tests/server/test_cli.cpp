// The flexlab command line: exit codes, messages that name the field, and the
// files a run writes.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "server/cli.h"

using namespace flexlab;

namespace test_cli {

struct CliResult {
  int code;
  std::string out, err;
};

CliResult cli(std::vector<std::string> args) {
  args.insert(args.begin(), "flexlab");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  const int code = run_cli(static_cast<int>(argv.size()), argv.data());
  return {code, testing::internal::GetCapturedStdout(), testing::internal::GetCapturedStderr()};
}

TEST(Cli, BadArgumentsExitWithCode2AndSayWhy) {
  EXPECT_EQ(cli({}).code, 2);
  auto r = cli({"fly"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("unknown command"), std::string::npos);
  r = cli({"linearize", "--mechanism", "lshape"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--q: missing"), std::string::npos);
  r = cli({"linearize", "--mechanism", "lshape", "--q", "10,20"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--q: the mechanism has 1 joint"), std::string::npos);
  r = cli({"linearize", "--mechanism", "lshape", "--q", "abc"});
  EXPECT_EQ(r.code, 2);
  r = cli({"linearize", "--mechanism", "lshape", "--q", "0", "--outputs", "q,u99"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("outputs[1]: unknown state \"u99\""), std::string::npos) << r.err;
  r = cli({"modes", "--mechanism", "nonexistent", "--q", "0"});
  EXPECT_EQ(r.code, 2);
  r = cli({"linearize", "--mechanism", "lshape", "--q", "0", "--format", "xml"});
  EXPECT_EQ(r.code, 2);
  r = cli({"run", "--bogus", "x"});
  EXPECT_EQ(r.code, 2);
}

TEST(Cli, LinearizePrintsTheModelAsJson) {
  const auto r = cli({"linearize", "--mechanism", "lshape", "--q", "90", "--outputs", "q,u19"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["F"].size(), 50u);
  EXPECT_EQ(j["G"][0].size(), 4u);  // τ and the tip force (x, y, z)
  EXPECT_EQ(j["H"].size(), 2u);
  EXPECT_EQ(j["state_labels"][43], "u25");
  EXPECT_EQ(j["output_labels"][1], "u19");
}

TEST(Cli, ModesCsvHasLabelledShapes) {
  const auto r = cli({"modes", "--mechanism", "lshape", "--q", "0", "--count", "5", "--format", "csv"});
  ASSERT_EQ(r.code, 0) << r.err;
  std::istringstream in(r.out);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("mode,re_lambda,im_lambda,frequency_rad_s,frequency_hz,damping,u7,", 0), 0u);
  int rows = 0;
  for (std::string line; std::getline(in, line);) ++rows;
  EXPECT_EQ(rows, 5);
}

// The highest resonance of τ → u25 between 20 and 1000 rad/s lies at a flexible mode's
// damped frequency, found independently by the eigen-decomposition of `flexlab modes`.
TEST(Cli, BodePeaksAtAFlexibleMode) {
  const auto modes = cli({"modes", "--mechanism", "lshape", "--q", "90"});
  ASSERT_EQ(modes.code, 0) << modes.err;
  const auto list = nlohmann::json::parse(modes.out);
  const auto r = cli({"bode", "--mechanism", "lshape", "--q", "90", "--outputs", "u25", "--w-min", "20",
                      "--w-max", "1000", "--points", "5000"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const auto& mag = j["outputs"][0]["magnitude_db"];
  std::size_t best = 0;
  for (std::size_t i = 1; i < mag.size(); ++i) {
    if (mag[i].get<double>() > mag[best].get<double>()) best = i;
  }
  const double w_peak = j["omega_rad_s"][best].get<double>();
  double nearest = 0;
  for (const auto& m : list["modes"]) {
    const double w = std::abs(m["eigenvalue"][1].get<double>());
    if (m["oscillatory"].get<bool>() && std::abs(w - w_peak) < std::abs(nearest - w_peak)) nearest = w;
  }
  EXPECT_GT(best, 0u);
  EXPECT_LT(best, mag.size() - 1);
  EXPECT_NEAR(w_peak, nearest, 1e-3 * nearest) << "peak at " << w_peak << " rad/s";
  EXPECT_EQ(cli({"bode", "--mechanism", "lshape", "--q", "90", "--points", "1"}).code, 2);
  EXPECT_NE(cli({"bode", "--mechanism", "lshape", "--q", "90", "--w-min", "-1"}).err.find("--w-min: expected"),
            std::string::npos);
}

TEST(Cli, RunWritesLabelledCsvAndSummary) {
  const std::string dir = testing::TempDir() + "/flexlab_cli_run";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string exp = dir + "/short.json";
  std::ofstream(exp) << R"({
    "name": "short", "mechanism": "mechanisms/lshape.json", "q0_deg": 0,
    "plants": ["linear"],
    "scenario": { "duration": 0.05, "Ts": 0.001,
                  "torque_pulses": [ { "t_start": 0.01, "duration": 0.005, "torque": [1.0] } ] } })";
  const auto r = cli({"run", exp, "--out", dir});
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream csv(dir + "/short_linear.csv");
  ASSERT_TRUE(csv.good());
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("t,", 0), 0u);
  EXPECT_NE(header.find("true.u25"), std::string::npos);
  EXPECT_NE(header.find("true.q"), std::string::npos);
  EXPECT_NE(header.find("tau.0"), std::string::npos);
  int rows = 0;
  for (std::string line; std::getline(csv, line);) ++rows;
  EXPECT_EQ(rows, 50);
  EXPECT_TRUE(std::filesystem::exists(dir + "/short_summary.json"));
}

TEST(Cli, BadExperimentFieldExitsWith2AndNamesIt) {
  const std::string dir = testing::TempDir() + "/flexlab_cli_bad";
  std::filesystem::create_directories(dir);
  const std::string exp = dir + "/bad.json";
  std::ofstream(exp) << R"({ "name": "bad", "mechanism": "mechanisms/lshape.json",
    "scenario": { "duration": 0.05, "Ts": -1 } })";
  auto r = cli({"run", exp, "--out", dir});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("experiment.scenario.Ts"), std::string::npos) << r.err;
  std::ofstream(exp) << "{ not json";
  r = cli({"run", exp, "--out", dir});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("invalid JSON"), std::string::npos) << r.err;
}

TEST(Cli, BadControllerInAVariantExitsWith2AndNamesIt) {
  const std::string dir = testing::TempDir() + "/flexlab_cli_badctrl";
  std::filesystem::create_directories(dir);
  const std::string exp = dir + "/bad.json";
  std::ofstream(exp) << R"({ "name": "bad", "mechanism": "mechanisms/lshape.json", "q0_deg": 0,
    "sensors": [ { "state": "q" }, { "state": "u12" } ],
    "controller": { "type": "mpc", "outputs": ["q", "u12"], "Hp": 20, "Hc": 5 },
    "variants": [ { "label": "ok" }, { "label": "bad", "controller": { "Hc": 30 } } ],
    "scenario": { "duration": 0.05, "Ts": 0.01 } })";
  auto r = cli({"run", exp, "--out", dir});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("experiment.variants[1].controller.Hc"), std::string::npos) << r.err;
  // Nothing ran: no output of the good variant either.
  EXPECT_FALSE(std::filesystem::exists(dir + "/bad_ok_nonlinear.csv"));
}

}  // namespace test_cli
