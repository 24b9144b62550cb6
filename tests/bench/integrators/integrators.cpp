// The nonlinear plant's integrators side by side on every shipped L-shape experiment
// (docs/performance.md, "Nonlinear plant"): for each experiment's nonlinear runs, the
// same closed loop with the plant integrated by
//   reference    CVODE, tight (rtol 1e-10, atol 1e-12 m / 1e-9 m/s): the accuracy yardstick
//   cvode        CVODE with the experiment's own tolerances (the landed default)
//   exponential  the fixed-cost exponential method (model/erls_exponential_plant.h)
//                with the experiment's own solver fields (step, rate_step, max_halvings)
// and, per run: the plant's real-time factor (simulated time ÷ the wall time spent in
// the plant's advance_to, median of --repeat), the whole run's, and the accuracy against
// the reference: max |Δq| and the elastic error of u19 and u25 as % of their peak
// excursion from the equilibrium (and the largest over every elastic DOF whose peak is
// at least 1 % of the largest). One core: pin it with taskset.
//
//   build/tests/flexlab_integrators [--repeat 3] [--all-runs] [experiment …]
//   (default: every config/experiments/*.json with a mechanism, each one's first
//   nonlinear run, then torque_jump_8Nm: the L-shape from the vertical under τ_e ± 8 N·m
//   flipping every 1 ms, 0.2 s, plant only; --all-runs: every nonlinear run)
// Environment, for studies: SKIP_CVODE=1 leaves out the cvode rows; EXPO='{"rate_step": 0.5}'
// adds fields to the exponential rows' solver (model/erls_solver.h).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "hardware/experiment/experiment.h"
#include "model/equilibrium.h"
#include "model/erls_exponential_plant.h"
#include "model/erls_plant.h"
#include "model/json_fields.h"
#include "model/mechanism.h"

using namespace flexlab;
using nlohmann::json;
using clk = std::chrono::steady_clock;

namespace {

// A plant that times its own advance_to.
class TimedPlant : public Plant {
 public:
  explicit TimedPlant(std::shared_ptr<Plant> p) : p_(std::move(p)) {}
  int num_states() const override { return p_->num_states(); }
  int num_actuators() const override { return p_->num_actuators(); }
  std::vector<std::string> state_labels() const override { return p_->state_labels(); }
  void reset(double t0, const Eigen::VectorXd& x0) override { p_->reset(t0, x0); }
  void set_input(const Eigen::VectorXd& t, const std::vector<NodalLoad>& l) override { p_->set_input(t, l); }
  void advance_to(double t) override {
    const auto t0 = clk::now();
    p_->advance_to(t);
    seconds += std::chrono::duration<double>(clk::now() - t0).count();
  }
  double time() const override { return p_->time(); }
  const Eigen::VectorXd& state() const override { return p_->state(); }
  double seconds = 0;

 private:
  std::shared_ptr<Plant> p_;
};

struct RunOut {
  std::string label;
  double t_end = 0, plant_s = 0, run_s = 0;
  bool ok = true;
  std::string error;
  std::vector<std::string> columns;
  Eigen::MatrixXd true_state;  // samples × states
};

// Runs the experiment with `solver`; the plants timed.
std::vector<RunOut> run(const json& experiment, const json& solver, bool all_runs) {
  json c = experiment;
  c["solver"] = solver;
  c["plants"] = json::array({"nonlinear"});
  RunOptions ro;
  ro.first_run_only = !all_runs;
  auto pe = prepare_experiment(c, FLEXLAB_CONFIG_DIR, ro);
  std::vector<std::shared_ptr<TimedPlant>> timed;
  for (std::size_t i = 0; i < prepared_run_count(*pe); ++i) {
    const PreparedRun part = prepared_run(*pe, i);
    auto t = std::make_shared<TimedPlant>(make_run_plant(*pe, i, part.plant_overrides));
    part.rig->replace_plant(t);
    timed.push_back(t);
  }
  const ExperimentResult res = run_prepared(*pe);
  std::vector<RunOut> out;
  for (std::size_t i = 0; i < res.runs.size(); ++i) {
    const ExperimentRun& r = res.runs[i];
    RunOut o;
    o.label = r.plant;
    o.ok = r.result.ok;
    o.error = r.result.error;
    o.t_end = r.result.t_end;
    o.plant_s = timed[i]->seconds;
    o.run_s = res.summary["runs"][i]["wall_time_s"].get<double>();
    const Recorder& rec = r.loop->recorder();
    std::vector<std::string> labels;
    for (const std::string& name : rec.column_names()) {
      if (name.rfind("true.", 0) == 0) labels.push_back(name.substr(5));
    }
    o.columns = labels;
    o.true_state.resize(rec.samples(), static_cast<Eigen::Index>(labels.size()));
    for (std::size_t k = 0; k < labels.size(); ++k) o.true_state.col(static_cast<Eigen::Index>(k)) = rec.column("true." + labels[k]);
    out.push_back(std::move(o));
  }
  return out;
}

struct Accuracy {
  double dq = 0, u19 = 0, u25 = 0, worst = 0, worst_peak = 0;
  std::string worst_label;
};

// Against the reference, sample by sample (both record every period).
Accuracy accuracy(const RunOut& a, const RunOut& ref) {
  Accuracy out;
  const Eigen::Index n = std::min(a.true_state.rows(), ref.true_state.rows());
  if (n == 0) return out;
  std::vector<double> err(ref.columns.size()), peak(ref.columns.size());
  for (std::size_t k = 0; k < ref.columns.size(); ++k) {
    const auto c = static_cast<Eigen::Index>(k);
    const Eigen::VectorXd r = ref.true_state.col(c).head(n), x = a.true_state.col(c).head(n);
    err[k] = (x - r).cwiseAbs().maxCoeff();
    peak[k] = (r.array() - r[0]).abs().maxCoeff();
  }
  double largest = 0;
  for (std::size_t k = 0; k < ref.columns.size(); ++k) {
    const std::string& l = ref.columns[k];
    if (l == "q") out.dq = err[k];
    if (l[0] == 'u') largest = std::max(largest, peak[k]);
  }
  for (std::size_t k = 0; k < ref.columns.size(); ++k) {
    const std::string& l = ref.columns[k];
    if (l[0] != 'u' || peak[k] < 0.01 * largest || peak[k] < 1e-9) continue;
    const double pc = 100 * err[k] / peak[k];
    if (l == "u19") out.u19 = pc;
    if (l == "u25") out.u25 = pc;
    if (pc > out.worst) {
      out.worst = pc;
      out.worst_label = l;
      out.worst_peak = peak[k];
    }
  }
  return out;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// The worst case: the L-shape from the vertical under τ_e ± 8 N·m, the sign flipping
// every 1 ms period, for `periods` periods; the plant's wall time and its q and u25.
struct JumpOut {
  double seconds = 0;
  Eigen::MatrixXd x;  // (periods + 1) × states
};

JumpOut torque_jumps(Plant& p, const Equilibrium& eq, long periods) {
  JumpOut o;
  o.x.resize(periods + 1, p.num_states());
  p.reset(0.0, eq.x);
  o.x.row(0) = p.state().transpose();
  const auto t0 = clk::now();
  for (long k = 0; k < periods; ++k) {
    p.set_input(Eigen::VectorXd::Constant(1, eq.torque[0] + (k % 2 ? 8.0 : -8.0)), {});
    p.advance_to(1e-3 * static_cast<double>(k + 1));
    o.x.row(k + 1) = p.state().transpose();
  }
  o.seconds = std::chrono::duration<double>(clk::now() - t0).count();
  return o;
}

void torque_jump_rows(int repeat) {
  const Mechanism m = load_mechanism(std::string(FLEXLAB_CONFIG_DIR) + "/mechanisms/lshape.json");
  const Equilibrium eq = static_equilibrium(m, Eigen::VectorXd::Constant(1, std::acos(0.0)));
  const long periods = 200;  // tight CVODE needs about 20 s of wall time per 0.1 s of this
  ErlsPlantOptions tight;
  tight.rtol = 1e-10;
  tight.atol_position = 1e-12;
  tight.atol_velocity = 1e-9;
  ErlsPlant ref_plant(m, tight);
  const JumpOut ref = torque_jumps(ref_plant, eq, periods);
  const int iq = m.state_index("q"), i19 = m.state_index("u19"), i25 = m.state_index("u25");
  const auto pct = [&](const JumpOut& a, int i) {
    const Eigen::VectorXd r = ref.x.col(i);
    return 100 * (a.x.col(i) - r).cwiseAbs().maxCoeff() / (r.array() - r[0]).abs().maxCoeff();
  };
  const auto row = [&](const char* method, const std::function<std::unique_ptr<Plant>()>& make) {
    std::vector<double> rtf;
    JumpOut first;
    for (int r = 0; r < repeat; ++r) {
      std::unique_ptr<Plant> p = make();
      JumpOut o = torque_jumps(*p, eq, periods);
      rtf.push_back(1e-3 * static_cast<double>(periods) / o.seconds);
      if (r == 0) first = std::move(o);
    }
    std::printf("%-28s %-22s %11s %9.1f %9s %9.2e %7.3f %7.3f\n", "torque_jump_8Nm", "±8 N·m every 1 ms", method,
                median(rtf), "—", (first.x.col(iq) - ref.x.col(iq)).cwiseAbs().maxCoeff(), pct(first, i19),
                pct(first, i25));
    std::fflush(stdout);
  };
  row("cvode", [&] { return std::make_unique<ErlsPlant>(m, ErlsPlantOptions{}); });
  row("exponential", [&] { return std::make_unique<ExponentialErlsPlant>(m); });
}

}  // namespace

int main(int argc, char** argv) {
  int repeat = 3;
  bool all_runs = false;
  std::vector<std::string> names;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--repeat" && i + 1 < argc) {
      repeat = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--all-runs") {
      all_runs = true;
    } else {
      names.push_back(a);
    }
  }
  namespace fs = std::filesystem;
  if (names.empty()) {
    for (const auto& e : fs::directory_iterator(std::string(FLEXLAB_CONFIG_DIR) + "/experiments")) {
      const json c = json_load_file(e.path().string());
      if (!c.contains("robot")) names.push_back(e.path().stem().string());
    }
    std::sort(names.begin(), names.end());
    names.push_back("torque_jump_8Nm");
  }
  const json reference = {{"method", "cvode"}, {"rtol", 1e-10}, {"atol_position", 1e-12}, {"atol_velocity", 1e-9}};
  std::printf("%-28s %-22s %11s %9s %9s %9s %7s %7s  %s\n", "experiment", "run", "method", "plant RTF", "run RTF",
              "max|dq|", "u19 %", "u25 %", "worst DOF % (its peak)");
  const bool skip_cvode = std::getenv("SKIP_CVODE") != nullptr;
  const auto jump = std::find(names.begin(), names.end(), "torque_jump_8Nm");
  if (jump != names.end()) {
    names.erase(jump);
    torque_jump_rows(repeat);
  }
  for (const std::string& name : names) {
    const json e = json_load_file(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/" + name + ".json");
    json cvode = e.value("solver", json::object());
    cvode["method"] = "cvode";
    json expo = e.value("solver", json::object());  // the experiment's own (fig2_4: 125 µs steps)
    if (std::getenv("EXPO")) expo.update(json::parse(std::getenv("EXPO")));
    expo["method"] = "exponential";
    const std::vector<RunOut> ref = run(e, reference, all_runs);
    for (const auto& [method, solver] : {std::pair<const char*, json>{"cvode", cvode}, {"exponential", expo}}) {
      if (skip_cvode && std::string(method) == "cvode") continue;
      std::vector<std::vector<double>> plant_rtf(ref.size()), run_rtf(ref.size());
      std::vector<RunOut> first;
      for (int r = 0; r < repeat; ++r) {
        const std::vector<RunOut> out = run(e, solver, all_runs);
        if (r == 0) first = out;
        for (std::size_t i = 0; i < out.size(); ++i) {
          plant_rtf[i].push_back(out[i].t_end / std::max(out[i].plant_s, 1e-12));
          run_rtf[i].push_back(out[i].t_end / std::max(out[i].run_s, 1e-12));
        }
      }
      for (std::size_t i = 0; i < ref.size(); ++i) {
        const Accuracy a = accuracy(first[i], ref[i]);
        std::printf("%-28s %-22s %11s %9.1f %9.1f %9.2e %7.3f %7.3f  %.3f %s (%.1e)%s\n", name.c_str(), ref[i].label.c_str(),
                    method, median(plant_rtf[i]), median(run_rtf[i]), a.dq, a.u19, a.u25, a.worst, a.worst_label.c_str(),
                    a.worst_peak, first[i].ok && ref[i].ok ? "" : (" FAILED: " + first[i].error + ref[i].error).c_str());
        std::fflush(stdout);
      }
    }
  }
}
